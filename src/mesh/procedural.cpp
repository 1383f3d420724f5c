// SPDX-License-Identifier: MIT
#include <cuberelief/mesh/procedural.h>

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace cr {

namespace {

// 20 * 4^10 = 21M triangles: beyond that a test meant something else.
constexpr int kMaxSphereLevel = 10;
constexpr int kMaxBoxDivisions = 4096;

// Fills what loadMesh would: white colors, bounds and a report naming the shape.
Mesh finish(Mesh mesh, const std::string& name) {
  mesh.colors.assign(mesh.positions.size(), glm::vec3(1.0f));
  computeBounds(mesh);
  mesh.report.path = name;
  mesh.report.format = "procedural";
  mesh.report.loaded_vertices = mesh.report.vertices = int64_t(mesh.positions.size());
  mesh.report.loaded_polygons = mesh.report.triangles = int64_t(mesh.triangles.size());
  return mesh;
}

// Unit vectors of the subdivided icosahedron and its triangles, counter-clockwise from outside.
// Directions are kept in double until the end, so a level-6 sphere is as round as float allows.
struct UnitSphere {
  std::vector<glm::dvec3> directions;
  std::vector<glm::uvec3> triangles;
};

UnitSphere makeUnitIcosphere(int level) {
  if (level < 0 || level > kMaxSphereLevel)
    throw std::invalid_argument("icosphere level " + std::to_string(level) + " is outside 0.." +
                                std::to_string(kMaxSphereLevel));
  const double phi = std::numbers::phi;
  UnitSphere s;
  s.directions = {{-1, phi, 0}, {1, phi, 0}, {-1, -phi, 0}, {1, -phi, 0},
                  {0, -1, phi}, {0, 1, phi}, {0, -1, -phi}, {0, 1, -phi},
                  {phi, 0, -1}, {phi, 0, 1}, {-phi, 0, -1}, {-phi, 0, 1}};
  for (glm::dvec3& d : s.directions) d = glm::normalize(d);
  s.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  // Orientation from geometry rather than from the table: a typo cannot turn a face inward.
  for (glm::uvec3& t : s.triangles) {
    const glm::dvec3 &a = s.directions[t.x], &b = s.directions[t.y], &c = s.directions[t.z];
    if (glm::dot(glm::cross(b - a, c - a), a + b + c) < 0.0) std::swap(t.y, t.z);
  }
  for (int l = 0; l < level; ++l) {
    std::unordered_map<uint64_t, uint32_t> midpoints;
    midpoints.reserve(s.triangles.size() * 3 / 2);
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const uint64_t key = a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a);
      const auto [it, added] = midpoints.try_emplace(key, uint32_t(s.directions.size()));
      if (added) s.directions.push_back(glm::normalize(s.directions[a] + s.directions[b]));
      return it->second;
    };
    std::vector<glm::uvec3> finer;
    finer.reserve(s.triangles.size() * 4);
    for (const glm::uvec3& t : s.triangles) {
      const uint32_t ab = midpoint(t.x, t.y), bc = midpoint(t.y, t.z), ca = midpoint(t.z, t.x);
      finer.push_back({t.x, ab, ca});
      finer.push_back({t.y, bc, ab});
      finer.push_back({t.z, ca, bc});
      finer.push_back({ab, bc, ca});
    }
    s.triangles = std::move(finer);
  }
  return s;
}

// The bumps: b(x, y, z) = sin(f x) sin(f y) sin(f z) on the unit sphere, and its gradient in R^3.
double bump(const glm::dvec3& u, double f) {
  return std::sin(f * u.x) * std::sin(f * u.y) * std::sin(f * u.z);
}
glm::dvec3 bumpGradient(const glm::dvec3& u, double f) {
  const glm::dvec3 s(std::sin(f * u.x), std::sin(f * u.y), std::sin(f * u.z));
  const glm::dvec3 c(std::cos(f * u.x), std::cos(f * u.y), std::cos(f * u.z));
  return f * glm::dvec3(c.x * s.y * s.z, s.x * c.y * s.z, s.x * s.y * c.z);
}

}  // namespace

Mesh makeIcosphere(int level, float radius, glm::vec3 center) {
  if (!(radius > 0.0f)) throw std::invalid_argument("icosphere radius must be positive");
  UnitSphere s = makeUnitIcosphere(level);
  Mesh mesh;
  mesh.positions.reserve(s.directions.size());
  mesh.normals.reserve(s.directions.size());
  for (const glm::dvec3& d : s.directions) {
    mesh.positions.push_back(glm::vec3(glm::dvec3(center) + double(radius) * d));
    mesh.normals.push_back(glm::vec3(d));
  }
  mesh.triangles = std::move(s.triangles);
  return finish(std::move(mesh), "icosphere(level=" + std::to_string(level) + ")");
}

Mesh makeTorus(float R, float r, int nu, int nv, glm::vec3 center) {
  if (!(r > 0.0f) || !(R > r)) throw std::invalid_argument("torus needs R > r > 0");
  if (nu < 3 || nv < 3) throw std::invalid_argument("torus needs at least 3 x 3 quads");
  Mesh mesh;
  const double twoPi = 2.0 * std::numbers::pi;
  mesh.positions.reserve(size_t(nu) * size_t(nv));
  mesh.normals.reserve(size_t(nu) * size_t(nv));
  for (int i = 0; i < nu; ++i) {
    const double u = twoPi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double v = twoPi * j / nv;
      // Outward normal of the tube; d/du x d/dv points along it, so (i, j) -> (i+1, j) ->
      // (i+1, j+1) is counter-clockwise from outside.
      const glm::dvec3 n(std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v));
      const glm::dvec3 ring(double(R) * std::cos(u), double(R) * std::sin(u), 0.0);
      mesh.positions.push_back(glm::vec3(glm::dvec3(center) + ring + double(r) * n));
      mesh.normals.push_back(glm::vec3(n));
    }
  }
  auto at = [&](int i, int j) { return uint32_t((i % nu) * nv + (j % nv)); };
  mesh.triangles.reserve(size_t(nu) * size_t(nv) * 2);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return finish(std::move(mesh), "torus(R=" + std::to_string(R) + ",r=" + std::to_string(r) + ")");
}

// Each face has its own vertices, so every vertex normal is the exact face normal (a box has no
// smooth normal at its edges). Shared edges repeat bit-identical coordinates, so the box is
// closed by position (countEdges, Embree) though not by index.
Mesh makeBoxes(std::span<const std::pair<glm::vec3, glm::vec3>> boxes, int n) {
  Mesh mesh;
  for (const auto& [lo, hi] : boxes) {
    const Mesh b = makeBox(lo, hi, n);
    const uint32_t base = uint32_t(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), b.positions.begin(), b.positions.end());
    mesh.normals.insert(mesh.normals.end(), b.normals.begin(), b.normals.end());
    mesh.colors.insert(mesh.colors.end(), b.colors.begin(), b.colors.end());
    for (const glm::uvec3& t : b.triangles) mesh.triangles.push_back(t + glm::uvec3(base));
  }
  computeBounds(mesh);
  return mesh;
}

Mesh makeBox(glm::vec3 lo, glm::vec3 hi, int n) {
  if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
    throw std::invalid_argument("box needs lo < hi");
  if (n < 1 || n > kMaxBoxDivisions) throw std::invalid_argument("box divisions outside 1..4096");
  // One table of grid coordinates per axis, ending exactly on hi, shared by all six faces.
  std::array<std::vector<float>, 3> grid;
  for (int a = 0; a < 3; ++a)
    for (int k = 0; k <= n; ++k)
      grid[size_t(a)].push_back(k == n ? hi[a] : lo[a] + (hi[a] - lo[a]) * (float(k) / float(n)));
  Mesh mesh;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      // (u, v, axis) is a right-handed frame, so u x v is +axis; the low side swaps u and v.
      int u = (axis + 1) % 3, v = (axis + 2) % 3;
      if (side == 0) std::swap(u, v);
      glm::vec3 normal(0.0f);
      normal[axis] = side ? 1.0f : -1.0f;
      const uint32_t base = uint32_t(mesh.positions.size());
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          glm::vec3 p;
          p[axis] = side ? hi[axis] : lo[axis];
          p[u] = grid[size_t(u)][size_t(i)];
          p[v] = grid[size_t(v)][size_t(j)];
          mesh.positions.push_back(p);
          mesh.normals.push_back(normal);
        }
      auto at = [&](int i, int j) { return base + uint32_t(j * (n + 1) + i); };
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
          mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    }
  }
  return finish(std::move(mesh), "box(n=" + std::to_string(n) + ")");
}

Mesh makeBumpySphere(int level, float radius, float amplitude, float frequency) {
  if (!(radius > 0.0f) || !(std::abs(amplitude) < radius))
    throw std::invalid_argument("bumpy sphere needs radius > |amplitude|");
  UnitSphere s = makeUnitIcosphere(level);
  const double R = radius, A = amplitude, f = frequency;
  Mesh mesh;
  mesh.positions.reserve(s.directions.size());
  mesh.normals.reserve(s.directions.size());
  for (const glm::dvec3& u : s.directions) {
    const double rho = R + A * bump(u, f);
    // The surface is F(p) = |p| - R - A b(p/|p|) = 0; its gradient is
    // u - (A/|p|) (g - (g.u) u), with g the gradient of b at u (chain rule through p/|p|).
    const glm::dvec3 g = bumpGradient(u, f);
    const glm::dvec3 n = u - (A / rho) * (g - glm::dot(g, u) * u);
    mesh.positions.push_back(glm::vec3(rho * u));
    mesh.normals.push_back(glm::vec3(glm::normalize(n)));
  }
  mesh.triangles = std::move(s.triangles);
  return finish(std::move(mesh), "bumpy sphere(level=" + std::to_string(level) + ")");
}

}  // namespace cr
