// SPDX-License-Identifier: MIT
// The integrator's building blocks: mirror law, Snell's law, total internal reflection and the
// origin offset, checked against their definitions on random inputs.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <cuberelief/render/camera.h>
#include <cuberelief/render/integrator.h>

namespace cr {
namespace {

// Float round-off of a few normalizations and dot products on unit vectors.
constexpr float kDirTol = 1e-5f;

glm::vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  glm::vec3 v;
  do v = {g(rng), g(rng), g(rng)};
  while (glm::length(v) < 1e-3f);
  return glm::normalize(v);
}

TEST(Integrator, ReflectionObeysMirrorLaw) {
  for (int i = 0; i < 1000; ++i) {
    std::mt19937 rng(i);
    const glm::vec3 n = randomUnit(rng);
    glm::vec3 d = randomUnit(rng);
    if (glm::dot(d, n) > 0.0f) d = -d;
    const glm::vec3 r = reflectDirection(d, n);
    EXPECT_NEAR(glm::length(r), 1.0f, kDirTol) << "seed " << i;
    EXPECT_NEAR(glm::dot(r, n), -glm::dot(d, n), kDirTol) << "seed " << i;      // equal angles
    EXPECT_NEAR(glm::dot(glm::cross(d, n), r), 0.0f, kDirTol) << "seed " << i;  // coplanar
  }
}

TEST(Integrator, ValidReflectionLeavesTheGeometricSurface) {
  // Shading normals tilted up to 60 degrees from the geometric one, incoming directions from the
  // whole hemisphere: the mirror direction where it leaves the triangle, else the closest
  // direction at the floor's cosine, coplanar with the mirror direction and ng.
  int bent = 0;
  for (int i = 0; i < 4000; ++i) {
    std::mt19937 rng(i);
    const glm::vec3 ng = randomUnit(rng);
    glm::vec3 ns = randomUnit(rng);
    if (glm::dot(ns, ng) < 0.5f) ns = glm::normalize(ns + 2.0f * ng);
    if (glm::dot(ns, ng) < 0.5f) continue;
    glm::vec3 d = randomUnit(rng);
    if (glm::dot(d, ng) > 0.0f) d = -d;
    const glm::vec3 mirror = glm::normalize(reflectDirection(d, ns));
    const glm::vec3 r = validReflection(d, ng, ns);
    const float floor = std::min(0.9f * -glm::dot(d, ng), kMinReflectionCosine);
    EXPECT_NEAR(glm::length(r), 1.0f, kDirTol) << "seed " << i;
    EXPECT_GE(glm::dot(r, ng), floor - kDirTol) << "seed " << i;
    if (glm::dot(mirror, ng) >= floor) {
      EXPECT_LT(glm::length(r - mirror), kDirTol) << "seed " << i;
    } else {
      ++bent;
      EXPECT_NEAR(glm::dot(r, ng), floor, kDirTol) << "seed " << i;
      EXPECT_NEAR(glm::dot(glm::cross(mirror, ng), r), 0.0f, 1e-4f) << "seed " << i;
      EXPECT_GT(glm::dot(r, mirror - glm::dot(mirror, ng) * ng), 0.0f) << "seed " << i;
    }
  }
  EXPECT_GT(bent, 100) << "the inputs must include reflections below the triangle";
}

TEST(Integrator, RefractionObeysSnellsLaw) {
  for (int i = 0; i < 1000; ++i) {
    std::mt19937 rng(i);
    const glm::vec3 n = randomUnit(rng);
    glm::vec3 d = randomUnit(rng);
    if (glm::dot(d, n) > 0.0f) d = -d;
    const float eta = std::uniform_real_distribution<float>(0.4f, 1.0f)(rng);
    glm::vec3 t;
    ASSERT_TRUE(refractDirection(d, n, eta, t)) << "eta <= 1 never reflects totally, seed " << i;
    const float sin_i = glm::length(glm::cross(d, n)), sin_t = glm::length(glm::cross(t, n));
    EXPECT_NEAR(sin_t, eta * sin_i, 1e-4f) << "seed " << i;
    EXPECT_LT(glm::dot(t, n), 0.0f) << "transmitted ray crosses the surface, seed " << i;
    EXPECT_NEAR(glm::dot(glm::cross(d, n), t), 0.0f, kDirTol) << "coplanar, seed " << i;
  }
}

TEST(Integrator, TotalInternalReflectionAtGrazingAnglesInside) {
  const float ior = 1.5f;
  const float critical = std::asin(1.0f / ior);
  const glm::vec3 n(0, 0, -1);  // facing the ray, which travels in +z inside the object
  for (float deg = 1.0f; deg < 89.5f; deg += 0.5f) {
    const float a = glm::radians(deg);
    const glm::vec3 d(std::sin(a), 0.0f, std::cos(a));
    glm::vec3 t;
    const bool refracted = refractDirection(d, n, ior, t);
    EXPECT_EQ(refracted, a < critical) << deg << " degrees, critical " << glm::degrees(critical);
  }
}

TEST(Integrator, SpawnRefractedReflectsOnTotalInternalReflection) {
  RayPass from;
  Ray r;
  const float a = glm::radians(70.0f);  // beyond the 41.8 degree critical angle of ior 1.5
  r.d = {std::sin(a), 0.0f, std::cos(a)};
  r.tmax = 10.0f;
  from.rays = {r};
  Hit h;
  h.hit = true;
  h.p = {0.3f, 0.0f, 2.0f};
  h.ng = h.n = {0, 0, 1};  // outward normal: the ray hits the back face, leaving the object
  from.hits = {h};
  const std::vector<Ray> out = spawnRefracted(from, 1.5f);
  ASSERT_GT(out[0].tmax, out[0].tmin);
  EXPECT_NEAR(out[0].d.z, -r.d.z, kDirTol);
  EXPECT_NEAR(out[0].d.x, r.d.x, kDirTol);
  EXPECT_LT(out[0].o.z, h.p.z) << "a reflected ray stays on the inside";
}

TEST(Integrator, OffsetMovesOriginToTheNormalSide) {
  for (int i = 0; i < 2000; ++i) {
    std::mt19937 rng(i);
    const glm::vec3 n = randomUnit(rng);
    const float scale = std::pow(10.0f, std::uniform_real_distribution<float>(-4.0f, 4.0f)(rng));
    const glm::vec3 p = scale * randomUnit(rng);
    const glm::vec3 o = offsetRayOrigin(p, n);
    EXPECT_GT(glm::dot(o - p, n), 0.0f) << "p " << p.x << "," << p.y << "," << p.z << " seed " << i;
    // Small: a few hundred ULPs of the largest coordinate at most.
    const float m = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    const float ulp = std::nextafter(m, INFINITY) - m;
    EXPECT_LT(glm::length(o - p), std::max(1e-4f, 1024.0f * ulp)) << "seed " << i;
  }
}

TEST(Camera, StandardViewsFrameTheBoundingSphere) {
  Bounds3 b;
  b.extend({-1, -2, -3});
  b.extend({3, 2, 1});
  for (int v = 0; v < kStandardViewCount; ++v) {
    const Camera c = standardView(v, b, 320, 200);
    const glm::vec3 f = glm::normalize(c.target - c.eye);
    const float radius = 0.5f * b.diagonal();
    // The whole sphere is in front of the camera and inside the vertical field of view.
    const float dist = glm::length(c.target - c.eye);
    EXPECT_GT(dist, radius) << "view " << v;
    EXPECT_LT(std::asin(radius / dist), glm::radians(c.fov_y_deg) * 0.5f) << "view " << v;
    EXPECT_GT(glm::length(glm::cross(f, c.up)), 0.5f) << "up is not along the view, view " << v;
  }
}

TEST(Camera, PixelCentersRightAndDown) {
  Camera c;
  c.eye = {0, 0, 5};
  c.target = {0, 0, 0};
  c.up = {0, 1, 0};
  c.width = 4;
  c.height = 2;
  const std::vector<Ray> rays = c.generateRays();
  ASSERT_EQ(rays.size(), 8u);
  EXPECT_LT(rays[0].d.x, 0.0f);  // top-left looks left...
  EXPECT_GT(rays[0].d.y, 0.0f);  // ...and up
  EXPECT_GT(rays[7].d.x, 0.0f);  // bottom-right looks right and down
  EXPECT_LT(rays[7].d.y, 0.0f);
  EXPECT_NEAR(rays[1].d.x, -rays[2].d.x, kDirTol);  // symmetric about the center
  const Ray r = c.generateRay(3, 1);
  EXPECT_NEAR(glm::length(r.d - rays[7].d), 0.0f, kDirTol);
}

}  // namespace
}  // namespace cr
