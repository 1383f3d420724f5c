// SPDX-License-Identifier: MIT
// The Embree reference backend against analytic answers: a finely tessellated sphere, a glass
// sphere, and self-intersection of secondary rays on a bumpy mesh.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <cuberelief/mesh/procedural.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/render/integrator.h>

namespace cr {
namespace {

constexpr float kRadius = 1.0f;
constexpr int kSphereLevel = 6;  // 81,920 faces

// The tessellation's distance from the analytic sphere: vertices lie on it, and no point of a
// triangle is closer to the center than the triangle's plane.
float tessellationDistance(const Mesh& m) {
  float min_plane = kRadius;
  for (const glm::uvec3& t : m.triangles) {
    const glm::vec3 a = m.positions[t.x], b = m.positions[t.y], c = m.positions[t.z];
    min_plane = std::min(min_plane, glm::dot(glm::normalize(glm::cross(b - a, c - a)), a));
  }
  return kRadius - min_plane;
}

// Float error of positions and t on a unit-sized scene (a few ULPs of 1).
constexpr float kFloatTol = 1e-5f;

// Analytic first root of |o + t d| = r for a unit d, or -1.
float sphereRoot(const glm::vec3& o, const glm::vec3& d, float r, bool far_root = false) {
  const float b = glm::dot(o, d), c = glm::dot(o, o) - r * r;
  const float disc = b * b - c;
  if (disc < 0.0f) return -1.0f;
  return far_root ? -b + std::sqrt(disc) : -b - std::sqrt(disc);
}

glm::vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  glm::vec3 v;
  do v = {g(rng), g(rng), g(rng)};
  while (glm::length(v) < 1e-3f);
  return glm::normalize(v);
}

class ReferenceSphere : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    mesh_ = new Mesh(makeIcosphere(kSphereLevel, kRadius));
    device_ = new EmbreeDevice();
    backend_ = new EmbreeBackend(*device_, *mesh_);
  }
  static void TearDownTestSuite() {
    delete backend_;
    delete device_;
    delete mesh_;
  }
  static Mesh* mesh_;
  static EmbreeDevice* device_;
  static EmbreeBackend* backend_;
};
Mesh* ReferenceSphere::mesh_ = nullptr;
EmbreeDevice* ReferenceSphere::device_ = nullptr;
EmbreeBackend* ReferenceSphere::backend_ = nullptr;

TEST_F(ReferenceSphere, HitsLieOnTheSphereWithinTessellation) {
  const float dev = tessellationDistance(*mesh_);
  ASSERT_GT(dev, 0.0f);
  ASSERT_LT(dev, 1e-3f) << "level " << kSphereLevel << " should be fine";
  // Aim at points within 0.9 r of the center: the angle to the normal stays under 64 degrees,
  // so an error `dev` along the normal is at most dev / cos(64) along the ray.
  const float cos_min = std::sqrt(1.0f - 0.9f * 0.9f);
  std::vector<Ray> rays(20000);
  for (size_t i = 0; i < rays.size(); ++i) {
    std::mt19937 rng{uint32_t(i)};
    const glm::vec3 o = 3.0f * randomUnit(rng);
    const glm::vec3 aim =
        0.9f * kRadius * std::cbrt(std::uniform_real_distribution<float>()(rng)) * randomUnit(rng);
    rays[i].o = o;
    rays[i].d = glm::normalize(aim - o);
    rays[i].tmin = 0.0f;
    rays[i].tmax = INFINITY;
  }
  std::vector<Hit> hits(rays.size());
  backend_->trace(rays, hits, BatchHints{});
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_TRUE(hits[i].hit) << "ray " << i;
    const float r = glm::length(hits[i].p);
    EXPECT_LE(r, kRadius + kFloatTol) << "ray " << i;
    EXPECT_GE(r, kRadius - dev - kFloatTol) << "ray " << i;
    const float t_exact = sphereRoot(rays[i].o, rays[i].d, kRadius);
    EXPECT_NEAR(hits[i].t, t_exact, dev / cos_min + kFloatTol) << "ray " << i;
    EXPECT_LT(glm::dot(hits[i].ng, rays[i].d), 0.0f) << "outside hits see front faces, ray " << i;
    EXPECT_NEAR(glm::length(hits[i].n), 1.0f, kFloatTol);
  }
}

TEST_F(ReferenceSphere, AllEmbreeCallsAgree) {
  Camera cam = standardView(7, mesh_->bounds, 64, 48);
  const std::vector<Ray> rays = cam.generateRays();
  std::vector<Hit> single(rays.size()), packet(rays.size()), stream(rays.size());
  backend_->setCall(EmbreeCall::Single);
  backend_->trace(rays, single, BatchHints{true, cam.width});
  backend_->setCall(EmbreeCall::Packet16);
  backend_->trace(rays, packet, BatchHints{true, cam.width});
  backend_->setCall(EmbreeCall::Stream);
  backend_->trace(rays, stream, BatchHints{});
  backend_->setCall(EmbreeCall::Auto);
  size_t hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(single[i].hit, packet[i].hit) << "pixel " << i;
    ASSERT_EQ(single[i].hit, stream[i].hit) << "pixel " << i;
    if (!single[i].hit) continue;
    ++hits;
    // The same triangle up to ties on shared edges, so compare the points, not the ids.
    EXPECT_NEAR(glm::length(single[i].p - packet[i].p), 0.0f, kFloatTol) << "pixel " << i;
    EXPECT_NEAR(glm::length(single[i].p - stream[i].p), 0.0f, kFloatTol) << "pixel " << i;
  }
  // The view frames the bounding box's sphere (radius sqrt(3)), so the unit sphere covers ~16%.
  EXPECT_GT(hits, rays.size() / 10);
}

TEST_F(ReferenceSphere, GlassSphereRefractsOutWhereTheAnalyticAnswerSays) {
  const float ior = 1.5f;
  Camera cam;
  cam.eye = {0.0f, 0.0f, 4.0f};
  cam.target = {0.0f, 0.0f, 0.0f};
  cam.fov_y_deg = 30.0f;
  cam.width = cam.height = 64;
  const RenderResult r = renderAll(*backend_, cam, IntegratorOptions{ior});
  const RayPass& primary = r.pass(RayKind::Primary);
  const RayPass& out = r.pass(RayKind::Refracted);
  size_t checked = 0;
  for (size_t i = 0; i < primary.rays.size(); ++i) {
    const Ray& pr = primary.rays[i];
    const float t0 = sphereRoot(pr.o, pr.d, kRadius);
    if (t0 < 0.0f) continue;
    const glm::vec3 p0 = pr.o + t0 * pr.d;
    // Stay away from grazing incidence, where refraction amplifies the normal's small error.
    if (-glm::dot(pr.d, p0) < 0.5f) continue;
    ASSERT_TRUE(primary.hits[i].hit) << "pixel " << i;
    glm::vec3 inside;
    ASSERT_TRUE(refractDirection(pr.d, p0, 1.0f / ior, inside));
    const float t1 = sphereRoot(p0, inside, kRadius, true);
    const glm::vec3 p1 = p0 + t1 * inside;
    glm::vec3 exit_dir;
    ASSERT_TRUE(refractDirection(inside, -p1, ior, exit_dir)) << "a sphere never traps a ray";
    const Ray& ray = out.rays[i];
    ASSERT_GT(ray.tmax, ray.tmin) << "pixel " << i << " has no outgoing refracted ray";
    // Tolerance: interpolated vertex normals on this tessellation are within ~1e-3 rad of the
    // sphere's, and the chord (< 2 r) and the exit refraction (x 1.5) amplify that.
    EXPECT_NEAR(glm::length(ray.o - p1), 0.0f, 8e-3f) << "pixel " << i;
    EXPECT_NEAR(glm::length(ray.d - exit_dir), 0.0f, 8e-3f) << "pixel " << i;
    EXPECT_FALSE(out.hits[i].hit) << "a lone sphere: the outgoing ray escapes, pixel " << i;
    ++checked;
  }
  EXPECT_GT(checked, 500u);
}

TEST(ReferenceSelfIntersection, SecondaryRaysNeverRehitTheirOriginTriangle) {
  const Mesh mesh = makeBumpySphere(5, 1.0f, 0.08f, 7.0f);
  EmbreeDevice device;
  EmbreeBackend backend(device, mesh);
  // 1M secondary rays: 512K origins hit from outside, each spawning one ray into the hemisphere
  // above the surface and one through it (offset flipped), in random directions.
  constexpr size_t kOrigins = 1u << 19;
  std::vector<Ray> primary(kOrigins);
  for (size_t i = 0; i < kOrigins; ++i) {
    std::mt19937 rng(uint32_t(i) * 2654435761u);
    const glm::vec3 o = 3.0f * randomUnit(rng);
    primary[i].o = o;
    primary[i].d = glm::normalize(0.7f * randomUnit(rng) - o);
    primary[i].tmin = 0.0f;
    primary[i].tmax = INFINITY;
  }
  std::vector<Hit> hits(kOrigins);
  backend.trace(primary, hits, BatchHints{});
  std::vector<Ray> secondary;
  std::vector<uint32_t> origin_prim;
  secondary.reserve(2 * kOrigins);
  for (size_t i = 0; i < kOrigins; ++i) {
    if (!hits[i].hit) continue;
    std::mt19937 rng(uint32_t(i) + 17u);
    const glm::vec3 ng = hits[i].ng;  // outward: every hit here is a front face
    for (float side : {1.0f, -1.0f}) {
      glm::vec3 d = randomUnit(rng);
      if (glm::dot(d, ng) * side < 0.0f) d = -d;
      Ray r;
      r.o = offsetRayOrigin(hits[i].p, side * ng);
      r.d = d;
      r.tmin = 0.0f;
      r.tmax = INFINITY;
      secondary.push_back(r);
      origin_prim.push_back(hits[i].prim);
    }
  }
  ASSERT_GT(secondary.size(), 1000000u);
  std::vector<Hit> sh(secondary.size());
  backend.trace(secondary, sh, BatchHints{});
  // "Near 0": within a thousandth of the radius; a legitimate re-hit of the same planar
  // triangle is impossible at any t, so this only excludes nothing real.
  constexpr float kNearZero = 1e-3f;
  size_t self_hits = 0;
  for (size_t i = 0; i < secondary.size(); ++i)
    if (sh[i].hit && sh[i].prim == origin_prim[i] && sh[i].t < kNearZero) ++self_hits;
  EXPECT_EQ(self_hits, 0u) << "of " << secondary.size() << " secondary rays";
}

}  // namespace
}  // namespace cr
