// SPDX-License-Identifier: MIT
// The mesh raster (gpu/cuberelief/gpu/mesh_raster.h, `render --mode mesh`): the geometry-image
// triangles of a sphere's maps against the analytic sphere and the ray-cast search, the CPU
// reconstruction's triangles, the levels' triangle counts, and the CLI's files and errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/gpu/mesh_raster.h>
#include <cuberelief/gpu/relief_gpu.h>
#include <cuberelief/lod/distance_lod.h>
#include <cuberelief/lod/reconstruct.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/render/aov.h>
#include "gl_test_support.h"
#include "sphere_model.h"
#include "test_util.h"

namespace cr {
namespace {

class MeshRasterGLTest : public test::GlTest {};

constexpr float kRadius = test::kSphereRadius;
using Model = test::MeshModel;

// Each test builds its own sphere (each takes well under a second at these sizes).
Model sphereModel(int grid, int tex) { return test::buildSphereModel(grid, tex, 5); }

// Distance from the sphere's center to the ray's line: R at the silhouette.
float rayCenterDistance(const Ray& r) { return glm::length(glm::cross(-r.o, r.d)); }

// Every triangle joins surface points at most one texel pitch apart along the face (h = cell / T,
// world) on their projection lines; on a sphere of radius R >> h a triangle's sag below its
// corners is about h^2 / R, the icosphere's own tessellation 1e-3 R at level 5 (edge ~ 0.03 R,
// sag edge^2 / 8R), and the border corners' extrapolation one texel's slope change. One texel
// pitch bounds all of them: a point of the raster is within h of the sphere, and a pixel where only
// one of raster and search hits has its ray within h of the silhouette.
float texelPitch(const Representation& rep, int level) {
  return rep.cell_size / float(distanceLevelSize(rep.texture_size, level));
}

TEST_F(MeshRasterGLTest, SphereAgreesWithTheAnalyticSphereAndTheRayCast) {
  const Model m = sphereModel(4, 32);
  ReliefGpuBackend gpu(context(), m.rep);
  MeshRasterBackend raster(context(), m.rep, gpu);
  const float h = texelPitch(m.rep, 0);
  for (int view : {0, 6}) {
    const Camera cam = standardView(view, m.mesh.bounds, 80, 80);
    const std::vector<Ray> rays = cam.generateRays();
    std::vector<Hit> cast(rays.size()), mesh(rays.size());
    gpu.traceCompute(rays, cast);
    raster.rasterize(cam, mesh);
    size_t both = 0, meshHits = 0, depthClose = 0;
    float worstRadial = 0.0f;
    for (size_t i = 0; i < rays.size(); ++i) {
      meshHits += mesh[i].hit;
      if (mesh[i].hit) {
        const float radial = std::abs(glm::length(mesh[i].p) - kRadius);
        worstRadial = std::max(worstRadial, radial);
        EXPECT_LE(radial, h) << "view " << view << " pixel " << i << " at " << mesh[i].p.x << ", "
                             << mesh[i].p.y << ", " << mesh[i].p.z;
        // t is the distance along the pixel's ray to that point: the point is on the ray.
        EXPECT_NEAR(glm::length(rays[i].o + mesh[i].t * rays[i].d - mesh[i].p), 0.0f,
                    1e-4f * kRadius)
            << "pixel " << i;
        EXPECT_GT(glm::dot(mesh[i].n, glm::normalize(mesh[i].p)), 0.99f) << "pixel " << i;
      }
      if (mesh[i].hit != cast[i].hit) {
        EXPECT_NEAR(rayCenterDistance(rays[i]), kRadius, h)
            << "view " << view << " pixel " << i << ": only "
            << (mesh[i].hit ? "the raster" : "the search") << " hits, away from the silhouette";
      } else if (mesh[i].hit) {
        ++both;
        // Along the ray the two surfaces, each within h of the sphere, may be farther apart where
        // the ray grazes the sphere; 2 h holds wherever the ray meets it at under 60 degrees.
        depthClose += std::abs(mesh[i].t - cast[i].t) <= 2.0f * h;
      }
    }
    std::printf(
        "view %d: %zu raster hits, %zu common; %zu within 2 texels in t; worst radial %.3g (h "
        "%.3g)\n",
        view, meshHits, both, depthClose, worstRadial, h);
    // The standard view fits the bounding box's sphere, sqrt(3) R, in the frame with a 5% margin:
    // the sphere's disc is pi (0.95 / sqrt(3))^2 / 4 = 24% of a square image.
    EXPECT_GT(meshHits, rays.size() / 5);
    // Rays meeting the sphere at over 60 degrees from its normal: the outer 13% of its disc's
    // radius, a quarter of its area; the bound holds on the rest.
    EXPECT_GE(double(depthClose), 0.75 * double(both)) << "view " << view;
  }
}

// With or without the border groups, the vertex shader makes the triangles of
// src/cuberelief/lod/reconstruct.h with the same option: the same rules, so the same count, but for
// a jump test or a diagonal decided by float rounding on the other side (GLSL's own dot and cross):
// 0.1%.
TEST_F(MeshRasterGLTest, DrawsTheCpuReconstructionsTriangles) {
  const Model m = sphereModel(2, 32);
  ReliefGpuBackend gpu(context(), m.rep);
  for (bool border : {false, true})
    for (int level : {0, 2}) {
      MeshRasterBackend raster(context(), m.rep, gpu, level);
      raster.setBorderGroups(border);
      raster.setCountTriangles(true);
      // Far enough out that the whole grid is in view: counting happens before clipping anyway.
      const Camera cam = standardView(6, m.mesh.bounds, 32, 32);
      std::vector<Hit> hits(size_t(cam.width) * cam.height);
      raster.rasterize(cam, hits);
      ReconstructOptions options;
      options.border_groups = border;
      const ReconstructedMesh cpu = reconstructMesh(m.rep, level, options);
      const double expected = double(2 * cpu.quads + cpu.corner_triangles);
      std::printf("border %d level %d: GPU %llu triangles, CPU %.0f\n", int(border), level,
                  static_cast<unsigned long long>(raster.lastTriangles()), expected);
      EXPECT_NEAR(double(raster.lastTriangles()), expected, 1e-3 * expected + 1.0)
          << "border " << border << " level " << level;
      ASSERT_GT(expected, 0.0);
    }
}

// Each level halves the map side, so a face's groups, (S + 1)^2 with the border ones, fall by
// ((S + 1) / (S / 2 + 1))^2: 3.9 from 64 to 32, 3.8 from 32 to 16; the surface's outline on a
// face and the dropped groups along it move the ratio a little either way.
TEST_F(MeshRasterGLTest, ACoarserLevelDrawsAQuarterOfTheTriangles) {
  const Model m = sphereModel(2, 64);
  ReliefGpuBackend gpu(context(), m.rep);
  const Camera cam = standardView(0, m.mesh.bounds, 32, 32);
  std::vector<Hit> hits(size_t(cam.width) * cam.height);
  uint64_t previous = 0;
  for (int level = 0; level <= 2; ++level) {
    MeshRasterBackend raster(context(), m.rep, gpu, level);
    raster.setCountTriangles(true);
    EXPECT_EQ(raster.levelSize(), 64 >> level);
    raster.rasterize(cam, hits);
    const uint64_t triangles = raster.lastTriangles();
    std::printf("level %d: %llu triangles of at most %llu\n", level,
                static_cast<unsigned long long>(triangles),
                static_cast<unsigned long long>(2 * raster.groupCount()));
    if (level > 0) {
      const double ratio = double(previous) / double(triangles);
      EXPECT_GT(ratio, 3.4) << "level " << level;
      EXPECT_LT(ratio, 4.6) << "level " << level;
    }
    previous = triangles;
  }
}

TEST_F(MeshRasterGLTest, ALevelPastTheLastIsAUsageError) {
  const Model m = sphereModel(2, 16);
  ReliefGpuBackend gpu(context(), m.rep);
  const int levels = maxDistanceLevels(m.rep);  // 16, 8, 4, 2
  ASSERT_EQ(levels, 4);
  for (int lod : {-1, levels}) {
    try {
      MeshRasterBackend raster(context(), m.rep, gpu, lod);
      ADD_FAILURE() << "--lod " << lod << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::Usage);
      EXPECT_NE(std::string(e.what()).find("levels 0..3"), std::string::npos) << e.what();
    }
  }
}

// End to end: `render --mode mesh` writes the ray-cast render's files, says which path traced
// what, refuses a level past the last; `compare --mode mesh` says which mode made the relief side.
TEST(MeshRasterCliGLTest, RenderAndCompareInMeshMode) {
  namespace fs = std::filesystem;
  test::TempDir dir;
  const std::string cli = test::shellQuote(CUBERELIEF_CLI);
  const std::string mesh = dir.file("sphere.off");
  const std::string model = dir.file("sphere.ccr");
  saveMesh(makeIcosphere(4, 1.0f), mesh);
  test::CommandResult r = test::runCommand(cli + " build " + test::shellQuote(mesh) + " -o " +
                                               test::shellQuote(model) + " --grid 2 --tex 16",
                                           dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  const std::string out = dir.file("mesh");
  r = test::runCommand(cli + " render " + test::shellQuote(model) + " -o " + test::shellQuote(out) +
                           " --size 40x30 --view 6 --mode mesh --lod 1 --gl-debug",
                       dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.err.find("GL reported"), std::string::npos) << r.err;
  for (const char* f :
       {"camera.json", "primary.exr", "reflected.exr", "refracted.exr", "shaded.png", "stats.json"})
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  const nlohmann::json stats =
      nlohmann::json::parse(test::readFile((fs::path(out) / "stats.json").string()));
  EXPECT_EQ(stats["mode"], "mesh");
  EXPECT_EQ(stats["primary_path"], "mesh");
  EXPECT_EQ(stats["mesh"]["lod"], 1);
  EXPECT_EQ(stats["mesh"]["level_size"], 8);
  EXPECT_GT(stats["mesh"]["groups"].get<double>(), 0.0);
  EXPECT_EQ(stats["mesh"]["vertices"].get<double>(), 4.0 * stats["mesh"]["groups"].get<double>());
  EXPECT_EQ(stats["kinds"]["primary"]["path"], "mesh");
  EXPECT_EQ(stats["kinds"]["reflected"]["path"], "compute");
  int w = 0, h = 0;
  const RayPass primary = readRayPassExr((fs::path(out) / "primary.exr").string(), w, h);
  EXPECT_EQ(w, 40);
  EXPECT_EQ(h, 30);
  EXPECT_GT(
      std::count_if(primary.hits.begin(), primary.hits.end(), [](const Hit& x) { return x.hit; }),
      100);

  r = test::runCommand(cli + " render " + test::shellQuote(model) + " -o " +
                           test::shellQuote(dir.file("bad")) + " --size 8x8 --mode mesh --lod 4",
                       dir);
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("--lod 4 is out of range"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("levels 0..3"), std::string::npos) << r.err;

  const std::string cmp = dir.file("compare");
  r = test::runCommand(cli + " compare " + test::shellQuote(mesh) + " --model " +
                           test::shellQuote(model) + " -o " + test::shellQuote(cmp) +
                           " --views 0 --size 32x32 --no-html --mode mesh",
                       dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json report =
      nlohmann::json::parse(test::readFile((fs::path(cmp) / "report.json").string()));
  EXPECT_EQ(report["relief_mode"], "mesh");
  EXPECT_EQ(report["relief_backend"], "relief-mesh");
  EXPECT_EQ(report["mesh_lod"], 0);
  // A 16^2 map on a sphere at N = 2: silhouette pixels alone may differ (see the sphere test).
  EXPECT_GT(report["summary"]["primary"]["hit_agreement"].get<double>(), 0.95);
}

// The paper's geometry-image render (section 3.5.1) of every gate model (results/gate.json) at the
// default build: the raster must take the model as `build` makes it, however many map layers
// (past GL_MAX_ARRAY_TEXTURE_LAYERS the normal and color maps are tiled), and cover what Embree
// sees. Coverage, not the p99: where patches do not meet the raster has gaps
// (results/mesh_render/README.md), but its primary agreement at level 0 was 99.95% on bunny00;
// 99.5% allows ten times that disagreement on a model's own view.
std::vector<std::string> gateModelNames() {
  const nlohmann::json gate = nlohmann::json::parse(
      test::readFile(std::string(CUBERELIEF_SOURCE_DIR) + "/results/gate.json"));
  std::vector<std::string> names;
  for (const nlohmann::json& m : gate.at("models")) names.push_back(m.at("name"));
  return names;
}

class MeshRasterGateModelGLTest : public ::testing::TestWithParam<std::string> {};

TEST_P(MeshRasterGateModelGLTest, TheDefaultBuildRendersInMeshMode) {
  const std::string name = GetParam();
  const std::string mesh = std::string(CUBERELIEF_SOURCE_DIR) + "/data/meshes/" + name + ".off";
  ASSERT_TRUE(std::filesystem::exists(mesh)) << mesh << " (scripts/fetch-data.sh)";
  test::TempDir dir;
  const std::string cli = test::shellQuote(CUBERELIEF_CLI);
  const std::string model = dir.file(name + ".ccr");
  test::CommandResult r = test::runCommand(
      cli + " build " + test::shellQuote(mesh) + " -o " + test::shellQuote(model), dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string out = dir.file("compare");
  r = test::runCommand(cli + " compare " + test::shellQuote(mesh) + " --model " +
                           test::shellQuote(model) + " -o " + test::shellQuote(out) +
                           " --mode mesh --views 6 --size 64x64 --no-html",
                       dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json report = nlohmann::json::parse(test::readFile(out + "/report.json"));
  EXPECT_EQ(report["relief_mode"], "mesh");
  const double agreement = report["summary"]["primary"]["hit_agreement"].get<double>();
  std::printf(
      "%s: N = %d, %d map layers, mesh-mode primary agreement %.4f%%\n", name.c_str(),
      report["model"]["grid_n"].get<int>(),
      report["model"]["domain_faces"].get<int>() + report["model"]["extra_layers"].get<int>(),
      100.0 * agreement);
  EXPECT_GE(agreement, 0.995);
}

INSTANTIATE_TEST_SUITE_P(GateModels, MeshRasterGateModelGLTest,
                         ::testing::ValuesIn(gateModelNames()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
}  // namespace cr
