// SPDX-License-Identifier: MIT
// Scenes (reference/cuberelief/reference/scene.h): the file's errors name the object, one object
// under the identity traces as its single-model backend does, instances go where their transforms
// put them, and the two commands write what they promise. Small on purpose (ASan/UBSan runs):
// icospheres of a few hundred triangles, models at grid 4, images of 32x32.
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include <cuberelief/construction/construction.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/reference/relief_geometry.h>
#include <cuberelief/reference/scene.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>
#include "test_util.h"

namespace cr {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

EmbreeDevice& device() {
  static EmbreeDevice d;
  return d;
}

// A sphere mesh file and its model file in `dir` (built once per test that needs them).
struct Files {
  std::string mesh, model;
};
Files writeSphere(const test::TempDir& dir) {
  Files f{dir.file("sphere.off"), dir.file("sphere.ccr")};
  const Mesh mesh = makeIcosphere(2, 1.0f);
  saveMesh(mesh, f.mesh);
  BuildOptions o;
  o.grid = 4;
  o.texture_size = 32;
  Representation rep = buildRepresentation(loadMesh(f.mesh), o, device());
  recordSourceFile(rep, f.mesh);
  saveRepresentation(rep, f.model);
  return f;
}

std::string errorOf(const json& j, const std::string& path) {
  try {
    parseScene(j, path, "/tmp");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    return e.what();
  }
  return "(no error)";
}

TEST(SceneFile, ErrorsNameTheFileAndTheObject) {
  const json ok = {{"mesh", "a.off"}};
  // An object with neither a mesh nor a model.
  std::string e = errorOf({{"objects", {ok, {{"name", "lamp"}}}}}, "s.json");
  EXPECT_NE(e.find("s.json"), std::string::npos) << e;
  EXPECT_NE(e.find("object 1 (\"lamp\")"), std::string::npos) << e;
  EXPECT_NE(e.find("neither a mesh nor a model"), std::string::npos) << e;
  // A bad number.
  e = errorOf(
      {{"objects", {ok, ok, {{"mesh", "b.off"}, {"transform", {{"translate", {1, "x", 2}}}}}}}},
      "s.json");
  EXPECT_NE(e.find("object 2: transform: translate"), std::string::npos) << e;
  // A non-invertible transform.
  e = errorOf({{"objects", {{{"mesh", "b.off"}, {"transform", {{"scale", {1, 0, 1}}}}}}}},
              "s.json");
  EXPECT_NE(e.find("object 0: transform"), std::string::npos) << e;
  EXPECT_NE(e.find("not invertible"), std::string::npos) << e;
  // Bad material, unknown key, no objects.
  e = errorOf({{"objects", {{{"mesh", "b.off"}, {"material", {{"type", "metal"}}}}}}}, "s.json");
  EXPECT_NE(e.find("object 0: material: type"), std::string::npos) << e;
  e = errorOf({{"objects", {{{"mesh", "b.off"}, {"colour", 1}}}}}, "s.json");
  EXPECT_NE(e.find("unknown key 'colour'"), std::string::npos) << e;
  e = errorOf({{"objects", json::array()}}, "s.json");
  EXPECT_NE(e.find("objects"), std::string::npos) << e;
  // Relative paths resolve against the scene's folder.
  const SceneDesc d = parseScene({{"objects", {ok}}, {"size", {64, 32}}}, "s.json", "/scenes");
  EXPECT_EQ(d.objects[0].mesh, "/scenes/a.off");
  EXPECT_EQ(d.width, 64);
  EXPECT_EQ(d.height, 32);
}

TEST(SceneFile, MissingAndMalformedFiles) {
  test::TempDir dir;
  try {
    loadSceneFile(dir.file("none.json"));
    FAIL() << "no error for a missing file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none.json"), std::string::npos) << e.what();
  }
  const std::string bad = test::writeFile(dir.file("bad.json"), "{\"objects\": [");
  try {
    loadSceneFile(bad);
    FAIL() << "no error for malformed JSON";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
  }
  // --as relief with an object that has no model, and a mesh that does not exist: the backend
  // names the object.
  const std::string s = test::writeFile(
      dir.file("s.json"), R"({"objects": [{"mesh": "missing.off", "name": "ghost"}]})");
  const SceneDesc d = loadSceneFile(s);
  for (SceneMode m : {SceneMode::Relief, SceneMode::Mesh}) {
    try {
      SceneBackend b(device(), d, m);
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("object 0 (\"ghost\")"), std::string::npos) << e.what();
    }
  }
}

// Hits of two backends on the same rays: the same hit or miss on every ray, and where both hit
// the same object point. `tolerance` is a fraction of the diagonal.
void expectSameHits(const RenderResult& a, const RenderResult& b, float diagonal, float tolerance) {
  for (int k = 0; k < kRayKindCount; ++k) {
    const RayPass& pa = a.passes[k];
    const RayPass& pb = b.passes[k];
    ASSERT_EQ(pa.rays.size(), pb.rays.size());
    size_t hits = 0;
    for (size_t i = 0; i < pa.rays.size(); ++i) {
      ASSERT_EQ(pa.hits[i].hit, pb.hits[i].hit) << rayKindName(RayKind(k)) << " ray " << i;
      if (!pa.hits[i].hit) continue;
      ++hits;
      EXPECT_LE(glm::length(pa.hits[i].p - pb.hits[i].p), tolerance * diagonal)
          << rayKindName(RayKind(k)) << " ray " << i;
      EXPECT_GT(glm::dot(pa.hits[i].n, pb.hits[i].n), 0.9999f)
          << rayKindName(RayKind(k)) << " ray " << i;
      EXPECT_EQ(pb.hits[i].object, 0u);
    }
    if (k == 0) {
      EXPECT_GT(hits, 100u);  // the test means something
    }
  }
}

// One object under the identity is an instance whose transform maps rays by the identity, exact
// in float, over the same child BVH: the hits are those of the single-model backend to rounding
// (1e-6 of the diagonal, a few float ULPs at |p| ~ 1, for Embree's instance arithmetic).
constexpr float kIdentityTolerance = 1e-6f;

TEST(SceneBackend, OneObjectUnderTheIdentityTracesAsItsBackend) {
  test::TempDir dir;
  const Files f = writeSphere(dir);
  SceneDesc d = parseScene({{"objects", {{{"mesh", f.mesh}, {"model", f.model}}}}}, "s.json", "");
  d.width = d.height = 32;
  const Mesh mesh = loadMesh(f.mesh);
  const Camera cam = standardView(6, mesh.bounds, 32, 32);

  EmbreeBackend meshRef(device(), mesh);
  SceneBackend meshScene(device(), d, SceneMode::Mesh);
  expectSameHits(renderAll(meshRef, cam, {}), renderAll(meshScene, cam, meshScene.integrator()),
                 mesh.bounds.diagonal(), kIdentityTolerance);

  const Representation rep = loadRepresentation(f.model);
  const ReliefGeometry geometry(rep);
  ReliefEmbreeBackend reliefRef(device(), geometry);
  SceneBackend reliefScene(device(), d, SceneMode::Relief);
  expectSameHits(renderAll(reliefRef, cam, {}),
                 renderAll(reliefScene, cam, reliefScene.integrator()), mesh.bounds.diagonal(),
                 kIdentityTolerance);
}

TEST(SceneBackend, TwoInstancesGoWhereTheirTransformsPutThem) {
  test::TempDir dir;
  const std::string meshPath = dir.file("sphere.off");
  saveMesh(makeIcosphere(2, 1.0f), meshPath);
  const SceneDesc d = parseScene(
      {{"objects",
        {{{"mesh", meshPath}, {"transform", {{"translate", {-2, 0, 0}}}}},
         {{"mesh", meshPath},
          {"transform",
           {{"translate", {2, 0, 0}}, {"scale", {0.5, 1.0, 0.5}}, {"rotate_deg", {0, 0, 90}}}}}}},
       {"ground", {{"point", {0, 0, -3}}, {"normal", {0, 0, 1}}}}},  // behind both, facing the rays
      "s.json", "");
  SceneBackend scene(device(), d, SceneMode::Mesh);
  EXPECT_EQ(scene.meshFiles(), 1u);  // the two instances share one child scene

  // The same mesh baked into world space by the same transforms, traced on its own.
  const Mesh sphere = loadMesh(meshPath);
  Mesh baked;
  for (int o = 0; o < 2; ++o) {
    const glm::mat4 m = d.objects[size_t(o)].transform;
    const uint32_t base = uint32_t(baked.positions.size());
    for (size_t i = 0; i < sphere.positions.size(); ++i) {
      baked.positions.push_back(glm::vec3(m * glm::vec4(sphere.positions[i], 1.0f)));
      baked.normals.push_back(
          glm::normalize(glm::transpose(glm::inverse(glm::mat3(m))) * sphere.normals[i]));
      baked.colors.push_back(sphere.colors[i]);
      baked.bounds.extend(baked.positions.back());
    }
    for (const glm::uvec3& t : sphere.triangles) baked.triangles.push_back(t + glm::uvec3(base));
  }
  EmbreeBackend bakedRef(device(), baked);

  // Rays straight down the z axis over both objects, above the ground: they hit the spheres
  // where the baked mesh is, and the ground (object 2) elsewhere.
  std::vector<Ray> rays;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 64; ++x)
      rays.push_back(Ray{
          glm::vec3(-3.2f + 6.4f * (x + 0.5f) / 64.0f, -0.95f + 1.9f * (y + 0.5f) / 16.0f, 5.0f),
          0.0f, glm::vec3(0, 0, -1), 100.0f});
  std::vector<Hit> a(rays.size()), b(rays.size());
  scene.trace(rays, a, {});
  bakedRef.trace(rays, b, {});
  size_t onObject[2] = {0, 0};
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_TRUE(a[i].hit) << i;  // the ground is behind everything
    if (!b[i].hit) {
      EXPECT_EQ(a[i].object, 2u) << i;
      continue;
    }
    // The baked mesh's vertices are the transformed ones, rounded once; the instance transforms
    // the ray instead: the points agree to float rounding at |p| ~ 3 (1e-5, ~100 ULPs).
    ASSERT_LT(a[i].object, 2u) << i;
    ++onObject[a[i].object];
    EXPECT_EQ(a[i].object, rays[i].o.x < 0.0f ? 0u : 1u) << i;
    EXPECT_LE(glm::length(a[i].p - b[i].p), 1e-5f * baked.bounds.diagonal()) << i;
    EXPECT_GT(glm::dot(a[i].ng, b[i].ng), 0.9999f) << i;
    EXPECT_GT(glm::dot(a[i].n, b[i].n), 0.999f) << i;  // normalized after a different rounding
  }
  EXPECT_GT(onObject[0], 50u);
  EXPECT_GT(onObject[1], 10u);
  EXPECT_FALSE(scene.occluded(glm::vec3(-2, 0, 5), glm::vec3(0, 0, 1), 0.0f, 100.0f));
  EXPECT_TRUE(scene.occluded(glm::vec3(-2, 0, 5), glm::vec3(0, 0, -1), 0.0f, 100.0f));
}

std::string cli() { return test::shellQuote(CUBERELIEF_CLI); }

std::string writeSmallScene(const test::TempDir& dir) {
  const Files f = writeSphere(dir);
  const json scene = {{"camera", {{"view", 6}}},
                      {"size", "32x32"},
                      {"light", {-0.3, -1, -0.2}},
                      {"objects",
                       {{{"name", "left"},
                         {"mesh", "sphere.off"},
                         {"model", "sphere.ccr"},
                         {"transform", {{"translate", {-1.2, 0, 0}}}},
                         {"material", {{"type", "mirror"}}}},
                        {{"name", "right"},
                         {"mesh", "sphere.off"},
                         {"model", "sphere.ccr"},
                         {"transform", {{"translate", {1.2, 0, 0}}, {"scale", 0.8}}},
                         {"material", {{"type", "glass"}, {"ior", 1.33}}}}}},
                      {"ground", {{"height", -1.0}, {"material", {{"color", {0.6, 0.6, 0.6}}}}}}};
  return test::writeFile(dir.file("scene.json"), scene.dump(2));
}

TEST(SceneCli, TraceSceneWritesAllOutputs) {
  test::TempDir dir;
  const std::string scene = writeSmallScene(dir);
  const std::string out = dir.file("out");
  const test::CommandResult r = test::runCommand(
      cli() + " trace-scene " + test::shellQuote(scene) + " -o " + test::shellQuote(out), dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2 objects and a ground plane"), std::string::npos) << r.out;
  for (const char* f :
       {"camera.json", "primary.exr", "reflected.exr", "refracted.exr", "shaded.png", "stats.json"})
    EXPECT_TRUE(fs::is_regular_file(fs::path(out) / f)) << f;
  int w = 0, h = 0;
  const RayPass primary = readRayPassExr((fs::path(out) / "primary.exr").string(), w, h);
  EXPECT_EQ(w, 32);
  size_t seen[3] = {0, 0, 0};
  for (const Hit& hit : primary.hits)
    if (hit.hit && hit.object < 3) ++seen[hit.object];
  EXPECT_GT(seen[0], 0u);
  EXPECT_GT(seen[1], 0u);
  EXPECT_GT(seen[2], 0u);  // the ground
  const json stats = json::parse(test::readFile((fs::path(out) / "stats.json").string()));
  EXPECT_EQ(stats["scene"]["model_files"], 1);  // two instances, one model

  // --as mesh on the same scene, and --as relief on a scene whose object lacks a model.
  const test::CommandResult m =
      test::runCommand(cli() + " trace-scene " + test::shellQuote(scene) +
                           " --as mesh --size 16x8 -o " + test::shellQuote(dir.file("mesh")),
                       dir);
  ASSERT_EQ(m.exit_code, 0) << m.out << m.err;
  EXPECT_NE(m.out.find("16x8"), std::string::npos) << m.out;
  const std::string noModel =
      test::writeFile(dir.file("nomodel.json"), R"({"objects": [{"mesh": "sphere.off"}]})");
  const test::CommandResult e =
      test::runCommand(cli() + " trace-scene " + test::shellQuote(noModel) + " --as relief -o " +
                           test::shellQuote(dir.file("x")),
                       dir);
  EXPECT_EQ(e.exit_code, int(ExitCode::BadInput)) << e.out << e.err;
  EXPECT_NE(e.err.find("nomodel.json: object 0 has no model"), std::string::npos) << e.err;
}

// compare-scene's bars. The relief surface lies within a fraction of a texel of the mesh (grid 4,
// T = 32 here: a texel is 1/128 of the grid, ~1.6% of the sphere's diameter), so primary rays
// agree except on silhouette pixels whose centre passes between the two surfaces, and where both
// hit, the points lie within a small part of a texel. Measured (2026-12-24): all 1024 primary
// rays the same hit or miss (752 hits on both, 589 of them on the ground, where both are exact),
// position error p99 9.2e-5 of the objects' diagonal, largest 6.1e-4. Bounds: 2 rays of 1024
// (none measured: room for another ISA's Embree to flip a silhouette pixel or two) and 3.3x the
// p99; the 163 hits on the spheres set the p99 (a texel is about 3e-3 of the diagonal), and a
// relief surface a fifth of a texel off on a twentieth of them fails it.
constexpr double kMinPrimaryAgreement = 0.998;
constexpr double kMaxPrimaryP99 = 3e-4;

TEST(SceneCli, CompareSceneAgreesOnASmallScene) {
  test::TempDir dir;
  const std::string scene = writeSmallScene(dir);
  const std::string out = dir.file("cmp");
  const test::CommandResult r =
      test::runCommand(cli() + " compare-scene " + test::shellQuote(scene) + " --no-html -o " +
                           test::shellQuote(out),
                       dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const json report = json::parse(test::readFile((fs::path(out) / "report.json").string()));
  const json& p = report["summary"]["primary"];
  EXPECT_GE(p["hit_agreement"].get<double>(), kMinPrimaryAgreement) << p.dump();
  EXPECT_LE(p["position_error"]["p99"].get<double>(), kMaxPrimaryP99) << p.dump();
  EXPECT_TRUE(fs::is_regular_file(fs::path(out) / "view_6" / "error_primary.png"));
  EXPECT_TRUE(fs::is_regular_file(fs::path(out) / "view_6" / "relief" / "primary.exr"));
  EXPECT_TRUE(report["summary"]["primary"]["by_cell_class"].contains("left")) << p.dump();
}

}  // namespace
}  // namespace cr
