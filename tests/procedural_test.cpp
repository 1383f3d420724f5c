// SPDX-License-Identifier: MIT
// The procedural meshes other tests build on: closed, outward, with unit normals that agree with
// the geometry, and volumes within a stated tessellation error of the analytic ones.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>

namespace cr {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr float kUnitTolerance = 1e-5f;

void expectClosedAndOutward(const Mesh& m, glm::vec3 inside) {
  const EdgeCounts e = countEdges(m);
  EXPECT_EQ(e.boundary, 0);
  EXPECT_EQ(e.inconsistent, 0);
  EXPECT_EQ(e.nonmanifold, 0);
  ASSERT_EQ(m.normals.size(), m.positions.size());
  ASSERT_EQ(m.colors.size(), m.positions.size());
  for (const glm::vec3& n : m.normals) ASSERT_NEAR(glm::length(n), 1.0f, kUnitTolerance);
  // Star-shaped around `inside`: every triangle faces away from it, and its vertex normals
  // agree with its winding.
  for (const glm::uvec3& t : m.triangles) {
    const glm::vec3 a = m.positions[t.x], b = m.positions[t.y], c = m.positions[t.z];
    const glm::vec3 ng = glm::cross(b - a, c - a);
    ASSERT_GT(glm::dot(ng, (a + b + c) / 3.0f - inside), 0.0f);
    for (int k = 0; k < 3; ++k) ASSERT_GT(glm::dot(ng, m.normals[t[k]]), 0.0f);
  }
}

// The largest circumradius of the triangles: a sphere of radius R inscribed with faces this size
// keeps every face within h = R - sqrt(R^2 - rho^2) of the sphere, so the polyhedron holds the
// sphere of radius R - h and its volume deficit is at most 1 - (1 - h/R)^3.
double maxCircumradius(const Mesh& m) {
  double rho = 0.0;
  for (const glm::uvec3& t : m.triangles) {
    const glm::dvec3 a(m.positions[t.x]), b(m.positions[t.y]), c(m.positions[t.z]);
    const double la = glm::length(b - c), lb = glm::length(c - a), lc = glm::length(a - b);
    const double area2 = glm::length(glm::cross(b - a, c - a));
    rho = std::max(rho, la * lb * lc / (2.0 * area2));
  }
  return rho;
}

TEST(Procedural, IcosphereIsClosedOutwardAndRound) {
  const glm::vec3 center(1.0f, -2.0f, 0.5f);
  const float radius = 2.5f;
  for (int level = 0; level <= 5; ++level) {
    SCOPED_TRACE(level);
    const Mesh m = makeIcosphere(level, radius, center);
    EXPECT_EQ(m.faceCount(), size_t(20) << (2 * level));
    EXPECT_EQ(m.positions.size(), 10 * (size_t(1) << (2 * level)) + 2);  // Euler: V = F/2 + 2
    expectClosedAndOutward(m, center);
    for (size_t i = 0; i < m.positions.size(); ++i) {
      ASSERT_NEAR(glm::distance(m.positions[i], center), radius, 1e-5f * radius);
      ASSERT_NEAR(glm::distance(m.normals[i], (m.positions[i] - center) / radius), 0.0f, 1e-5f);
    }
    const double sphere = 4.0 / 3.0 * kPi * std::pow(radius, 3);
    const double h = radius - std::sqrt(radius * radius - std::pow(maxCircumradius(m), 2));
    const double maxDeficit = 1.0 - std::pow(1.0 - h / radius, 3);
    const double volume = signedVolume(m);
    EXPECT_LT(volume, sphere);
    EXPECT_GT(volume, sphere * (1.0 - maxDeficit)) << "deficit bound " << maxDeficit;
  }
  // Finely tessellated spheres for other tests: level 6 is 81920 faces within 0.1% of the volume.
  const Mesh fine = makeIcosphere(6);
  EXPECT_EQ(fine.faceCount(), 81920u);
  EXPECT_NEAR(signedVolume(fine), 4.0 / 3.0 * kPi, 1e-3 * 4.0 / 3.0 * kPi);
  EXPECT_NEAR(fine.bounds.hi.x, 1.0f, 1e-6f);
}

TEST(Procedural, TorusIsClosedOutwardAndHasItsVolume) {
  const float R = 2.0f, r = 0.5f;
  const glm::vec3 center(0.0f, 0.0f, 3.0f);
  const Mesh m = makeTorus(R, r, 64, 32, center);
  EXPECT_EQ(m.faceCount(), 64u * 32u * 2u);
  const EdgeCounts e = countEdges(m);
  EXPECT_EQ(e.boundary + e.inconsistent + e.nonmanifold, 0);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    ASSERT_NEAR(glm::length(m.normals[i]), 1.0f, kUnitTolerance);
    // The normal points from the tube's center line to the vertex.
    const glm::vec3 p = m.positions[i] - center;
    const glm::vec3 ring = R * glm::normalize(glm::vec3(p.x, p.y, 0.0f));
    ASSERT_NEAR(glm::distance(m.normals[i], (p - ring) / r), 0.0f, 1e-4f);
  }
  for (const glm::uvec3& t : m.triangles) {
    const glm::vec3 ng =
        glm::cross(m.positions[t.y] - m.positions[t.x], m.positions[t.z] - m.positions[t.x]);
    for (int k = 0; k < 3; ++k) ASSERT_GT(glm::dot(ng, m.normals[t[k]]), 0.0f);
  }
  // Inscribed polygons lose area: 32 sides keep sin(2pi/32) 32/(2pi) = 99.36% of the tube's
  // section, and 64 around the ring about 99.8%; 1% covers both.
  const double analytic = 2.0 * kPi * kPi * R * r * r;
  EXPECT_LT(signedVolume(m), analytic);
  EXPECT_GT(signedVolume(m), 0.99 * analytic);
}

TEST(Procedural, BoxIsClosedByPositionWithFlatNormals) {
  const glm::vec3 lo(-1.0f, 0.0f, 2.0f), hi(3.0f, 0.5f, 2.25f);
  for (int n : {1, 3, 8}) {
    SCOPED_TRACE(n);
    const Mesh m = makeBox(lo, hi, n);
    EXPECT_EQ(m.faceCount(), size_t(12 * n * n));
    expectClosedAndOutward(m, 0.5f * (lo + hi));
    const glm::vec3 size = hi - lo;
    EXPECT_NEAR(signedVolume(m), double(size.x * size.y * size.z), 1e-6);
    EXPECT_EQ(m.bounds.lo, lo);
    EXPECT_EQ(m.bounds.hi, hi);
    // Each vertex belongs to one face and carries that face's normal exactly.
    for (const glm::uvec3& t : m.triangles) {
      const glm::vec3 ng = glm::normalize(
          glm::cross(m.positions[t.y] - m.positions[t.x], m.positions[t.z] - m.positions[t.x]));
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(glm::distance(ng, m.normals[t[k]]), 0.0f, 1e-6f);
    }
  }
}

TEST(Procedural, BumpySphereHasAnalyticNormals) {
  const float radius = 1.0f, amplitude = 0.05f, frequency = 6.0f;
  const Mesh m = makeBumpySphere(5, radius, amplitude, frequency);
  expectClosedAndOutward(m, glm::vec3(0.0f));
  for (const glm::vec3& p : m.positions) {
    ASSERT_LE(glm::length(p), radius + amplitude + 1e-5f);
    ASSERT_GE(glm::length(p), radius - amplitude - 1e-5f);
  }
  // The analytic normals and those of the triangles agree where the tessellation resolves the
  // bumps (level 5: about 25 vertices per bump wavelength).
  Mesh fromTriangles = m;
  computeAngleWeightedNormals(fromTriangles);
  double meanDot = 0.0, minDot = 1.0;
  for (size_t i = 0; i < m.normals.size(); ++i) {
    const double d = glm::dot(m.normals[i], fromTriangles.normals[i]);
    meanDot += d;
    minDot = std::min(minDot, d);
  }
  meanDot /= double(m.normals.size());
  EXPECT_GT(meanDot, 0.9999);
  EXPECT_GT(minDot, 0.999);
  // And the bumps are there: the normals are not the radial ones.
  double maxTilt = 0.0;
  for (size_t i = 0; i < m.normals.size(); ++i)
    maxTilt =
        std::max(maxTilt, 1.0 - double(glm::dot(m.normals[i], glm::normalize(m.positions[i]))));
  EXPECT_GT(maxTilt, 0.01);
}

TEST(Procedural, RefusesImpossibleParameters) {
  EXPECT_THROW(makeIcosphere(-1), std::invalid_argument);
  EXPECT_THROW(makeIcosphere(11), std::invalid_argument);
  EXPECT_THROW(makeIcosphere(1, 0.0f), std::invalid_argument);
  EXPECT_THROW(makeTorus(1.0f, 2.0f, 8, 8), std::invalid_argument);
  EXPECT_THROW(makeTorus(2.0f, 1.0f, 2, 8), std::invalid_argument);
  EXPECT_THROW(makeBox(glm::vec3(1), glm::vec3(0)), std::invalid_argument);
  EXPECT_THROW(makeBox(glm::vec3(0), glm::vec3(1), 0), std::invalid_argument);
  EXPECT_THROW(makeBumpySphere(2, 1.0f, 1.0f, 4.0f), std::invalid_argument);
}

}  // namespace
}  // namespace cr
