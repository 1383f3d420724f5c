// SPDX-License-Identifier: MIT
// The skip search (shaders/relief_skip.glsl) against the linear search it replaced
// (relief_trace.glsl's traceRelief), and the skip tables (src/cuberelief/search/skip_grid.h)
// against the inside test they summarize.
//
// The skip search visits the linear search's lattice points, takes the state of those in empty
// boxes from the tables (proved constant there) and refines by regula falsi instead of bisection.
// So both bracket a crossing between the same two points, and find the same one wherever that
// bracket holds one crossing. Where it holds several (a sliver of the stored surface narrower than
// a linear step, on a few tenths of a percent of the hits), bisection and regula falsi may settle
// on different ones; neither is the more accurate there, which the comparison with Embree checks.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <cuberelief/construction/construction.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/render/integrator.h>
#include <cuberelief/search/relief_cpu.h>
#include <cuberelief/search/relief_cpu_env.h>
#include <cuberelief/search/skip_grid.h>
#include "same_rays.h"
#include "sphere_model.h"
#include "test_util.h"

namespace cr {
namespace {

using test::sameRays;
using test::traceAll;

// Hit or miss the same as the linear search on all but one ray in 10^4. Measured: at least 0.99992
// per model and kind (one ray in 12,000 of armadillo's refracted legs; all others 0.99994 to 1).
constexpr double kMinHitAgreement = 0.9999;
// Both hits within 1e-4 of the diagonal on this fraction of the common
// hits. Measured 0.9957 to 0.9990: the rest are the several-crossing brackets above. A search that
// misreads the tables or refines to the wrong place lands far below (a bug in the Illinois
// halving measured 0.95).
constexpr double kMaxPositionError = 1e-4;
constexpr double kMinCloseFraction = 0.99;
// Accuracy against Embree where all three hit, 99th percentile of the distance (fraction of the
// diagonal): the skip search's at most this times the linear search's. Measured 0.96 to 1.03, and
// 1.056 on armadillo's refracted legs once the start band stopped at sheets facing the ray (both
// searches' p99 fell by a third, the linear's a little more: 1.77e-3 -> 1.20e-3 against 1.81e-3 ->
// 1.26e-3; the 91 rays of 27800 whose errors differ by more than 2e-4 of the diagonal differ both
// ways, in far exits bracketed between different lattice points).
constexpr double kMaxP99Ratio = 1.10;

struct KindAgreement {
  size_t rays = 0, same = 0, both = 0, close = 0;
  double samplesLinear = 0.0, samplesSkip = 0.0;
  std::vector<double> linearErrors, skipErrors;  // to Embree, where all three hit
  void add(const Hit& a, const Hit& b, const Hit& ref, float diagonal) {
    ++rays;
    same += a.hit == b.hit;
    samplesLinear += a.samples;
    samplesSkip += b.samples;
    if (!(a.hit && b.hit)) return;
    ++both;
    close += glm::length(a.p - b.p) / diagonal <= kMaxPositionError;
    if (ref.hit) {
      linearErrors.push_back(glm::length(a.p - ref.p) / diagonal);
      skipErrors.push_back(glm::length(b.p - ref.p) / diagonal);
    }
  }
};

double percentile99(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[size_t(0.99 * double(v.size() - 1))];
}

EmbreeDevice& device() {
  static EmbreeDevice d;
  return d;
}

Mesh loadDefaultModel(const std::string& name) {
  const std::string path = std::string(CUBERELIEF_SOURCE_DIR) + "/data/meshes/" + name + ".off";
  if (!std::filesystem::exists(path))
    ADD_FAILURE() << path << " missing: run scripts/fetch-data.sh";
  return loadMesh(path);
}

class ReliefSkipAgrees : public ::testing::TestWithParam<std::string> {};

TEST_P(ReliefSkipAgrees, WithTheLinearSearchOnTheDefaultModels) {
  const Mesh mesh = loadDefaultModel(GetParam());
  ASSERT_FALSE(mesh.triangles.empty());
  const Representation rep = buildRepresentation(mesh, BuildOptions{}, device());
  EmbreeBackend embree(device(), mesh);
  ReliefSearchOptions linearOptions;
  linearOptions.search = ReliefSearch::Linear;
  ReliefCpuBackend linear(rep, linearOptions);
  ReliefCpuBackend skip(rep);
  const float diagonal = glm::length(mesh.bounds.hi - mesh.bounds.lo);
  KindAgreement kinds[kRayKindCount];
  for (int view : {0, 3, 5, 6, 9, 11}) {
    const Camera cam = standardView(view, mesh.bounds, 192, 192);
    const std::vector<std::vector<Ray>> rays = sameRays(embree, cam);
    for (int k = 0; k < kRayKindCount; ++k) {
      const std::vector<Ray>& batch = rays[size_t(k)];
      const std::vector<Hit> a = traceAll(linear, batch), b = traceAll(skip, batch),
                             ref = traceAll(embree, batch);
      for (size_t i = 0; i < batch.size(); ++i)
        if (batch[i].tmax > batch[i].tmin) kinds[k].add(a[i], b[i], ref[i], diagonal);
    }
  }
  for (int k = 0; k < kRayKindCount; ++k) {
    const KindAgreement& a = kinds[k];
    const double same = double(a.same) / double(std::max<size_t>(1, a.rays));
    const double close = double(a.close) / double(std::max<size_t>(1, a.both));
    const double p99Linear = percentile99(a.linearErrors), p99Skip = percentile99(a.skipErrors);
    std::printf(
        "%s %s: %zu rays, hit or miss the same %.5f, within %g of the diagonal %.4f, "
        "p99 to Embree %.3g (linear) %.3g (skip), samples per ray %.2f -> %.2f\n",
        GetParam().c_str(), rayKindName(RayKind(k)), a.rays, same, kMaxPositionError, close,
        p99Linear, p99Skip, a.samplesLinear / double(a.rays), a.samplesSkip / double(a.rays));
    SCOPED_TRACE(rayKindName(RayKind(k)));
    ASSERT_GT(a.rays, 20000u);
    EXPECT_GE(same, kMinHitAgreement);
    EXPECT_GE(close, kMinCloseFraction);
    EXPECT_LE(p99Skip, kMaxP99Ratio * p99Linear);
    // Fewer samples is the point (per hitting ray, which the bench measures).
    EXPECT_LT(a.samplesSkip, 0.7 * a.samplesLinear);
  }
}

INSTANTIATE_TEST_SUITE_P(DefaultModels, ReliefSkipAgrees,
                         ::testing::Values("bunny00", "armadillo", "refined_elephant"));

// The tables against the inside test they summarize: at random points of every G cell, an empty
// sub-cell's stored state is the maps' answer (the emptiness is proved, so not one may differ),
// and an empty box of a W or B cell's reach holds cells of its kind only.
TEST(SkipGrid, EmptySubcellsHoldTheInsideTestsAnswer) {
  const Mesh mesh = loadDefaultModel("bunny00");
  ASSERT_FALSE(mesh.triangles.empty());
  // N = 8 (194 G cells): the tables' logic is the same at every N, and the exhaustive box checks
  // below grow with the cells (at the default N = 16 they take 5 minutes under the sanitizers).
  BuildOptions options;
  options.grid = 8;
  const Representation rep = buildRepresentation(mesh, options, device());
  for (int subcells : {4, 8, 16}) {
    const SkipGrid grid = buildSkipGrid(rep, subcells);
    const std::vector<int32_t> kinds = buildCellEntryTable(rep);
    glsl::ReliefCpuEnv env = reliefCpuEnv(rep, kinds.data(), &grid);
    const auto params = reliefParams(rep, ReliefSearchOptions{}, subcells);
    const int n = rep.grid_n, b = subcells;
    test::SplitMix64 rng(0x5eed + uint64_t(subcells));
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    size_t empty = 0, wrong = 0;
    for (int i = 0; i < 200000; ++i) {
      const uint32_t g = uint32_t(rng() % rep.cells.size());
      const uint32_t c = rep.cells[g].cell;
      const glm::ivec3 cell(int(c % uint32_t(n)), int(c / uint32_t(n) % uint32_t(n)),
                            int(c / uint32_t(n * n)));
      const glm::vec3 q(u(rng), u(rng), u(rng));
      const glm::ivec3 s =
          glm::clamp(glm::ivec3(glm::floor(q * float(b))), glm::ivec3(0), glm::ivec3(b - 1));
      const uint8_t code =
          grid.codes[size_t(g) * size_t(b * b * b) + size_t(s.x + b * (s.y + b * s.z))];
      if ((code & kSubcellReachMask) == 0) continue;
      ++empty;
      wrong += bool(code & kSubcellInside) != env.skipInsideAt(params, int(g), cell, q);
    }
    EXPECT_GT(empty, 100000u) << "B = " << subcells;
    // Sub-cell boxes: every sub-cell within an empty one's reach is empty, in its G cell.
    for (size_t g = 0; g < rep.cells.size(); ++g) {
      const uint8_t* codes = grid.codes.data() + g * size_t(b * b * b);
      for (int z = 0; z < b; ++z)
        for (int y = 0; y < b; ++y)
          for (int x = 0; x < b; ++x) {
            const int r = int(codes[x + b * (y + b * z)] & kSubcellReachMask) - 1;
            for (int dz = -r; dz <= r; ++dz)
              for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                  const glm::ivec3 p(x + dx, y + dy, z + dz);
                  if (glm::any(glm::lessThan(p, glm::ivec3(0))) ||
                      glm::any(glm::greaterThanEqual(p, glm::ivec3(b))))
                    continue;
                  ASSERT_NE(codes[p.x + b * (p.y + b * p.z)] & kSubcellReachMask, 0)
                      << "B = " << b << ", G cell " << g << ", sub-cell (" << x << ", " << y << ", "
                      << z << ") reach " << r;
                }
          }
    }
    EXPECT_EQ(wrong, 0u) << "B = " << subcells << ": " << wrong << " of " << empty
                         << " points of empty sub-cells disagree with the maps";
    // W and B boxes: every cell within the reach is of the entry's kind.
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const int32_t e = grid.entries[size_t(x + n * (y + n * z))];
          if (e >= 0) continue;
          const int code = -e - 1, reach = code >> 1;
          const int32_t kind = (code & 1) ? -2 : -1;
          for (int dz = -reach; dz <= reach; ++dz)
            for (int dy = -reach; dy <= reach; ++dy)
              for (int dx = -reach; dx <= reach; ++dx) {
                const glm::ivec3 p(x + dx, y + dy, z + dz);
                if (glm::any(glm::lessThan(p, glm::ivec3(0))) ||
                    glm::any(glm::greaterThanEqual(p, glm::ivec3(n))))
                  continue;
                ASSERT_EQ(kinds[size_t(p.x + n * (p.y + n * p.z))], kind)
                    << "cell (" << x << ", " << y << ", " << z << ") reach " << reach;
              }
        }
  }
}

}  // namespace
}  // namespace cr
