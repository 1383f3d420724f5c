// SPDX-License-Identifier: MIT
// The relief backend on the GPU (gpu/cuberelief/gpu/relief_gpu.h) against the CPU oracle
// (relief_cpu.h), which runs the same relief_trace.glsl, and against analytic spheres; the fragment
// path against the compute path. The CPU versions of the analytic tests are in
// tests/relief_cpu_test.cpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iomanip>
#include <map>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/gpu/relief_gpu.h>
#include <cuberelief/gpu/relief_gpu_layout.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/search/model_bytes.h>
#include <cuberelief/search/relief_cpu.h>
#include "gl_test_support.h"
#include "sphere_model.h"
#include "synthetic_representation.h"

namespace cr {
namespace {

class ReliefGLTest : public test::GlTest {};

constexpr float kRadius = test::kSphereRadius;

// GPU and CPU run the same text, but GLSL allows 2.5-ulp divisions, its own sqrt, and contracts
// a * b + c into fused multiply-adds where C++ does not: a sample right at the stored surface can
// come out on the other side, which moves the refinement's answer by up to its final interval
// (reliefRefinementInterval: 1/2048 cell at the defaults; the skip search sets its probes off the
// crossing so that this is rare) and, once in a while, lets one path see a thin sliver the other
// steps over. Both bounds are per ray; the tests count the rays outside them.
constexpr double kMinHitAgreement = 0.999;
constexpr float kPositionTolCells = 1e-4f;
// Fraction of the rays hit by both whose positions may differ by more than kPositionTolCells:
// those whose refinement went the other way at one probe. Measured on llvmpipe with the skip
// search: 1 to 4 rays in 2,300 to 4,200 (0.02% to 0.1%, worst 2.2e-4 cells), so 0.1%.
constexpr double kMaxPositionOutliers = 0.001;
// GPU against CPU on random rays (checkAgainstCpu), measured on llvmpipe (2026-12-18), both map
// storages: every ray agrees (15,000 on three models), every common hit within 4e-6 cells, t
// within 4e-6 cells, normals within 0.034 degrees, colors equal, 7999 of 8000 rays with the same
// sample count. The bounds leave another GL implementation's rounding one ray in 10^4 (hit or
// miss), 5 in 10^4 (position), 1e-4 cells in t (25x), 0.1 degrees (3x), one color code.
constexpr double kMinRandomRayAgreement = 0.9999;
constexpr double kMaxRandomRayPositionOutliers = 0.0005;
constexpr float kMaxTDifferenceCells = 1e-4f;
constexpr float kMaxNormalDifferenceDeg = 0.1f;
constexpr float kMaxColorDifference = 1.0f / 255.0f;
constexpr double kMinSameSamples = 0.999;

using Model = test::MeshModel;

EmbreeDevice& embreeDevice() {
  static EmbreeDevice device;
  return device;
}

const Model& sphereModel(int grid, int tex) {
  static std::map<std::pair<int, int>, Model> cache;
  auto it = cache.find({grid, tex});
  if (it != cache.end()) return it->second;
  Model m = test::buildSphereModel(grid, tex, 6);
  return cache.emplace(std::make_pair(grid, tex), std::move(m)).first->second;
}

const Model& torusModel() {
  static const Model m = [] {
    Model t{makeTorus(1.0f, 0.35f, 96, 48), {}};
    BuildOptions o;
    o.grid = 8;
    t.rep = buildRepresentation(t.mesh, o, embreeDevice());
    return t;
  }();
  return m;
}

// A sphere with its top cap cut off, two-sided (an open surface: representation.h SurfaceRule).
const Model& openSphereModel() {
  static const Model m = [] {
    Model t{makeIcosphere(5, kRadius), {}};
    std::erase_if(t.mesh.triangles, [&](const glm::uvec3& f) {
      return t.mesh.positions[f.x].z + t.mesh.positions[f.y].z + t.mesh.positions[f.z].z > 1.8f;
    });
    BuildOptions o;
    o.grid = 4;
    o.surface = SurfaceRule::TwoSided;
    t.rep = buildRepresentation(t.mesh, o, embreeDevice());
    return t;
  }();
  return m;
}

// Same bound as relief_cpu_test.cpp's: tessellation, distance quantum, bilinear interpolation on a
// curved surface, the refinement's final interval.
float sphereHitTolerance(const Representation& rep, const ReliefSearchOptions& s) {
  const float cell = rep.cell_size;
  const float texel = cell / float(rep.texture_size);
  const float tess = 1.2e-4f * kRadius;
  const float quantum = 0.87f * cell / 65534.0f;
  const float bilinear = texel * texel / (8.0f * kRadius) + 0.5f * texel * 0.05f;
  const float refinement = reliefRefinementInterval(s, cell, rep.texture_size);
  return tess + quantum + bilinear + refinement + 1e-5f;
}

enum class Origin { OutsideGrid, WhiteCell, GreyCell, InsideObject };
const char* originName(Origin o) {
  switch (o) {
    case Origin::OutsideGrid: return "outside the grid";
    case Origin::WhiteCell: return "in a W cell";
    case Origin::GreyCell: return "in a G cell";
    case Origin::InsideObject: return "inside the object";
  }
  return "?";
}

// `per_kind` random rays for each kind of origin; `inside(p)` is the solid's analytic inside test
// (none: no rays inside the object).
using InsideTest = std::function<bool(glm::vec3)>;
std::vector<std::pair<Ray, Origin>> randomRays(const Representation& rep, const InsideTest& inside,
                                               int per_kind, uint32_t seed) {
  const std::vector<int32_t> entries = buildCellEntryTable(rep);
  const float side = rep.cell_size * float(rep.grid_n);
  const glm::vec3 center = rep.grid_lo + glm::vec3(0.5f * side);
  const bool has_white = std::find(entries.begin(), entries.end(), -1) != entries.end();
  std::vector<std::pair<Ray, Origin>> out;
  for (Origin kind :
       {Origin::OutsideGrid, Origin::WhiteCell, Origin::GreyCell, Origin::InsideObject}) {
    if (kind == Origin::WhiteCell && !has_white) continue;  // one G cell (N = 1) has no W cells
    if (kind == Origin::InsideObject && !inside) continue;
    int made = 0;
    for (uint32_t attempt = 0; made < per_kind && attempt < 1000u * uint32_t(per_kind); ++attempt) {
      // Reseeded per ray, so a failure names a ray that can be rebuilt alone.
      std::mt19937 rng{seed + 7919u * uint32_t(kind) + 104729u * attempt};
      std::normal_distribution<float> g;
      std::uniform_real_distribution<float> u(0.0f, 1.0f);
      const glm::vec3 dir = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
      Ray r;
      r.tmin = 0.0f;
      r.tmax = INFINITY;
      if (kind == Origin::OutsideGrid) {
        // From a sphere around the grid towards a random point of it.
        r.o = center + 1.2f * side * dir;
        const glm::vec3 aim = rep.grid_lo + side * glm::vec3(u(rng), u(rng), u(rng));
        r.d = glm::normalize(aim - r.o);
      } else {
        r.o = rep.grid_lo + side * glm::vec3(u(rng), u(rng), u(rng));
        r.d = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
        const glm::ivec3 c = glm::clamp(glm::ivec3(glm::floor((r.o - rep.grid_lo) / rep.cell_size)),
                                        glm::ivec3(0), glm::ivec3(rep.grid_n - 1));
        const int32_t e = entries[size_t(c.x + rep.grid_n * (c.y + rep.grid_n * c.z))];
        const bool ok = kind == Origin::WhiteCell  ? e == -1
                        : kind == Origin::GreyCell ? e >= 0
                                                   : inside(r.o);
        if (!ok) continue;
      }
      out.emplace_back(r, kind);
      ++made;
    }
    EXPECT_EQ(made, per_kind) << "could not place rays " << originName(kind);
  }
  return out;
}

struct Agreement {
  size_t rays = 0, agree = 0, both = 0, close = 0;
  double worst = 0.0;  // cells
};

Agreement compare(const std::vector<Hit>& a, const std::vector<Hit>& b, float cell) {
  Agreement r;
  r.rays = a.size();
  for (size_t i = 0; i < a.size(); ++i) {
    r.agree += a[i].hit == b[i].hit;
    if (!(a[i].hit && b[i].hit)) continue;
    ++r.both;
    const double d = glm::length(a[i].p - b[i].p) / cell;
    r.close += d <= kPositionTolCells;
    r.worst = std::max(r.worst, d);
  }
  return r;
}

void expectAgreement(const Agreement& r, double minAgree, double maxOutliers, const char* what) {
  EXPECT_GE(double(r.agree) / double(r.rays), minAgree)
      << what << ": " << r.agree << " of " << r.rays << " rays agree on hit or miss";
  ASSERT_GT(r.both, 0u) << what;
  EXPECT_GE(double(r.close) / double(r.both), 1.0 - maxOutliers)
      << what << ": " << r.close << " of " << r.both << " common hits within " << kPositionTolCells
      << " cells; worst " << r.worst << " cells";
}

TEST_F(ReliefGLTest, LayoutMatchesTheDriver) {
  ReliefGpuBackend backend(context(), sphereModel(1, 64).rep);
  // The compute program declares the ray and hit records, the fragment path's vertex shader the
  // G-cell records (the search reads those through a buffer texture, texel by texel, as the C++
  // struct lays them out); ask the driver where it put each member.
  std::vector<std::string> files = reliefSearchShaderFiles();
  files.push_back("relief_batch.comp");
  GlProgram program = buildComputeProgram(files);
  GlProgram cells = buildProgram(
      "relief cells",
      {{GL_VERTEX_SHADER,
        {embeddedShaderFile("relief_layout.glsl"), embeddedShaderFile("relief_cells.vert")}},
       {GL_FRAGMENT_SHADER,
        {embeddedShaderFile("relief_layout.glsl"),
         {"main.frag", "out vec4 color;\nvoid main() { color = vec4(1.0); }\n"}}}});
  auto query = [&](const GlProgram& p, const char* name, GLenum property) {
    const GLuint index = glGetProgramResourceIndex(p.id(), GL_BUFFER_VARIABLE, name);
    EXPECT_NE(index, GL_INVALID_INDEX) << name;
    GLint value = -1;
    glGetProgramResourceiv(p.id(), GL_BUFFER_VARIABLE, index, 1, &property, 1, nullptr, &value);
    return value;
  };
  using glsl::ReliefGpuCell;
  using glsl::ReliefGpuHit;
  using glsl::ReliefGpuRay;
  EXPECT_EQ(query(program, "reliefRays[0].originTmin", GL_OFFSET),
            GLint(offsetof(ReliefGpuRay, originTmin)));
  EXPECT_EQ(query(program, "reliefRays[0].directionTmax", GL_OFFSET),
            GLint(offsetof(ReliefGpuRay, directionTmax)));
  EXPECT_EQ(query(program, "reliefRays[0].originTmin", GL_TOP_LEVEL_ARRAY_STRIDE),
            GLint(sizeof(ReliefGpuRay)));
  EXPECT_EQ(query(program, "reliefHits[0].positionT", GL_OFFSET),
            GLint(offsetof(ReliefGpuHit, positionT)));
  EXPECT_EQ(query(program, "reliefHits[0].normalSamples", GL_OFFSET),
            GLint(offsetof(ReliefGpuHit, normalSamples)));
  EXPECT_EQ(query(program, "reliefHits[0].colorHit", GL_OFFSET),
            GLint(offsetof(ReliefGpuHit, colorHit)));
  EXPECT_EQ(query(program, "reliefHits[0].positionT", GL_TOP_LEVEL_ARRAY_STRIDE),
            GLint(sizeof(ReliefGpuHit)));
  EXPECT_EQ(query(cells, "reliefCells[0].origin", GL_OFFSET),
            GLint(offsetof(ReliefGpuCell, origin)));
  EXPECT_EQ(query(cells, "reliefCells[0].axis", GL_OFFSET), GLint(offsetof(ReliefGpuCell, axis)));
  EXPECT_EQ(query(cells, "reliefCells[0].meta", GL_OFFSET), GLint(offsetof(ReliefGpuCell, meta)));
  EXPECT_EQ(query(cells, "reliefCells[0].origin", GL_TOP_LEVEL_ARRAY_STRIDE),
            GLint(sizeof(ReliefGpuCell)));
  // The representation's bytes: entries, records, one face-layer word per face, the maps, which
  // take the same bytes either way (one slice per layer here, an even texel count; a sphere seen
  // from its center crosses each line once, so there are no extra layers), and the skip search's
  // tables.
  const Representation& rep = sphereModel(1, 64).rep;
  ASSERT_EQ(rep.extra_layers, 0u);
  const SkipGrid skip = buildSkipGrid(rep, backend.options().subcells);
  EXPECT_EQ(backend.skipGridBytes(), skip.bytes());
  // A sphere has no colors: the maps are distance, normal and status, plus the one-word color
  // buffer (or one-texel texture) a model without color maps binds.
  ASSERT_FALSE(rep.hasColorMaps());
  const size_t expected = 4u * size_t(rep.grid_n * rep.grid_n * rep.grid_n) +
                          48 * rep.cells.size() + 4u * rep.layer_count +
                          size_t(rep.layer_count) * rep.texelsPerLayer() * 4u +
                          4u * statusWordCount(rep.firstLayerTexels()) + 4u + skip.bytes();
  EXPECT_EQ(backend.mapStorage(), MapStorage::Buffers);
  EXPECT_EQ(backend.representationBytes(), expected);
  // What `info` and the reports call the model's total (model_bytes.h) is what this backend holds.
  EXPECT_EQ(modelBytes(rep, backend.options().subcells).total + 4u, expected);  // the one word
  ReliefGpuBackend textures(context(), rep, {}, ReliefGpuOptions{MapStorage::Textures});
  EXPECT_EQ(textures.mapStorage(), MapStorage::Textures);
  EXPECT_EQ(textures.representationBytes(), expected);
  EXPECT_EQ(textures.mapTilesPerSlice(), 1);
}

void checkAgainstCpu(GlContext& context, const Representation& rep, const InsideTest& inside,
                     int per_kind, const std::string& what, MapStorage storage) {
  ReliefCpuBackend cpu(rep);
  ReliefGpuBackend gpu(context, rep, {}, ReliefGpuOptions{storage});
  const auto tagged = randomRays(rep, inside, per_kind, 1234u);
  std::vector<Ray> rays;
  for (const auto& [r, kind] : tagged) rays.push_back(r);
  std::vector<Hit> a(rays.size()), b(rays.size());
  cpu.trace(rays, a, BatchHints{});
  gpu.trace(rays, b, BatchHints{});
  // The first few disagreements, with their origin kind, say where a difference comes from.
  std::ostringstream details;
  int listed = 0;
  for (size_t i = 0; i < rays.size() && listed < 5; ++i) {
    if (a[i].hit == b[i].hit) continue;
    ++listed;
    details << std::setprecision(9) << "\n  ray " << i << " (" << originName(tagged[i].second)
            << ") o (" << rays[i].o.x << ", " << rays[i].o.y << ", " << rays[i].o.z << ") d ("
            << rays[i].d.x << ", " << rays[i].d.y << ", " << rays[i].d.z << "): CPU "
            << (a[i].hit ? "hit" : "miss") << " at t " << a[i].t << ", GPU "
            << (b[i].hit ? "hit" : "miss") << " at t " << b[i].t;
  }
  const Agreement all = compare(b, a, rep.cell_size);
  std::printf(
      "%s: %zu of %zu rays agree; %zu of %zu common hits within %g cells, worst %.3g cells\n",
      what.c_str(), all.agree, all.rays, all.close, all.both, double(kPositionTolCells), all.worst);
  expectAgreement(all, kMinRandomRayAgreement, kMaxRandomRayPositionOutliers,
                  (what + details.str()).c_str());
  // Where both hit the same point, the rest of the hit must be the same too: t, and the shading
  // normal and color both paths read from the maps (the texture path through its own sampler
  // code, which the positions alone would not check).
  const float tolWorld = kPositionTolCells * rep.cell_size;
  float worstT = 0.0f, worstNormalDeg = 0.0f, worstColor = 0.0f;
  size_t compared = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!a[i].hit || !b[i].hit || glm::length(a[i].p - b[i].p) > tolWorld) continue;
    ++compared;
    worstT = std::max(worstT, std::abs(a[i].t - b[i].t));
    const float cosine =
        std::clamp(glm::dot(glm::normalize(a[i].n), glm::normalize(b[i].n)), -1.0f, 1.0f);
    worstNormalDeg = std::max(worstNormalDeg, glm::degrees(std::acos(cosine)));
    const glm::vec3 dc = glm::abs(a[i].color - b[i].color);
    worstColor = std::max(worstColor, std::max(dc.x, std::max(dc.y, dc.z)));
  }
  std::printf(
      "%s: of %zu hits at one point: worst t difference %.3g cells, normal %.3g deg, color %.3g\n",
      what.c_str(), compared, double(worstT / rep.cell_size), double(worstNormalDeg),
      double(worstColor));
  EXPECT_LE(worstT, kMaxTDifferenceCells * rep.cell_size) << what;
  EXPECT_LE(worstNormalDeg, kMaxNormalDifferenceDeg) << what;
  EXPECT_LE(worstColor, kMaxColorDifference) << what;
  // Samples: the same search, so the same count wherever both took the same path.
  size_t same_samples = 0;
  for (size_t i = 0; i < rays.size(); ++i) same_samples += a[i].samples == b[i].samples;
  std::printf("%s: %zu of %zu rays take the same number of samples\n", what.c_str(), same_samples,
              rays.size());
  EXPECT_GE(double(same_samples) / double(rays.size()), kMinSameSamples) << what;
}

TEST_F(ReliefGLTest, AgreesWithTheCpuOracleOnRandomRays) {
  const InsideTest inSphere = [](glm::vec3 p) { return glm::length(p) < kRadius; };
  const InsideTest inTorus = [](glm::vec3 p) {
    const float q = std::sqrt(p.x * p.x + p.y * p.y) - 1.0f;
    return q * q + p.z * p.z < 0.35f * 0.35f;
  };
  for (MapStorage storage : {MapStorage::Buffers, MapStorage::Textures}) {
    const std::string maps = std::string(", maps in ") + mapStorageName(storage);
    checkAgainstCpu(context(), sphereModel(1, 64).rep, inSphere, 1000, "icosphere, N = 1" + maps,
                    storage);
    checkAgainstCpu(context(), torusModel().rep, inTorus, 2000, "torus, N = 8" + maps, storage);
    checkAgainstCpu(context(), openSphereModel().rep, inSphere, 1000,
                    "open sphere, two-sided, N = 4" + maps, storage);
  }
}

// Hit or miss and position against the analytic sphere; rays within a few texels of the silhouette
// may go either way (the maps' resolution), all others must agree.
void checkSphereImage(const Model& m, const Camera& cam, const std::vector<Hit>& hits, float tol,
                      const std::string& what) {
  const std::vector<Ray> rays = cam.generateRays();
  size_t n_hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const float b = glm::dot(rays[i].o, rays[i].d);
    const float disc = b * b - (glm::dot(rays[i].o, rays[i].o) - kRadius * kRadius);
    const float impact = std::sqrt(std::max(0.0f, glm::dot(rays[i].o, rays[i].o) - b * b));
    if (std::abs(impact - kRadius) < 4.0f * m.rep.cell_size / float(m.rep.texture_size)) continue;
    ASSERT_EQ(hits[i].hit, disc > 0.0f) << what << " pixel " << i;
    if (!hits[i].hit) continue;
    ++n_hits;
    EXPECT_NEAR(glm::length(hits[i].p), kRadius, tol) << what << " pixel " << i;
    EXPECT_NEAR(hits[i].t, -b - std::sqrt(disc), tol) << what << " pixel " << i;
    EXPECT_GT(glm::dot(hits[i].n, glm::normalize(hits[i].p)), std::cos(glm::radians(2.0f)))
        << what << " pixel " << i;
    EXPECT_EQ(hits[i].ng, hits[i].n) << what << " pixel " << i;
    EXPECT_EQ(hits[i].prim, kNoPrim) << what << " pixel " << i;
    EXPECT_GT(hits[i].samples, 0.0f) << what << " pixel " << i;
  }
  EXPECT_GT(n_hits, 300u) << what;
}

TEST_F(ReliefGLTest, SphereInOneCellHitsTheSphereOnBothPaths) {
  const Model& m = sphereModel(1, 64);
  ASSERT_EQ(m.rep.cells.size(), 1u);
  ReliefGpuBackend gpu(context(), m.rep);
  const float tol = sphereHitTolerance(m.rep, gpu.options());
  for (int view : {0, 3, 6, 11}) {
    const Camera cam = standardView(view, m.mesh.bounds, 48, 48);
    const std::vector<Ray> rays = cam.generateRays();
    std::vector<Hit> hits(rays.size());
    gpu.traceCompute(rays, hits);
    checkSphereImage(m, cam, hits, tol, "compute, view " + std::to_string(view));
    gpu.traceFragment(cam, rays, hits);
    checkSphereImage(m, cam, hits, tol, "fragment, view " + std::to_string(view));
  }
}

TEST_F(ReliefGLTest, RaysThatMissTheGridMissWithoutALookup) {
  const Model& m = sphereModel(1, 64);
  ReliefGpuBackend gpu(context(), m.rep);
  std::vector<Ray> rays;
  const glm::vec3 far = m.rep.grid_lo + glm::vec3(3.0f * m.rep.cell_size * float(m.rep.grid_n));
  for (int i = 0; i < 100; ++i) {
    Ray r;
    r.o = far + glm::vec3(float(i), 0.0f, 0.0f);
    r.d = glm::normalize(glm::vec3(1.0f, 0.2f, 0.1f));  // away from the grid
    r.tmax = INFINITY;
    rays.push_back(r);
    r.d = glm::vec3(0, 0, 1);  // parallel to the grid's face planes, outside them
    rays.push_back(r);
    // Through the sphere, but inactive (tmax <= tmin) or ending before the grid.
    r.o = glm::vec3(0.0f, 0.0f, -5.0f);
    r.tmin = 1.0f;
    r.tmax = 1.0f;
    rays.push_back(r);
    r.tmin = 0.0f;
    r.tmax = 2.0f;
    rays.push_back(r);
  }
  std::vector<Hit> hits(rays.size());
  gpu.trace(rays, hits, BatchHints{});
  for (size_t i = 0; i < hits.size(); ++i) {
    EXPECT_FALSE(hits[i].hit) << "ray " << i;
    EXPECT_EQ(hits[i].samples, 0.0f) << "no lookup outside the grid, ray " << i;
  }
}

TEST_F(ReliefGLTest, RaysStartingInsideTheSphereExitWhereTheAnalyticAnswerSays) {
  const Model& m = sphereModel(4, 64);
  ReliefGpuBackend gpu(context(), m.rep);
  const float tol = sphereHitTolerance(m.rep, gpu.options());
  std::vector<Ray> rays(2000);
  for (size_t i = 0; i < rays.size(); ++i) {
    std::mt19937 rng{uint32_t(i)};
    std::normal_distribution<float> g;
    const glm::vec3 o = 0.6f * kRadius * glm::normalize(glm::vec3(g(rng), g(rng), g(rng))) *
                        std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
    rays[i].o = o;
    rays[i].d = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
    rays[i].tmax = INFINITY;
  }
  std::vector<Hit> hits(rays.size());
  gpu.trace(rays, hits, BatchHints{});
  for (size_t i = 0; i < rays.size(); ++i) {
    const float b = glm::dot(rays[i].o, rays[i].d);
    const float t_exit =
        -b + std::sqrt(b * b - (glm::dot(rays[i].o, rays[i].o) - kRadius * kRadius));
    ASSERT_TRUE(hits[i].hit) << "ray " << i;
    EXPECT_NEAR(hits[i].t, t_exit, 2.0f * tol) << "ray " << i;  // oblique exits: / cos, up to 2x
    EXPECT_GT(glm::dot(hits[i].n, rays[i].d), 0.0f)
        << "the exit sees the outward normal, ray " << i;
  }
}

// A batch longer than one dispatch gives the hits its rays give alone.
TEST_F(ReliefGLTest, LongBatchesSplitIntoDispatchesGiveTheSameHits) {
  const Model& m = sphereModel(1, 64);
  ReliefGpuBackend gpu(context(), m.rep);
  const Camera cam = standardView(6, m.mesh.bounds, 64, 64);
  const std::vector<Ray> image = cam.generateRays();
  std::vector<Ray> rays;
  while (rays.size() < kMaxRaysPerDispatch + 1000)
    rays.insert(rays.end(), image.begin(), image.end());
  std::vector<Hit> once(image.size()), all(rays.size());
  gpu.trace(image, once, BatchHints{});
  gpu.trace(rays, all, BatchHints{});
  EXPECT_EQ(gpu.lastTiming().dispatches, 2u);
  EXPECT_EQ(gpu.lastTiming().rays, rays.size());
  EXPECT_GT(gpu.lastTiming().wall_seconds, 0.0);
  EXPECT_GT(gpu.lastTiming().device_seconds, 0.0);
  EXPECT_GE(gpu.lastTiming().gpu_seconds, 0.0);  // about 0 for compute on llvmpipe (relief_gpu.h)
  EXPECT_EQ(gpu.totalTiming().batches, 2u);
  for (size_t i = 0; i < rays.size(); ++i) {
    const Hit& a = once[i % image.size()];
    const Hit& b = all[i];
    ASSERT_EQ(a.hit, b.hit) << "ray " << i;
    ASSERT_EQ(a.t, b.t) << "ray " << i;
    ASSERT_EQ(a.samples, b.samples) << "ray " << i;
  }
}

// A fine grid and many steps raise the worst case per ray; the dispatches shrink to match.
TEST_F(ReliefGLTest, DispatchesAreBoundedByTheWorstCaseRay) {
  const Representation rep = testing::makeSyntheticRepresentation(5, 64, 8, 16);
  ReliefSearchOptions search;
  search.linear_steps = 256;
  ReliefGpuBackend gpu(context(), rep, search);
  const size_t worst = 2 * 64 * (256 + 3) + 4 + size_t(search.binary_steps);
  EXPECT_EQ(gpu.raysPerDispatch(), kMaxSamplesPerDispatch / worst);
  std::vector<Ray> rays(3 * gpu.raysPerDispatch() + 1);  // inactive rays: tmax == tmin
  std::vector<Hit> hits(rays.size());
  gpu.trace(rays, hits, BatchHints{});
  EXPECT_EQ(gpu.lastTiming().dispatches, 4u);
  for (const Hit& h : hits) ASSERT_FALSE(h.hit);
}

// The fragment path searches each G cell from its box entry (the paper's method); the compute
// path the whole grid from the ray's start. Their samples fall at different places along the ray,
// so the positions agree to the refinement's final interval, not bit for bit. On a sphere at N = 4
// the maps are consistent from cell to cell and the two agree on every ray. Where they are not
// (thin slivers of surface in a cell, faces whose points lie inside the solid:
// src/DESIGN.md 3.1-3.2, e.g. a torus at N = 8) the two paths err differently: 0.1% to 0.8% of the
// rays differ in hit or miss there and 5% to 10% of the common hits by more than a refinement
// interval.
TEST_F(ReliefGLTest, FragmentPathAgreesWithTheComputePathOnPrimaryRays) {
  for (const Model* model : {&sphereModel(4, 64), &openSphereModel()}) {
    const Model& m = *model;
    SCOPED_TRACE(surfaceRuleName(m.rep.surface));
    for (MapStorage storage : {MapStorage::Buffers, MapStorage::Textures}) {
      ReliefGpuBackend gpu(context(), m.rep, {}, ReliefGpuOptions{storage});
      const float refinement = reliefRefinementInterval(gpu.options(), 1.0f, m.rep.texture_size);
      for (int view : {0, 4, 6, 13}) {
        const Camera cam = standardView(view, m.mesh.bounds, 96, 96);
        const std::vector<Ray> rays = cam.generateRays();
        std::vector<Hit> compute(rays.size()), fragment(rays.size());
        gpu.traceCompute(rays, compute);
        gpu.setCamera(cam);
        gpu.setPrimaryPath(PrimaryPath::Fragment);
        gpu.trace(rays, fragment, BatchHints{true, cam.width});
        EXPECT_EQ(gpu.lastTiming().dispatches, 1u) << "one draw: the fragment path ran";
        size_t agree = 0, both = 0, close = 0;
        double worst = 0.0;
        for (size_t i = 0; i < rays.size(); ++i) {
          agree += compute[i].hit == fragment[i].hit;
          if (!(compute[i].hit && fragment[i].hit)) continue;
          ++both;
          const double d = glm::length(compute[i].p - fragment[i].p) / m.rep.cell_size;
          close += d <= 2.0 * refinement;
          worst = std::max(worst, d);
          // The same point has the same normal; the rare other point (two-sided: one pixel in 2000,
          // a sheet within the cell-exit nudge, sampled on one side of the boundary by one path
          // only) is counted by `close` below.
          if (d <= 2.0 * refinement) {
            EXPECT_GT(glm::dot(compute[i].n, fragment[i].n), 0.99f)
                << "view " << view << " pixel " << i;
          }
        }
        std::printf(
            "view %d: %zu of %zu rays agree; %zu of %zu common hits within %g cells, worst %.3g\n",
            view, agree, rays.size(), close, both, 2.0 * refinement, worst);
        EXPECT_GE(double(agree) / double(rays.size()), kMinHitAgreement) << "view " << view;
        EXPECT_GE(double(close) / double(both), kMinHitAgreement)
            << "view " << view << ", worst " << worst;
        gpu.setPrimaryPath(PrimaryPath::Compute);
      }
    }
  }
}

// An eye inside the grid, inside a G cell's box: the fragment path draws back faces, which are
// there whether the eye is inside a box or not.
TEST_F(ReliefGLTest, FragmentPathWorksWithTheEyeInsideACell) {
  const Model& m = sphereModel(1, 64);
  ReliefGpuBackend gpu(context(), m.rep);
  Camera cam;
  cam.eye = glm::vec3(0.9f * kRadius);  // inside the one cell's box, outside the sphere
  ASSERT_LT(cam.eye.x, m.rep.grid_lo.x + m.rep.cell_size);
  cam.target = glm::vec3(0.0f);
  cam.width = cam.height = 48;
  cam.fov_y_deg = 60.0f;
  const std::vector<Ray> rays = cam.generateRays();
  std::vector<Hit> compute(rays.size()), fragment(rays.size());
  gpu.traceCompute(rays, compute);
  gpu.traceFragment(cam, rays, fragment);
  size_t hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(compute[i].hit, fragment[i].hit) << "pixel " << i;
    hits += compute[i].hit;
  }
  EXPECT_GT(hits, rays.size() / 4);
}

// More map layers than array slices: the maps are tiled (relief_storage.glsl) and every texel
// must still be where the search looks for it. Synthetic maps of random codes exercise every
// layer; the CPU reads the same codes from the Representation's arrays. (The buffer storage has
// no tiling; the random-ray test above covers it.)
TEST_F(ReliefGLTest, TiledMapsReadTheSameCodes) {
  GLint maxLayers = 0;
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxLayers);
  const int grid = 16;
  int cells = 64;
  Representation rep = testing::makeSyntheticRepresentation(3, grid, 8, cells);
  while (rep.layer_count <= uint32_t(maxLayers) && cells < grid * grid * grid / 2) {
    cells *= 2;
    rep = testing::makeSyntheticRepresentation(3, grid, 8, cells);
  }
  ASSERT_GT(rep.layer_count, uint32_t(maxLayers)) << "could not make enough layers";
  ReliefCpuBackend cpu(rep);
  ReliefGpuBackend gpu(context(), rep, {}, ReliefGpuOptions{MapStorage::Textures});
  EXPECT_GT(gpu.mapTilesPerSlice(), 1);
  const auto tagged = randomRays(rep, InsideTest(), 500, 99u);
  std::vector<Ray> rays;
  for (const auto& [r, kind] : tagged) rays.push_back(r);
  std::vector<Hit> a(rays.size()), b(rays.size());
  cpu.trace(rays, a, BatchHints{});
  gpu.trace(rays, b, BatchHints{});
  const Agreement all = compare(b, a, rep.cell_size);
  std::printf(
      "tiled synthetic maps (%u layers, %d per slice): %zu of %zu rays agree, %zu of %zu "
      "close, worst %.3g cells\n",
      rep.layer_count, gpu.mapTilesPerSlice(), all.agree, all.rays, all.close, all.both, all.worst);
  expectAgreement(all, kMinHitAgreement, kMaxPositionOutliers, "tiled synthetic maps");
}

}  // namespace
}  // namespace cr
