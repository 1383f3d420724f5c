// SPDX-License-Identifier: MIT
// The relief model as an Embree user geometry (reference/cuberelief/reference/relief_geometry.h)
// against the CPU relief backend it must reproduce: the same search, run by Embree cell by cell
// instead of by the search's own walk through the grid.
//
// The cell-by-cell search takes the whole-grid search's points: it walks back over the G cells
// before its own to find where the linear steps started, starts at the last of them before the
// cell with the point test there (the state the whole-grid search carries), and ends at the first
// past the cell. So both bracket a crossing between the same two points and refine it alike; they
// differ by the rounding of the recomputed points, which matters only where a bracket holds two
// crossings.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cuberelief/construction/construction.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/reference/relief_geometry.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/search/relief_cpu.h>
#include "same_rays.h"
#include "test_util.h"

namespace cr {
namespace {

using test::sameRays;
using test::traceAll;

// What the user geometry must keep: hit or miss the same on 99.99% of rays and, where both hit, t
// within 1e-5 of the diagonal (the refinement tolerance, 1/64 texel, is 9e-6 of the diagonal at N =
// 16, T = 64). Measured (five default models, 128x128, views 0, 6, 11, the four kinds, 2026-12-18):
// hit or miss the same on every ray; t within 1e-5 on 0.99931 to 1 of the common hits (bunny00:
// all): the rest are brackets holding two crossings, whose probes a rounding (the ray's start point
// recomputed from the walk back) sends to the other one. The bar for those: half a percent.
constexpr double kMinHitAgreement = 0.9999;
constexpr double kMaxTError = 1e-5;
constexpr double kMinCloseFraction = 0.995;

EmbreeDevice& device() {
  static EmbreeDevice d;
  return d;
}

struct Agreement {
  size_t rays = 0, same = 0, both = 0, close = 0;
  double worst = 0.0;
  void add(const Hit& a, const Hit& b, float diagonal) {
    ++rays;
    same += a.hit == b.hit;
    if (!(a.hit && b.hit)) return;
    ++both;
    const double e = std::abs(double(a.t) - double(b.t)) / diagonal;
    close += e <= kMaxTError;
    worst = std::max(worst, e);
  }
  double sameFraction() const { return double(same) / double(std::max<size_t>(rays, 1)); }
  double closeFraction() const { return double(close) / double(std::max<size_t>(both, 1)); }
};

void expectAgreement(const Agreement& a, const std::string& what, size_t minRays) {
  std::printf(
      "%s: %zu rays, hit or miss the same %.6f, t within %g of the diagonal on %.6f of "
      "%zu common hits, largest %.3g\n",
      what.c_str(), a.rays, a.sameFraction(), kMaxTError, a.closeFraction(), a.both, a.worst);
  SCOPED_TRACE(what);
  EXPECT_GE(a.rays, minRays);
  EXPECT_GE(a.sameFraction(), kMinHitAgreement);
  EXPECT_GE(a.closeFraction(), kMinCloseFraction);
}

Mesh loadDefaultModel(const std::string& name) {
  const std::string path = std::string(CUBERELIEF_SOURCE_DIR) + "/data/meshes/" + name + ".off";
  if (!std::filesystem::exists(path))
    ADD_FAILURE() << path << " missing: run scripts/fetch-data.sh";
  return loadMesh(path);
}

class ReliefGeometryAgrees : public ::testing::TestWithParam<std::string> {};

// Every ray kind of three views, through Embree's BVH of G cells against the CPU backend.
TEST_P(ReliefGeometryAgrees, WithTheCpuBackendOnTheDefaultModels) {
  const Mesh mesh = loadDefaultModel(GetParam());
  ASSERT_FALSE(mesh.triangles.empty());
  const Representation rep = buildRepresentation(mesh, BuildOptions{}, device());
  EmbreeBackend embree(device(), mesh);
  ReliefCpuBackend cpu(rep);
  const ReliefGeometry geometry(rep);
  ReliefEmbreeBackend user(device(), geometry);
  const float diagonal = glm::length(mesh.bounds.hi - mesh.bounds.lo);
  Agreement kinds[kRayKindCount];
  for (int view : {0, 6, 11}) {
    const Camera cam = standardView(view, mesh.bounds, 128, 128);
    const std::vector<std::vector<Ray>> rays = sameRays(embree, cam);
    for (int k = 0; k < kRayKindCount; ++k) {
      const std::vector<Ray>& batch = rays[size_t(k)];
      const BatchHints hints = k == 0 ? BatchHints{true, cam.width} : BatchHints{};
      const std::vector<Hit> a = traceAll(cpu, batch), b = traceAll(user, batch, hints);
      for (size_t i = 0; i < batch.size(); ++i)
        if (batch[i].tmax > batch[i].tmin) kinds[k].add(a[i], b[i], diagonal);
    }
  }
  for (int k = 0; k < kRayKindCount; ++k)
    expectAgreement(kinds[k], GetParam() + " " + rayKindName(RayKind(k)), 3000);
}

INSTANTIATE_TEST_SUITE_P(DefaultModels, ReliefGeometryAgrees,
                         ::testing::Values("bunny00", "armadillo", "refined_elephant", "knot1",
                                           "fandisk"));

struct TorusModel {
  Mesh mesh;
  Representation rep;
};

// A torus: concave and convex parts, rays that cross the hole, at a small grid.
const TorusModel& torus() {
  static const TorusModel m = [] {
    TorusModel t{makeTorus(1.0f, 0.4f, 96, 48), {}};
    BuildOptions o;
    o.grid = 8;
    t.rep = buildRepresentation(t.mesh, o, device());
    return t;
  }();
  return m;
}

// Random rays through the bounds, from outside and from inside the solid.
std::vector<Ray> randomRays(const Bounds3& b, size_t count, uint64_t seed) {
  test::SplitMix64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Ray> rays(count);
  const float reach = 2.0f * glm::length(b.hi - b.lo);
  for (size_t i = 0; i < count; ++i) {
    Ray& r = rays[i];
    const glm::vec3 p = b.lo + (b.hi - b.lo) * glm::vec3(u(rng), u(rng), u(rng));
    const float z = 2.0f * u(rng) - 1.0f, phi = 6.2831853f * u(rng);
    const float s = std::sqrt(1.0f - z * z);
    r.d = glm::vec3(s * std::cos(phi), s * std::sin(phi), z);
    // Half from points inside the bounds (some in the solid), half from outside through them.
    r.o = i % 2 ? p : p - reach * r.d;
    r.tmin = 0.0f;
    r.tmax = 1e30f;
  }
  return rays;
}

// Every call Embree offers hands the callbacks other packet sizes (1, 16, streams of 1): the hits
// must not depend on it.
TEST(ReliefGeometry, EveryEmbreeCallGivesTheSameHits) {
  const TorusModel& m = torus();
  const ReliefGeometry geometry(m.rep);
  ReliefEmbreeBackend user(device(), geometry, EmbreeCall::Single);
  const Camera cam = standardView(6, m.mesh.bounds, 64, 64);
  const std::vector<Ray> rays = cam.generateRays();
  const std::vector<Hit> single = traceAll(user, rays, BatchHints{true, cam.width});
  size_t hits = 0;
  for (const Hit& h : single) hits += h.hit;
  ASSERT_GT(hits, rays.size() / 5);
  for (EmbreeCall call : {EmbreeCall::Packet16, EmbreeCall::Stream}) {
    user.setCall(call);
    const std::vector<Hit> other = traceAll(user, rays, BatchHints{true, cam.width});
    for (size_t i = 0; i < rays.size(); ++i) {
      ASSERT_EQ(other[i].hit, single[i].hit) << embreeCallName(call) << " ray " << i;
      if (single[i].hit) {
        EXPECT_EQ(other[i].t, single[i].t) << embreeCallName(call) << " ray " << i;
        EXPECT_EQ(other[i].prim, single[i].prim) << embreeCallName(call) << " ray " << i;
      }
    }
  }
}

// Shadow rays: rtcOccluded1 says occluded exactly where rtcIntersect1 finds a hit in range.
TEST(ReliefGeometry, OccludedWhereIntersectHits) {
  const TorusModel& m = torus();
  const ReliefGeometry geometry(m.rep);
  RTCScene scene = rtcNewScene(device().get());
  const unsigned id = geometry.attach(device().get(), scene);
  rtcCommitScene(scene);
  const std::vector<Ray> rays = randomRays(m.mesh.bounds, 4000, 7);
  const float interval =
      reliefRefinementInterval(ReliefSearchOptions{}, m.rep.cell_size, m.rep.texture_size);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  size_t hits = 0, occludedShort = 0;
  for (const Ray& r : rays) {
    RTCRayHit rh;
    setRtcRay(rh, r.o, r.d, r.tmin, r.tmax);
    rtcIntersect1(scene, &ctx, &rh);
    const bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    hits += hit;
    if (hit) {
      EXPECT_EQ(rh.hit.geomID, id);
      EXPECT_LT(rh.hit.primID, m.rep.cells.size());
      EXPECT_NEAR(glm::length(glm::vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z)), 1.0f, 1e-3f);
    }
    RTCRayHit occ;
    setRtcRay(occ, r.o, r.d, r.tmin, r.tmax);
    rtcOccluded1(scene, &ctx, &occ.ray);
    EXPECT_EQ(occ.ray.tfar < 0.0f, hit);
    // A shadow ray that stops short of the hit is not occluded: the hit lies within the
    // refinement interval of the crossing the search brackets, so a segment ending two intervals
    // before it ends before that crossing. Except where a linear step holds two crossings (a
    // sliver thinner than a step, which the full search steps over and the shorter one's last
    // sample lands in): a few in a thousand hits, counted.
    const float shortBy = 2.0f * interval;
    if (hit && rh.ray.tfar - shortBy > r.tmin) {
      RTCRayHit shortRay;
      setRtcRay(shortRay, r.o, r.d, r.tmin, rh.ray.tfar - shortBy);
      rtcOccluded1(scene, &ctx, &shortRay.ray);
      occludedShort += shortRay.ray.tfar < 0.0f;
    }
  }
  EXPECT_GT(hits, rays.size() / 5);
  EXPECT_LE(occludedShort, hits / 500) << "of " << hits;
  rtcReleaseScene(scene);
}

// Under an instance (rotation, non-uniform scale, translation), the hits are the untransformed
// model's hits of the rays brought into its space by hand: t the same (the direction keeps its
// length through the inverse transform), the normal by the inverse transpose.
TEST(ReliefGeometry, InstancesGiveTheHitsOfTheRaysTransformedByHand) {
  const TorusModel& m = torus();
  const ReliefGeometry geometry(m.rep);
  ReliefCpuBackend cpu(m.rep);
  const glm::mat4 toWorld =
      glm::scale(glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(3.0f, -1.0f, 0.5f)), 0.7f,
                             glm::normalize(glm::vec3(1.0f, 2.0f, 0.5f))),
                 glm::vec3(1.5f, 0.6f, 2.2f));
  const glm::mat4 toObject = glm::inverse(toWorld);
  const glm::mat3 normalToWorld = glm::transpose(glm::inverse(glm::mat3(toWorld)));
  ReliefEmbreeBackend instanced(device(), geometry, toWorld);

  // World rays: the object-space random rays carried out by the transform.
  const std::vector<Ray> objectRays = randomRays(m.mesh.bounds, 20000, 11);
  std::vector<Ray> worldRays(objectRays.size()), handRays(objectRays.size());
  for (size_t i = 0; i < objectRays.size(); ++i) {
    Ray& w = worldRays[i];
    w.o = glm::vec3(toWorld * glm::vec4(objectRays[i].o, 1.0f));
    w.d = glm::normalize(glm::mat3(toWorld) * objectRays[i].d);  // unit in world, as the integrator
    w.tmin = 0.0f;
    w.tmax = 1e30f;
    // By hand: into object space, unit direction for the CPU backend, t scaled back below.
    Ray& h = handRays[i];
    h.o = glm::vec3(toObject * glm::vec4(w.o, 1.0f));
    h.d = glm::normalize(glm::mat3(toObject) * w.d);
    h.tmin = 0.0f;
    h.tmax = 1e30f;
  }
  const std::vector<Hit> a = traceAll(instanced, worldRays), b = traceAll(cpu, handRays);
  const float diagonal = glm::length(m.mesh.bounds.hi - m.mesh.bounds.lo);
  Agreement agreement;
  size_t normalsOff = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    // The CPU hit's t along the unit object direction, in world units of t.
    Hit byHand = b[i];
    const float scale = glm::length(glm::mat3(toObject) * worldRays[i].d);
    byHand.t = b[i].t / scale;
    agreement.add(a[i], byHand, diagonal * 2.2f);  // the world diagonal is at most 2.2 x
    if (a[i].hit && b[i].hit && std::abs(a[i].t - byHand.t) < 1e-4f) {
      const glm::vec3 n = glm::normalize(normalToWorld * b[i].n);
      normalsOff += glm::dot(n, a[i].n) < 0.9999f;
      EXPECT_NEAR(glm::length(a[i].p - (worldRays[i].o + byHand.t * worldRays[i].d)), 0.0f, 1e-3f);
    }
  }
  expectAgreement(agreement, "torus under a scaled, rotated instance", 20000);
  EXPECT_GT(agreement.both, a.size() / 5);
  // Embree's own ray transform rounds differently from the one by hand; where that moves the
  // bracket's nearer end to the other side, the normal is the other end's texel's (measured: 7 of
  // 14276). A normal not transformed, or by the transform instead of its inverse transpose, is off
  // on nearly every hit under this non-uniform scale.
  EXPECT_LE(normalsOff, agreement.both / 1000);
}

// The geometry answers rays whose directions are not unit (an instance's scale does that to them
// in object space): the same hits at t scaled by the length.
TEST(ReliefGeometry, RaysOfAnyDirectionLength) {
  const TorusModel& m = torus();
  const ReliefGeometry geometry(m.rep);
  const std::vector<Ray> rays = randomRays(m.mesh.bounds, 3000, 13);
  const float interval =
      reliefRefinementInterval(ReliefSearchOptions{}, m.rep.cell_size, m.rep.texture_size);
  size_t hits = 0, normalsOff = 0;
  for (const Ray& r : rays) {
    float t1 = 0.0f, t3 = 0.0f;
    glm::vec3 n1(0.0f), n3(0.0f);
    bool h1 = false, h3 = false;
    for (unsigned g = 0; g < geometry.primitiveCount(); ++g) {
      float t = 0.0f;
      glm::vec3 n(0.0f);
      if (geometry.intersectPrimitive(g, r.o, r.d, 0.0f, h1 ? t1 : 1e30f, t, n))
        h1 = true, t1 = t, n1 = n;
      if (geometry.intersectPrimitive(g, r.o, 3.0f * r.d, 0.0f, h3 ? t3 : 1e30f, t, n))
        h3 = true, t3 = t, n3 = n;
    }
    ASSERT_EQ(h1, h3);
    hits += h1;
    if (h1) {
      // The unit directions differ by a rounding, which may move a refinement probe across the
      // crossing: both hits are within the refinement interval of it.
      EXPECT_NEAR(t3 * 3.0f, t1, interval);
      normalsOff += glm::dot(n1, n3) < 0.9999f;
    }
  }
  EXPECT_GT(hits, rays.size() / 5);
  // The normal comes from the bracket end nearer the hit, which such a rounding may swap.
  EXPECT_LE(normalsOff, hits / 200);
}

}  // namespace
}  // namespace cr
