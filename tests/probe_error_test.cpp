// SPDX-License-Identifier: MIT
// The build-time error measure (probe_error.h): the probe rays are isotropic random lines through
// the bounding sphere, the reference counts what Embree hits, and the measure sees an error put
// into the maps.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/construction/probe_error.h>
#include <cuberelief/mesh/procedural.h>

namespace cr {
namespace {

EmbreeDevice& device() {
  static EmbreeDevice d;
  return d;
}

TEST(ProbeRays, LinesThroughTheBoundingSphereFromOutsideTheBox) {
  Bounds3 box;
  box.extend(glm::vec3(-2.0f, -1.0f, 0.0f));
  box.extend(glm::vec3(2.0f, 1.0f, 0.5f));
  const std::vector<Ray> rays = probeRays(box, 4096);
  ASSERT_EQ(rays.size(), 4096u);
  const glm::vec3 c = box.center();
  const float diagonal = box.diagonal();
  for (const Ray& r : rays) {
    EXPECT_NEAR(glm::length(r.d), 1.0f, 1e-5f);
    EXPECT_GE(glm::length(r.o - c), 1.5f * diagonal);  // outside any grid covering the box
    // The line passes within the sphere of 0.505 diagonals, inside the ray's interval.
    const float tc = glm::dot(c - r.o, r.d);
    EXPECT_LE(glm::length(r.o + tc * r.d - c), 0.505f * diagonal * (1.0f + 1e-5f));
    EXPECT_GT(tc, r.tmin);
    EXPECT_LT(tc, r.tmax);
  }
  // The same seed gives the same rays, another seed others.
  const std::vector<Ray> again = probeRays(box, 4096);
  const std::vector<Ray> other = probeRays(box, 4096, kProbeSeed + 1);
  EXPECT_EQ(std::memcmp(rays.data(), again.data(), rays.size() * sizeof(Ray)), 0);
  EXPECT_NE(std::memcmp(rays.data(), other.data(), rays.size() * sizeof(Ray)), 0);
}

TEST(ProbeRays, IsotropicLinesHitAConcentricSphereAsTheSquaredRadiusRatio) {
  // For lines uniform in direction and in their offset across a disk of radius R, the fraction
  // meeting a concentric sphere of radius r is (r / R)^2; the directions average to zero with
  // E[d_z^2] = 1/3.
  const Mesh sphere = makeIcosphere(5);  // radius 1, box [-1, 1]^3
  const EmbreeScene scene(device(), sphere);
  const ProbeReference ref = traceProbeReference(scene);
  ASSERT_EQ(ref.rays.size(), kProbeRayCount);
  size_t hits = 0;
  glm::dvec3 mean(0.0);
  double z2 = 0.0;
  for (size_t i = 0; i < ref.rays.size(); ++i) {
    hits += ref.t[i] >= 0.0f ? 1 : 0;
    mean += glm::dvec3(ref.rays[i].d);
    z2 += double(ref.rays[i].d.z) * double(ref.rays[i].d.z);
  }
  const double n = double(ref.rays.size());
  const double R = 0.505 * 2.0 * std::sqrt(3.0);
  const double expected = 1.0 / (R * R);
  // 4 binomial standard deviations (0.0013 each), plus the icosphere's facets lying up to 0.03%
  // inside the unit sphere.
  EXPECT_NEAR(double(hits) / n, expected, 4.0 * std::sqrt(expected * (1.0 - expected) / n) + 1e-3);
  EXPECT_LT(glm::length(mean / n), 0.01);
  EXPECT_NEAR(z2 / n, 1.0 / 3.0, 0.01);
}

TEST(MeasureError, SmallOnAGoodModelAndLargeWhereTheMapsAreWrong) {
  const Mesh sphere = makeIcosphere(4);
  const EmbreeScene scene(device(), sphere);
  const ProbeReference ref = traceProbeReference(scene);
  BuildOptions o;
  o.grid = 4;
  o.texture_size = 32;
  Representation rep = buildRepresentation(sphere, o, device());
  const MeasuredError good = measureError(rep, ref);
  EXPECT_EQ(good.rays, kProbeRayCount);
  EXPECT_GT(good.hit_rays, kProbeRayCount / 4);
  // A sphere at N = 4, T = 32: a texel is 1/64 of the box's side, 0.45% of its diagonal; the
  // bilinear patches stay within a tenth of that, silhouettes miss within a texel.
  EXPECT_LT(good.p99, 5e-4f);
  EXPECT_LT(good.disagreement(), 2e-3);
  // Every stored distance moved 2% of its line further in: hits fall behind the sphere by about
  // that (a line is about a cell, 14% of the diagonal, long).
  for (uint16_t& d : rep.distance)
    if (d != kDistanceEmpty)
      d = uint16_t(std::min<int>(kDistanceMaxCode, d + kDistanceMaxCode / 50));
  const MeasuredError bad = measureError(rep, ref);
  EXPECT_GT(bad.p50, 10.0f * good.p50);
  EXPECT_GT(bad.p99, 1e-3f);
  EXPECT_GT(bad.score(5e-4f, 5e-4f), good.score(5e-4f, 5e-4f));
}

}  // namespace
}  // namespace cr
