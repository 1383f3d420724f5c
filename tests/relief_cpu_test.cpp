// SPDX-License-Identifier: MIT
// The relief search (shaders/relief_trace.glsl) on the CPU, against analytic spheres and Embree.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <cuberelief/construction/construction.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/render/integrator.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/search/relief_cpu.h>
#include "sphere_model.h"

namespace cr {
namespace {

constexpr float kRadius = test::kSphereRadius;
using SphereModel = test::MeshModel;

SphereModel buildSphere(int grid, int tex) { return test::buildSphereModel(grid, tex, 6); }

// Error bound of a relief hit on the sphere: the tessellation (icosphere level 6 lies within
// 1.2e-4 of the sphere), plus the distance quantum (L / 65534 with L <= sqrt(3)/2 cell), plus
// bilinear interpolation of the distance across a texel on a curved surface (the sagitta of a
// texel-sized chord, ~ texel^2 / (8 r)), plus the search's refinement interval
// (reliefRefinementInterval).
float hitTolerance(const Representation& rep, const ReliefSearchOptions& s) {
  const float cell = rep.cell_size;
  const float texel = cell / float(rep.texture_size);
  const float tess = 1.2e-4f * kRadius;
  const float quantum = 0.87f * cell / 65534.0f;
  const float bilinear = texel * texel / (8.0f * kRadius) + 0.5f * texel * 0.05f;
  const float refinement = reliefRefinementInterval(s, cell, rep.texture_size);
  return tess + quantum + bilinear + refinement + 1e-5f;
}

TEST(ReliefCpu, SphereInOneCellHitsTheSphere) {
  const SphereModel m = buildSphere(1, 64);
  ASSERT_EQ(m.rep.cells.size(), 1u);
  ReliefCpuBackend relief(m.rep);
  const float tol = hitTolerance(m.rep, relief.options());
  for (int view : {0, 3, 6, 11}) {
    const Camera cam = standardView(view, m.mesh.bounds, 48, 48);
    const std::vector<Ray> rays = cam.generateRays();
    std::vector<Hit> hits(rays.size());
    relief.trace(rays, hits, BatchHints{true, cam.width});
    size_t n_hits = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      const float b = glm::dot(rays[i].o, rays[i].d);
      const float disc = b * b - (glm::dot(rays[i].o, rays[i].o) - kRadius * kRadius);
      // Rays within a few texels of the silhouette may go either way; all others must agree.
      const float impact = std::sqrt(std::max(0.0f, glm::dot(rays[i].o, rays[i].o) - b * b));
      if (std::abs(impact - kRadius) < 4.0f * m.rep.cell_size / 64.0f) continue;
      ASSERT_EQ(hits[i].hit, disc > 0.0f) << "view " << view << " pixel " << i;
      if (!hits[i].hit) continue;
      ++n_hits;
      EXPECT_NEAR(glm::length(hits[i].p), kRadius, tol) << "view " << view << " pixel " << i;
      // Normals from the normal map: the sphere's normal is the position.
      EXPECT_GT(glm::dot(hits[i].n, glm::normalize(hits[i].p)), std::cos(glm::radians(2.0f)))
          << "view " << view << " pixel " << i;
    }
    EXPECT_GT(n_hits, 300u) << "view " << view;
  }
}

TEST(ReliefCpu, RaysThatMissTheGridMiss) {
  const SphereModel m = buildSphere(2, 32);
  ReliefCpuBackend relief(m.rep);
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
  }
  std::vector<Hit> hits(rays.size());
  relief.trace(rays, hits, BatchHints{});
  for (size_t i = 0; i < hits.size(); ++i) {
    EXPECT_FALSE(hits[i].hit) << "ray " << i;
    EXPECT_EQ(hits[i].samples, 0.0f) << "no lookup outside the grid, ray " << i;
  }
}

TEST(ReliefCpu, RaysStartingInsideTheSphereExitWhereTheAnalyticAnswerSays) {
  const SphereModel m = buildSphere(4, 64);
  ReliefCpuBackend relief(m.rep);
  const float tol = hitTolerance(m.rep, relief.options());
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
  relief.trace(rays, hits, BatchHints{});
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

// Rays of one kind against Embree on the same rays, from four views: primary rays, or the
// secondary rays Embree spawns from its own hits (mirror rays, or the legs inside the solid of the
// refracted rays, which cross B and interior G cells).
struct RayAgreement {
  size_t rays = 0, agree = 0, both = 0, close = 0;
  std::vector<float> errors;  // |relief - Embree| / diagonal where both hit
  double agreement() const { return rays ? double(agree) / double(rays) : 1.0; }
  double closeFraction() const { return both ? double(close) / double(both) : 1.0; }
  double quantile(double q) const {
    if (errors.empty()) return 0.0;
    std::vector<float> e = errors;
    const size_t k = std::min(e.size() - 1, size_t(q * double(e.size())));
    std::nth_element(e.begin(), e.begin() + std::ptrdiff_t(k), e.end());
    return double(e[k]);
  }
};

TEST(ReliefCpu, AgreesWithEmbreeOnABumpySphereWhereTheSurfaceIsInBorderCells) {
  static EmbreeDevice device;
  const Mesh mesh = makeBumpySphere(6, 1.0f, 0.08f, 7.0f);
  BuildOptions o;
  o.grid = 4;
  const Representation rep = buildRepresentation(mesh, o, device);
  ReliefCpuBackend relief(rep);
  EmbreeBackend embree(device, mesh);
  const std::vector<int32_t> entries = buildCellEntryTable(rep);
  const Camera cam = standardView(6, mesh.bounds, 64, 64);
  const std::vector<Ray> rays = cam.generateRays();
  std::vector<Hit> a(rays.size()), b(rays.size());
  relief.trace(rays, a, BatchHints{true, cam.width});
  embree.trace(rays, b, BatchHints{true, cam.width});
  // Interior G cells (case 6, no external face) are counted too: the face-point status answers
  // them (src/DESIGN.md 3.2; InteriorGreyCellsAreDecidedByTheFacePointStatus below).
  constexpr float kClose = 1e-3f;  // of the diagonal
  RayAgreement r;
  for (size_t i = 0; i < rays.size(); ++i) {
    ++r.rays;
    r.agree += a[i].hit == b[i].hit;
    if (a[i].hit && b[i].hit) {
      ++r.both;
      const float e = glm::length(a[i].p - b[i].p) / mesh.bounds.diagonal();
      r.close += e < kClose;
      r.errors.push_back(e);
    }
  }
  // Measured (2026-12-24): all 4096 rays the same hit or miss, 880 hits on both, the largest
  // difference 3.3e-4 of the diagonal, p99 8.4e-5 (another run measured 7.7e-5). Bounds: 2 rays of
  // 4096 and 2 hits of 880 beyond kClose (3x the largest difference), where none are measured, for
  // another ISA's rounding on a grazing ray; p99 3.5x the measured. A search that walks through the
  // bumps or loses the border cells' surface misses by tenths of a texel or more (a texel is 2.3e-3
  // of the diagonal here; kClose is 0.44 of one, the p99 bound 0.13) on many rays.
  EXPECT_GE(r.agreement(), 0.9995);
  EXPECT_GE(r.closeFraction(), 0.997);
  EXPECT_LE(r.quantile(0.99), 3e-4);
  EXPECT_GT(r.both, rays.size() / 8);
  (void)entries;
}

// `select` picks the rays to count by the reference hit (all when empty).
RayAgreement agreeWithEmbree(const Mesh& mesh, const Representation& rep, RayKind kind,
                             const std::function<bool(const Hit&)>& select = {}) {
  static EmbreeDevice device;
  EmbreeBackend embree(device, mesh);
  ReliefCpuBackend relief(rep);
  RayAgreement r;
  for (int view : {0, 3, 6, 11}) {
    const Camera cam = standardView(view, mesh.bounds, 64, 64);
    RenderResult ref = renderAll(embree, cam, IntegratorOptions{});
    RayPass pass;
    pass.rays = ref.pass(kind).rays;
    tracePass(relief, pass, BatchHints{});
    RayPass truth;
    truth.rays = pass.rays;
    tracePass(embree, truth, BatchHints{});
    for (size_t i = 0; i < pass.rays.size(); ++i) {
      if (!(pass.rays[i].tmax > pass.rays[i].tmin)) continue;
      if (select && !select(truth.hits[i])) continue;
      ++r.rays;
      r.agree += pass.hits[i].hit == truth.hits[i].hit;
      if (pass.hits[i].hit && truth.hits[i].hit) {
        ++r.both;
        const float e = glm::length(pass.hits[i].p - truth.hits[i].p) / mesh.bounds.diagonal();
        r.close += e < 0.005f;
        r.errors.push_back(e);
      }
    }
  }
  std::printf("%s rays: %zu, agreement %.5f, close %.5f, error p50 %.2e p90 %.2e p99 %.2e\n",
              rayKindName(kind), r.rays, r.agreement(), r.closeFraction(), r.quantile(0.5),
              r.quantile(0.9), r.quantile(0.99));
  return r;
}

// A torus at N = 8 has interior G cells (case 6): cells the surface cuts whose neighbours are all
// G or B, so their face points can be inside the solid. Rays whose exit lies in one must find it
// by the stored face-point status; with the status cleared (every face point outside, the paper's
// implicit assumption) the same rays go wrong.
TEST(ReliefCpu, InteriorGreyCellsAreDecidedByTheFacePointStatus) {
  static EmbreeDevice device;
  const Mesh mesh = makeTorus(1.0f, 0.45f, 96, 48);
  BuildOptions o;
  o.grid = 8;
  Representation rep = buildRepresentation(mesh, o, device);
  const std::vector<int32_t> entries = buildCellEntryTable(rep);
  size_t interior = 0;
  for (const GreyCellRecord& c : rep.cells) interior += c.external_faces == 0;
  ASSERT_GT(interior, 10u) << "the torus must have interior G cells for this test";
  size_t insideTexels = 0;
  for (size_t t = 0; t < rep.firstLayerTexels(); ++t) insideTexels += rep.insideAt(t);
  EXPECT_GT(insideTexels, 0u);
  const auto inInteriorCell = [&](const Hit& h) {
    if (!h.hit) return false;
    const glm::ivec3 c = glsl::cellContaining(rep.grid_lo, rep.cell_size, rep.grid_n, h.p);
    const int32_t g = entries[size_t(c.x + rep.grid_n * (c.y + rep.grid_n * c.z))];
    return g >= 0 && rep.cells[size_t(g)].external_faces == 0;
  };
  const RayAgreement with = agreeWithEmbree(mesh, rep, RayKind::RefractedInside, inInteriorCell);
  ASSERT_GT(with.rays, 200u);
  // Measured (2026-12-18): 228 rays, all agree, error p99 3.4e-4 of the diagonal; bounds: one
  // ray, and 3x the p99.
  EXPECT_GE(with.agreement(), 0.995);
  EXPECT_GE(with.closeFraction(), 0.995);
  EXPECT_LE(with.quantile(0.99), 1e-3);
  std::fill(rep.status.begin(), rep.status.end(), 0u);
  const RayAgreement without = agreeWithEmbree(mesh, rep, RayKind::RefractedInside, inInteriorCell);
  EXPECT_LT(without.closeFraction(), 0.8) << "the status must be what decides these rays";
}

// Two sheets of surface on one texel line: one stored crossing reads everything behind the first as
// solid (a ghost surface, src/DESIGN.md 3.1); storing both crossings removes it.
TEST(ReliefCpu, SeveralCrossingsPerTexelRemoveGhostSurfaces) {
  static EmbreeDevice device;
  const Mesh mesh = makeTorus(1.0f, 0.3f, 96, 48);
  BuildOptions o;
  o.grid = 2;
  o.max_layers = 1;
  const Representation single = buildRepresentation(mesh, o, device);
  o.max_layers = 4;
  const Representation multi = buildRepresentation(mesh, o, device);
  EXPECT_EQ(single.extra_layers, 0u);
  EXPECT_GT(multi.extra_layers, 0u);
  EXPECT_GT(single.stats.crossings_beyond_layers, 0u);
  EXPECT_EQ(multi.stats.crossings_beyond_layers, 0u);  // a torus crosses a line at most 4 times
  EXPECT_EQ(multi.stats.orientation_breaks, 0u);       // closed and consistently oriented
  const RayAgreement one = agreeWithEmbree(mesh, single, RayKind::Primary);
  const RayAgreement four = agreeWithEmbree(mesh, multi, RayKind::Primary);
  EXPECT_LT(one.closeFraction(), 0.97) << "the single-layer maps must show the ghosts";
  // Measured: agreement 0.99976, close 0.99913, p99 2.5e-3 of the diagonal (the torus at N = 2,
  // T = 64: bilinear patches across a coarse grid); bounds: about 4 rays in 16K each, 2x the p99.
  EXPECT_GE(four.agreement(), 0.9995);
  EXPECT_GE(four.closeFraction(), 0.998);
  EXPECT_LE(four.quantile(0.99), 5e-3);
}

// A closed sphere with one triangle taken out: a hole far smaller than a cell. The flood fill
// cannot leak through it, the cells around it stay G, and the status of their face points comes
// from the orientation of the crossings, not from parity (src/DESIGN.md 3.3), so the relief
// still agrees with Embree everywhere but through the hole itself, built as a solid, two-sided,
// and as `--surface auto` builds it: solid, which meets the error budget (construction.h).
TEST(ReliefCpu, ASmallHoleDoesNotSpoilTheSolid) {
  static EmbreeDevice device;
  Mesh mesh = makeIcosphere(5, 1.0f);
  mesh.triangles.erase(mesh.triangles.begin() + 100);
  mesh.report.boundary_edges = 3;  // as loadMesh counts them
  for (SurfaceRule surface : {SurfaceRule::Solid, SurfaceRule::TwoSided, SurfaceRule::Auto}) {
    SCOPED_TRACE(surfaceRuleName(surface));
    BuildOptions o;
    o.grid = 4;
    o.surface = surface;
    const Representation rep = buildRepresentation(mesh, o, device);
    EXPECT_EQ(rep.surface, surface == SurfaceRule::Auto ? SurfaceRule::Solid : surface)
        << rep.surface_reason;
    // Measured with both rules: every ray agrees, error p99 5.0e-5 (primary) and 2.1e-5 (inside
    // legs) of the diagonal. Bounds: one ray in a thousand (inside legs may leave through the hole
    // in the mesh but never through the relief's solid), 4x the p99.
    const RayAgreement primary = agreeWithEmbree(mesh, rep, RayKind::Primary);
    EXPECT_GE(primary.agreement(), 0.999);
    EXPECT_GE(primary.closeFraction(), 0.999);
    EXPECT_LE(primary.quantile(0.99), 2e-4);
    const RayAgreement inside = agreeWithEmbree(mesh, rep, RayKind::RefractedInside);
    EXPECT_GE(inside.agreement(), 0.999);
    EXPECT_GE(inside.closeFraction(), 0.999);
    EXPECT_LE(inside.quantile(0.99), 1e-4);
  }
}

// A sphere with a cap a cell wide cut off: through the opening its inside is seen from the back.
// A solid reads the back of the far wall as inside and stops short of it, at the boundary of the
// cells whose face points it takes for outside (src/DESIGN.md 3.4); two-sided, each cell
// tells the sides of its own sheets apart (relief_trace.glsl), and rays through the opening reach
// the inner wall where Embree does. What stays wrong is at the cut's rim (lines that pass the
// sheet's end disagree about its side) and so a small fraction of the rays.
TEST(ReliefCpu, AnOpenSurfaceIsSeenFromBothSidesWhenTwoSided) {
  static EmbreeDevice device;
  Mesh mesh = makeIcosphere(5, 1.0f);
  std::erase_if(mesh.triangles, [&](const glm::uvec3& t) {
    return mesh.positions[t.x].z + mesh.positions[t.y].z + mesh.positions[t.z].z > 3.0f * 0.6f;
  });
  mesh.report.boundary_edges = 1;  // open (only "> 0" matters to --surface auto)
  BuildOptions o;
  o.grid = 4;
  o.surface = SurfaceRule::Solid;
  const Representation solid = buildRepresentation(mesh, o, device);
  o.surface = SurfaceRule::Auto;
  const Representation twoSided = buildRepresentation(mesh, o, device);
  ASSERT_EQ(twoSided.surface, SurfaceRule::TwoSided);
  // Rays that see the inside: Embree's hit faces away from the ray's origin side (a back face).
  const RayAgreement solidPrimary = agreeWithEmbree(mesh, solid, RayKind::Primary);
  const RayAgreement primary = agreeWithEmbree(mesh, twoSided, RayKind::Primary);
  RecordProperty("solid_close", std::to_string(solidPrimary.closeFraction()));
  RecordProperty("two_sided_close", std::to_string(primary.closeFraction()));
  EXPECT_GE(primary.agreement(), 0.996);
  EXPECT_GE(primary.closeFraction(), 0.993);
  EXPECT_LE(primary.quantile(0.99), 1e-3);
  EXPECT_LT(solidPrimary.closeFraction(), primary.closeFraction() - 0.02)
      << "the solid rule must fail where the inside shows";
  const RayAgreement mirror = agreeWithEmbree(mesh, twoSided, RayKind::Reflected);
  // Measured 0.9979 / 0.9949 primary (solid: close 0.80), error p99 3.1e-4 of the diagonal, and
  // 0.9991 / 0.9938 mirror rays, p99 5.7e-5. Bounds: a few rays in a thousand below, 3x the p99s.
  EXPECT_GE(mirror.agreement(), 0.998);
  EXPECT_GE(mirror.closeFraction(), 0.992);
  EXPECT_LE(mirror.quantile(0.99), 2e-4);
}

// Secondary rays start on the mesh, within the representation's own error of its surface: the
// start rule (relief_trace.glsl reliefOnSurface, the stored normal, and crossings within the band
// of the origin taken as the surface left) must neither hit the surface they leave nor miss the
// one they reach (src/DESIGN.md 3.6).
TEST(ReliefCpu, SecondaryRaysLeaveTheSurfaceTheyStartOn) {
  // A real mesh: its thin parts and grazing projection lines are where the start rule is tested
  // (a bumpy sphere passes with any rule). scripts/fetch-data.sh provides it.
  static EmbreeDevice device;
  const std::string path = std::string(CUBERELIEF_SOURCE_DIR) + "/data/meshes/bunny00.off";
  ASSERT_TRUE(std::filesystem::exists(path)) << "run scripts/fetch-data.sh first";
  const Mesh mesh = loadMesh(path);
  const Representation rep = buildRepresentation(mesh, BuildOptions{}, device);
  const RayAgreement mirror = agreeWithEmbree(mesh, rep, RayKind::Reflected);
  const RayAgreement inside = agreeWithEmbree(mesh, rep, RayKind::RefractedInside);
  ASSERT_GT(mirror.rays, 2000u);
  ASSERT_GT(mirror.both, 120u);  // most mirror rays leave the bunny for the sky
  // Measured (bunny00, defaults: N = 16, T = 64; 4 views at 64 x 64, 2026-12-24): mirror rays
  // 2741 of 2742 the same hit or miss, 181 of the 182 that hit on both within 0.5% of the diagonal,
  // error p90 3.95e-5, p99 9.6e-4 (of 182 hits: the second largest; the largest is 7.9e-3, a
  // grazing start); inside legs all 2742 the same, 2741 within 0.5%, p90 1.7e-5, p99 3.5e-4.
  // Bounds: 4 rays of 2742 and 3 of the 182 mirror hits beyond 0.5% (3 to 4x the one ray
  // measured, room for another ISA's Embree to move a grazing start), 2 of the inside legs another
  // hit or miss and 4 beyond 0.5%; the quantiles 3x the measured. A texel is 6.1e-4 of the
  // diagonal here: the p90 bounds are a fifth of one and a tenth, so that a start rule that hits
  // the surface it leaves or misses the next one on a tenth of the rays fails them, and on a few
  // rays the fractions (0.5% is 8 texels).
  EXPECT_GE(mirror.agreement(), 0.9985);
  EXPECT_GE(mirror.closeFraction(), 0.98);
  EXPECT_LE(mirror.quantile(0.9), 1.2e-4);
  EXPECT_LE(mirror.quantile(0.99), 3e-3);
  EXPECT_GE(inside.agreement(), 0.999);
  EXPECT_GE(inside.closeFraction(), 0.9985);
  EXPECT_LE(inside.quantile(0.9), 5e-5);
  EXPECT_LE(inside.quantile(0.99), 1e-3);
}

// The rays through `rep` by the CPU relief backend with `search`.
std::vector<Hit> traceOnCpu(const Representation& rep, ReliefSearch search,
                            const std::vector<Ray>& rays) {
  ReliefSearchOptions so;
  so.search = search;
  ReliefCpuBackend relief(rep, so);
  std::vector<Hit> hits(rays.size());
  relief.trace(rays, hits, BatchHints{});
  return hits;
}

// `count` secondary rays leaving the plane z = top upward from points (x, y) of the given
// distributions, at azimuth and elevation (radians) uniform in theirs, origins offset off the plane
// as the integrator offsets them.
std::vector<Ray> raysLeavingAPlane(int count, unsigned seed, float top,
                                   std::uniform_real_distribution<float> x,
                                   std::uniform_real_distribution<float> y,
                                   std::uniform_real_distribution<float> azimuth,
                                   std::uniform_real_distribution<float> elevation) {
  std::vector<Ray> rays;
  std::mt19937 rng(seed);
  for (int i = 0; i < count; ++i) {
    const float phi = azimuth(rng), el = elevation(rng);
    Ray r;
    r.o = offsetRayOrigin(glm::vec3(x(rng), y(rng), top), glm::vec3(0.0f, 0.0f, 1.0f));
    r.d = glm::vec3(std::cos(el) * std::cos(phi), std::cos(el) * std::sin(phi), std::sin(el));
    r.tmin = 0.0f;
    r.tmax = std::numeric_limits<float>::infinity();
    rays.push_back(r);
  }
  return rays;
}

// A sheet within the start band of a secondary ray is no part of the surface the ray leaves: two
// slabs with a gap of 0.6 of the band (relief_trace.glsl kReliefStartBandTexels), rays from the
// lower slab's top face across the gap at 20 to 70 degrees of elevation must hit the upper slab's
// bottom face where the slab method says. The origins keep a quarter of the slabs' width from
// their side walls, so that the sheet met is the one across the gap. A band that takes every
// sample near a stored crossing as the surface left (the rule before reliefOnStartSheet) walks
// through that face: measured, both searches then hit up to 1.65 gaps past it; with the rule,
// 0.010 (skip) and 0.013 (linear) gaps off at most.
TEST(ReliefCpu, SecondaryRaysMeetASheetWithinTheirStartBand) {
  BuildOptions options;
  options.grid = 2;
  const int T = options.texture_size;
  const float cell = 0.5f;  // the two slabs' bounds are the unit cube
  const float band = 2.0f * cell / float(T);
  const float gap = 0.6f * band, top = 0.45f;
  const std::pair<glm::vec3, glm::vec3> slabs[] = {
      {glm::vec3(0.0f), glm::vec3(1.0f, 1.0f, top)},
      {glm::vec3(0.0f, 0.0f, top + gap), glm::vec3(1.0f)}};
  const Mesh mesh = makeBoxes(slabs, 4);
  static EmbreeDevice device;
  const Representation rep = buildRepresentation(mesh, options, device);
  ASSERT_EQ(rep.grid_n, 2);
  ASSERT_NEAR(rep.cell_size, cell, 0.05f * cell);
  using U = std::uniform_real_distribution<float>;
  const std::vector<Ray> rays = raysLeavingAPlane(400, 14, top, U(0.25f, 0.75f), U(0.25f, 0.75f),
                                                  U(0.0f, 6.2831853f), U(0.35f, 1.22f));
  for (ReliefSearch search : {ReliefSearch::Skip, ReliefSearch::Linear}) {
    SCOPED_TRACE(reliefSearchName(search));
    const std::vector<Hit> hits = traceOnCpu(rep, search, rays);
    float worst = 0.0f;
    size_t missed = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      if (!hits[i].hit) {
        ++missed;
        continue;
      }
      const float expected = (top + gap - rays[i].o.z) / rays[i].d.z;
      worst = std::max(worst, std::abs(hits[i].t - expected) * rays[i].d.z / gap);
    }
    RecordProperty(std::string(reliefSearchName(search)) + "_worst_gaps", std::to_string(worst));
    EXPECT_EQ(missed, 0u);
    // The hit's height within 5% of the gap (0.03 of the band, 0.06 texels): the distance
    // quantum and the refinement are far below it, a face walked through far above it.
    EXPECT_LE(worst, 0.05f);
  }
}

// On a coarse mesh the stored (shading) normal is not the facets' normal: a reflected ray that
// grazes one facet towards the next one up a concave crease meets that facet where its stored
// normal may still turn away from the ray, and a start band that reads the crossing's side from
// the stored normal walks through the facet (relief_trace.glsl reliefOnStartSheet; hand.off: 2/3
// of the reflected same rays that Embree hits and the relief search missed). A prism whose top is
// a flat facet pair A (x < 0.5) and B (x > 0.5, rising at 8 degrees), with vertex normals along
// the mean surface (+z, as smoothing gives a coarse approximation of a plane), and rays from A
// towards B at 0.5 to 1.5 degrees of elevation: each must hit B's plane. Measured: reading the side
// from the stored normal, both searches hit all 200 inside the prism past B, up to 1.81 texels
// across its plane; reading it from the stored distances (reliefGapSlope), 0.0026 texels at most.
TEST(ReliefCpu, GrazingSecondaryRaysMeetTheNextFacetUpAConcaveCrease) {
  BuildOptions options;
  options.grid = 2;
  const float top = 0.5f, crease = 0.5f, rise = std::tan(glm::radians(8.0f));
  // The profile in x-z, extruded along y over [0, 1]: counter-clockwise seen from -y.
  const std::vector<glm::vec2> profile = {
      {0.0f, 0.0f}, {1.0f, 0.0f}, {1.0f, top + (1.0f - crease) * rise}, {crease, top}, {0.0f, top}};
  Mesh mesh;
  const uint32_t m = uint32_t(profile.size());
  for (float y : {0.0f, 1.0f})
    for (const glm::vec2& q : profile) {
      mesh.positions.push_back(glm::vec3(q.x, y, q.y));
      // The top's vertices (indices 2..4 of the profile) face +z; the rest face away from the
      // prism's axis (their shading is never looked at).
      mesh.normals.push_back(q.y >= top ? glm::vec3(0.0f, 0.0f, 1.0f)
                                        : glm::normalize(glm::vec3(q.x - 0.5f, 0.0f, -1.0f)));
      mesh.colors.push_back(glm::vec3(1.0f));
    }
  for (uint32_t i = 0; i < m; ++i) {  // the side quads, outward
    const uint32_t j = (i + 1) % m;
    mesh.triangles.push_back({i, j, j + m});
    mesh.triangles.push_back({i, j + m, i + m});
  }
  for (uint32_t i = 1; i + 1 < m; ++i) {  // the end caps, a fan each (the profile is convex there)
    mesh.triangles.push_back({0, i + 1, i});
    mesh.triangles.push_back({m, m + i, m + i + 1});
  }
  computeBounds(mesh);
  static EmbreeDevice device;
  const Representation rep = buildRepresentation(mesh, options, device);
  ASSERT_EQ(rep.grid_n, 2);
  const float texel = rep.cell_size / float(rep.texture_size);
  // B's plane: n . p = c.
  const glm::vec3 nB = glm::normalize(glm::vec3(-rise, 0.0f, 1.0f));
  const float cB = glm::dot(nB, glm::vec3(crease, 0.0f, top));
  using U = std::uniform_real_distribution<float>;
  const std::vector<Ray> rays =
      raysLeavingAPlane(200, 8, top, U(0.15f, 0.45f), U(0.3f, 0.7f), U(-0.3f, 0.3f),
                        U(glm::radians(0.5f), glm::radians(1.5f)));
  for (ReliefSearch search : {ReliefSearch::Skip, ReliefSearch::Linear}) {
    SCOPED_TRACE(reliefSearchName(search));
    const std::vector<Hit> hits = traceOnCpu(rep, search, rays);
    float worst = 0.0f;
    size_t missed = 0, off = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      if (!hits[i].hit) {
        ++missed;
        continue;
      }
      // The hit's distance from B's plane, across it, in texels.
      const float e = std::abs(glm::dot(nB, hits[i].p) - cB) / texel;
      worst = std::max(worst, e);
      off += e > 1.0f ? 1 : 0;
    }
    RecordProperty(std::string(reliefSearchName(search)) + "_worst_texels", std::to_string(worst));
    EXPECT_EQ(missed, 0u);
    EXPECT_EQ(off, 0u);
    // Within 0.1 texels of B: on a plane the distance quantum and the refinement are far below it
    // (40 times), a facet walked through far above it (18 times).
    EXPECT_LE(worst, 0.1f);
  }
}

// The colors a model keeps (representation.h): none for a mesh of one color, which every hit then
// has; color maps for a mesh of several, and each hit the color of the surface it hit. A sphere
// red above z = 0 and blue below, seen along -z and +z from outside: the poles are three cells'
// texels from the equator, so every hit within 0.5 radius of the axis reads its half's color
// exactly (sRGB8 of 1 and 0 decode to exactly 1 and 0).
TEST(ReliefCpu, ColorMapsOnlyForAMeshOfSeveralColors) {
  static EmbreeDevice device;
  BuildOptions o;
  o.grid = 4;
  o.texture_size = 16;
  Mesh mesh = makeIcosphere(4, 1.0f);
  const Representation white = buildRepresentation(mesh, o, device);
  EXPECT_FALSE(white.hasColorMaps());
  EXPECT_EQ(white.uniform_color, kWhiteColorCode);
  for (glm::vec3& c : mesh.colors) c = glm::vec3(0.25f, 0.5f, 1.0f);
  const Representation grey = buildRepresentation(mesh, o, device);
  EXPECT_FALSE(grey.hasColorMaps());
  EXPECT_EQ(grey.uniform_color, encodeColorSrgb8(glm::vec3(0.25f, 0.5f, 1.0f)) & 0xffffffu);
  EXPECT_EQ(grey.mapBytes(), white.mapBytes());
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    mesh.colors[v] = mesh.positions[v].z > 0.0f ? glm::vec3(1, 0, 0) : glm::vec3(0, 0, 1);
  const Representation two = buildRepresentation(mesh, o, device);
  ASSERT_TRUE(two.hasColorMaps());
  EXPECT_EQ(two.mapBytes(), white.mapBytes() + white.firstLayerTexels() * 4);
  for (const Representation* rep : {&grey, &two}) {
    ReliefCpuBackend relief(*rep);
    std::vector<Ray> rays;
    for (int i = 0; i < 50; ++i) {
      const float x = -0.45f + 0.9f * float(i % 10) / 9.0f,
                  y = -0.45f + 0.9f * float(i / 10) / 4.0f;
      for (float side : {1.0f, -1.0f}) {
        Ray r;
        r.o = glm::vec3(x, y, 3.0f * side);
        r.d = glm::vec3(0.0f, 0.0f, -side);
        r.tmax = INFINITY;
        rays.push_back(r);
      }
    }
    std::vector<Hit> hits(rays.size());
    relief.trace(rays, hits, BatchHints{});
    for (size_t i = 0; i < hits.size(); ++i) {
      ASSERT_TRUE(hits[i].hit) << "ray " << i;
      const glm::vec3 expected = rep == &grey ? glm::vec3(decodeColorSrgb8(grey.uniform_color))
                                 : rays[i].o.z > 0.0f ? glm::vec3(1, 0, 0)
                                                      : glm::vec3(0, 0, 1);
      EXPECT_EQ(hits[i].color, expected) << "ray " << i;
    }
  }
}

}  // namespace
}  // namespace cr
