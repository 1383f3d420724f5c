// SPDX-License-Identifier: MIT
// The cell complex: the triangle-box overlap test against a clipping reference, the G cells'
// triangle lists against brute force, and the W/G/B classification on closed, open and
// multi-component meshes with a known answer.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cuberelief/cells/cells.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/util/error.h>

#include "test_util.h"

namespace cr {
namespace {

using test::SplitMix64;

using glm::dvec3;

std::string str(const dvec3& v) {
  std::ostringstream os;
  os << std::setprecision(17) << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return os.str();
}

// ---- Test meshes, built here so these tests need neither files nor procedural.cpp. ----

void addQuad(Mesh& m, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
  uint32_t base = uint32_t(m.positions.size());
  for (const glm::vec3& p : {a, b, c, d}) m.positions.push_back(p);
  m.triangles.push_back({base, base + 1, base + 2});
  m.triangles.push_back({base, base + 2, base + 3});
}

// Axis-aligned box, each face two triangles; `skipFace` (0..5 as -x,+x,-y,+y,-z,+z) leaves one
// face open.
void addBox(Mesh& m, glm::vec3 lo, glm::vec3 hi, int skipFace = -1) {
  glm::vec3 p[8];
  for (int i = 0; i < 8; ++i)
    p[i] = {(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
  const int faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (int f = 0; f < 6; ++f)
    if (f != skipFace) addQuad(m, p[faces[f][0]], p[faces[f][1]], p[faces[f][2]], p[faces[f][3]]);
}

// Closed UV sphere (poles shared), nu around, nv from pole to pole.
void addSphere(Mesh& m, glm::vec3 center, float r, int nu, int nv) {
  uint32_t base = uint32_t(m.positions.size());
  m.positions.push_back(center + glm::vec3(0, 0, r));
  for (int j = 1; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      float th = float(M_PI) * float(j) / float(nv), ph = 2.0f * float(M_PI) * float(i) / float(nu);
      m.positions.push_back(center + r * glm::vec3(std::sin(th) * std::cos(ph),
                                                   std::sin(th) * std::sin(ph), std::cos(th)));
    }
  uint32_t south = uint32_t(m.positions.size());
  m.positions.push_back(center - glm::vec3(0, 0, r));
  auto ring = [&](int j, int i) { return base + 1 + uint32_t((j - 1) * nu + (i % nu)); };
  for (int i = 0; i < nu; ++i) {
    m.triangles.push_back({base, ring(1, i), ring(1, i + 1)});
    m.triangles.push_back({south, ring(nv - 1, i + 1), ring(nv - 1, i)});
    for (int j = 1; j + 1 < nv; ++j) {
      m.triangles.push_back({ring(j, i), ring(j + 1, i), ring(j + 1, i + 1)});
      m.triangles.push_back({ring(j, i), ring(j + 1, i + 1), ring(j, i + 1)});
    }
  }
}

// ---- Triangle-box overlap ----

struct Polygon {
  std::vector<dvec3> v;
};

// Reference: clip the triangle to the closed box, plane by plane (Sutherland-Hodgman); the
// triangle overlaps the box when something is left.
bool clipReferenceOverlaps(dvec3 lo, dvec3 hi, const dvec3 tri[3]) {
  Polygon poly{{tri[0], tri[1], tri[2]}};
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      double bound = side ? hi[axis] : lo[axis], sign = side ? 1.0 : -1.0;
      Polygon out;
      for (size_t i = 0; i < poly.v.size(); ++i) {
        dvec3 a = poly.v[i], b = poly.v[(i + 1) % poly.v.size()];
        double da = sign * (a[axis] - bound), db = sign * (b[axis] - bound);
        if (da <= 0.0) out.v.push_back(a);
        if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0))
          out.v.push_back(a + (b - a) * (da / (da - db)));
      }
      poly = out;
      if (poly.v.empty()) return false;
    }
  return true;
}

bool sat(dvec3 lo, dvec3 hi, const dvec3 t[3]) {
  return triangleOverlapsBox(0.5 * (lo + hi), 0.5 * (hi - lo), t[0], t[1], t[2]);
}

// The clipping reference rounds at its intersection points, so it is trusted only away from
// touching: the SAT must say yes when the box shrunk by kClipMargin still overlaps, and no when the
// box grown by it does not. 1e-9 of a unit cell is far above double rounding of the clip (~1e-15).
constexpr double kClipMargin = 1e-9;

enum class TriKind { General, Tiny, AxisAligned, OnBoxFace, Sliver, Degenerate, Count };

void randomTriangle(SplitMix64& rng, TriKind kind, dvec3 t[3]) {
  std::uniform_real_distribution<double> u(-1.0, 2.0), u01(0.0, 1.0);
  std::uniform_int_distribution<int> axisPick(0, 2), valuePick(0, 4);
  auto point = [&] { return dvec3(u(rng), u(rng), u(rng)); };
  switch (kind) {
    case TriKind::General:
      for (int k = 0; k < 3; ++k) t[k] = point();
      break;
    case TriKind::Tiny: {
      dvec3 c(u01(rng) * 1.2 - 0.1, u01(rng) * 1.2 - 0.1, u01(rng) * 1.2 - 0.1);
      double s = std::pow(10.0, -4.0 - 3.0 * u01(rng));
      for (int k = 0; k < 3; ++k) t[k] = c + s * (dvec3(u01(rng), u01(rng), u01(rng)) - 0.5);
      break;
    }
    case TriKind::AxisAligned:
    case TriKind::OnBoxFace: {
      // All three vertices share one coordinate: a box face plane, just off it, or anywhere.
      const double values[5] = {0.0, 1.0, -1e-12, 1.0 + 1e-12, u01(rng)};
      int axis = axisPick(rng);
      int v = valuePick(rng);
      double value = kind == TriKind::OnBoxFace ? values[v % 2] : values[v];
      for (int k = 0; k < 3; ++k) {
        t[k] = point();
        t[k][axis] = value;
      }
      break;
    }
    case TriKind::Sliver: {
      dvec3 a = point(), b = point();
      t[0] = a;
      t[1] = b;
      t[2] = 0.5 * (a + b) + 1e-7 * (point() - 0.5);
      break;
    }
    default: {  // a segment or a point
      t[0] = point();
      t[1] = valuePick(rng) < 2 ? t[0] : point();
      t[2] = t[1];
      break;
    }
  }
}

TEST(TriangleBoxOverlap, AgreesWithClippingOnRandomTriangles) {
  const dvec3 lo(0.0), hi(1.0), margin(kClipMargin);
  int counts[2] = {};
  for (int kind = 0; kind < int(TriKind::Count); ++kind)
    for (uint32_t i = 0; i < 20000; ++i) {
      SplitMix64 rng(uint64_t(kind) << 32 | i);
      dvec3 t[3];
      randomTriangle(rng, TriKind(kind), t);
      bool got = sat(lo, hi, t);
      ++counts[got];
      bool mustHit = clipReferenceOverlaps(lo + margin, hi - margin, t);
      bool mayHit = clipReferenceOverlaps(lo - margin, hi + margin, t);
      EXPECT_TRUE(got || !mustHit) << "missed overlap, kind " << kind << " iteration " << i << ": "
                                   << str(t[0]) << str(t[1]) << str(t[2]);
      EXPECT_TRUE(!got || mayHit) << "false overlap, kind " << kind << " iteration " << i << ": "
                                  << str(t[0]) << str(t[1]) << str(t[2]);
    }
  // Both outcomes well represented, or the comparison proves little.
  EXPECT_GT(counts[0], 10000);
  EXPECT_GT(counts[1], 10000);
}

// Independent of clipping: any sample point of the triangle inside the box proves overlap.
TEST(TriangleBoxOverlap, DenseSamplesInsideTheBoxImplyOverlap) {
  const dvec3 lo(0.0), hi(1.0);
  for (uint32_t i = 0; i < 5000; ++i) {
    SplitMix64 rng(uint64_t(i) + (1ull << 40));
    dvec3 t[3];
    randomTriangle(rng, TriKind::General, t);
    bool sampleInside = false;
    const int s = 40;
    for (int a = 0; a <= s && !sampleInside; ++a)
      for (int b = 0; a + b <= s; ++b) {
        dvec3 p = (double(a) * t[0] + double(b) * t[1] + double(s - a - b) * t[2]) / double(s);
        if (glm::all(glm::greaterThanEqual(p, lo)) && glm::all(glm::lessThanEqual(p, hi))) {
          sampleInside = true;
          break;
        }
      }
    if (sampleInside) {
      EXPECT_TRUE(sat(lo, hi, t)) << "iteration " << i << ": " << str(t[0]) << str(t[1])
                                  << str(t[2]);
    }
  }
}

TEST(TriangleBoxOverlap, TouchingCounts) {
  // On the face z = 1 shared by [0,1]^3 and the box above: both get it, the box two above does not.
  const dvec3 onFace[3] = {{0.2, 0.2, 1.0}, {0.8, 0.3, 1.0}, {0.5, 0.9, 1.0}};
  EXPECT_TRUE(sat(dvec3(0.0), dvec3(1.0), onFace));
  EXPECT_TRUE(sat(dvec3(0, 0, 1), dvec3(1, 1, 2), onFace));
  EXPECT_FALSE(sat(dvec3(0, 0, 2), dvec3(1, 1, 3), onFace));
  // One vertex exactly on the corner (1,1,1), the rest outside.
  const dvec3 corner[3] = {{1, 1, 1}, {2, 1.5, 1.2}, {1.5, 2, 1.7}};
  EXPECT_TRUE(sat(dvec3(0.0), dvec3(1.0), corner));
  const double eps = std::ldexp(1.0, -40);
  const dvec3 nearCorner[3] = {{1 + eps, 1, 1}, {2, 1.5, 1.2}, {1.5, 2, 1.7}};
  EXPECT_FALSE(sat(dvec3(0.0), dvec3(1.0), nearCorner));
  // Touching the box edge x = y = 1 with an edge of the triangle in the plane x + y = 2: only the
  // plane and edge axes separate the shifted version, not the bounding boxes.
  const dvec3 onEdge[3] = {{1.5, 0.5, 0.5}, {0.5, 1.5, 0.5}, {1.0, 1.0, 3.0}};
  EXPECT_TRUE(sat(dvec3(0.0), dvec3(1.0), onEdge));
  const dvec3 offEdge[3] = {{1.5 + eps, 0.5, 0.5}, {0.5 + eps, 1.5, 0.5}, {1.0 + eps, 1.0, 3.0}};
  EXPECT_FALSE(sat(dvec3(0.0), dvec3(1.0), offEdge));
  // A triangle whose bounding box and plane both meet the box, separated only by an edge axis.
  const dvec3 edgeSeparated[3] = {{1.2, -0.5, 0.5}, {2.0, 0.3, 0.5}, {1.6, -0.1, 2.0}};
  EXPECT_EQ(sat(dvec3(0.0), dvec3(1.0), edgeSeparated),
            clipReferenceOverlaps(dvec3(0.0), dvec3(1.0), edgeSeparated));
  // Degenerate: a point inside, a segment through, a segment past a corner.
  const dvec3 point[3] = {{0.5, 0.5, 0.5}, {0.5, 0.5, 0.5}, {0.5, 0.5, 0.5}};
  EXPECT_TRUE(sat(dvec3(0.0), dvec3(1.0), point));
  const dvec3 through[3] = {{-1, 0.5, 0.5}, {2, 0.5, 0.5}, {2, 0.5, 0.5}};
  EXPECT_TRUE(sat(dvec3(0.0), dvec3(1.0), through));
  const dvec3 past[3] = {{2.1, 0.0, 0.5}, {0.0, 2.1, 0.5}, {0.0, 2.1, 0.5}};
  EXPECT_FALSE(sat(dvec3(0.0), dvec3(1.0), past));
}

// ---- The complex ----

::testing::AssertionResult sameComplex(const CellComplex& a, const CellComplex& b) {
  if (a.classes != b.classes) return ::testing::AssertionFailure() << "classes differ";
  if (a.greyCells != b.greyCells) return ::testing::AssertionFailure() << "G cells differ";
  if (a.triangleOffsets != b.triangleOffsets || a.triangleIndices != b.triangleIndices)
    return ::testing::AssertionFailure() << "triangle lists differ";
  if (a.externalFaces != b.externalFaces)
    return ::testing::AssertionFailure() << "external faces differ";
  return ::testing::AssertionSuccess();
}

// The definitions, checked cell by cell: W cells are exactly the non-G cells reachable from outside
// (so no W cell shares a face with a B cell), external faces are exactly the G faces next to W or
// the boundary, and the CSR lists are exactly the triangles overlapping each cell.
void checkDefinitions(const CellComplex& cx, const Mesh& mesh, bool bruteForceLists) {
  const Grid& g = cx.grid;
  ASSERT_EQ(cx.classes.size(), g.cellCount());
  for (uint32_t i = 0; i < g.cellCount(); ++i) {
    glm::ivec3 c = g.coords(i);
    ASSERT_EQ(g.linear(c), i);
    CellClass k = cx.classes[i];
    EXPECT_EQ(k == CellClass::Grey, cx.greyIndex[i] >= 0);
    for (int f = 0; f < 6; ++f) {
      CellClass nb = cx.classOf(c + kFaceNeighbor[f]);
      if (k == CellClass::White) {
        EXPECT_NE(nb, CellClass::Black) << "W-B face at cell " << i;
      }
      if (k == CellClass::Black) {
        EXPECT_NE(nb, CellClass::White) << "B-W face at cell " << i;
      }
    }
  }
  for (size_t gi = 0; gi < cx.greyCount(); ++gi) {
    glm::ivec3 c = cx.greyCoords(gi);
    EXPECT_EQ(cx.greyIndex[cx.greyCells[gi]], int(gi));
    if (gi > 0) {
      EXPECT_LT(cx.greyCells[gi - 1], cx.greyCells[gi]);
    }
    uint8_t ext = 0;
    for (int f = 0; f < 6; ++f)
      if (cx.classOf(c + kFaceNeighbor[f]) == CellClass::White) ext |= uint8_t(1 << f);
    EXPECT_EQ(cx.externalFaces[gi], ext) << "G cell " << gi;
    if (!bruteForceLists) continue;
    std::vector<uint32_t> expect;
    const dvec3 lo(c), hi = lo + 1.0;
    for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      const glm::uvec3& tri = mesh.triangles[t];
      const dvec3 v[3] = {g.toGrid(mesh.positions[tri.x]), g.toGrid(mesh.positions[tri.y]),
                          g.toGrid(mesh.positions[tri.z])};
      if (sat(lo, hi, v)) expect.push_back(t);
    }
    auto got = cx.trianglesOf(gi);
    EXPECT_EQ(std::vector<uint32_t>(got.begin(), got.end()), expect) << "G cell " << gi;
  }
  if (bruteForceLists) {  // and no non-G cell is overlapped
    for (uint32_t i = 0; i < g.cellCount(); ++i) {
      if (cx.classes[i] == CellClass::Grey) continue;
      const dvec3 lo(g.coords(i)), hi = lo + 1.0;
      for (const glm::uvec3& tri : mesh.triangles) {
        const dvec3 v[3] = {g.toGrid(mesh.positions[tri.x]), g.toGrid(mesh.positions[tri.y]),
                            g.toGrid(mesh.positions[tri.z])};
        EXPECT_FALSE(sat(lo, hi, v)) << "non-G cell " << i << " is overlapped";
      }
    }
  }
}

TEST(Grid, IsAPaddedCubeAroundTheMesh) {
  Mesh m;
  addBox(m, {-1.0f, 2.0f, 0.0f}, {3.0f, 2.5f, 1.0f});
  for (int n : {1, 7, 64}) {
    CellComplex cx = buildCellComplex(m, n);
    Bounds3 cube = cx.grid.cubeBounds();
    glm::vec3 side = cube.extent();
    EXPECT_FLOAT_EQ(side.x, side.y);
    EXPECT_FLOAT_EQ(side.x, side.z);
    EXPECT_NEAR(side.x, 4.0f * (1.0f + 2.0f * kCubePadding), 1e-5f);
    for (const glm::vec3& p : m.positions) {  // strictly inside, never on the boundary
      EXPECT_TRUE(glm::all(glm::greaterThan(p, cube.lo)) && glm::all(glm::lessThan(p, cube.hi)));
      glm::dvec3 gp = cx.grid.toGrid(p);
      EXPECT_TRUE(gp.x > 0.0 && gp.y > 0.0 && gp.z > 0.0 && gp.x < n && gp.y < n && gp.z < n);
    }
    EXPECT_NEAR(glm::length(cube.center() - glm::vec3(1.0f, 2.25f, 0.5f)), 0.0f, 1e-5f);
  }
}

TEST(CellComplex, RejectsBadGridSizes) {
  Mesh m;
  addBox(m, glm::vec3(0.0f), glm::vec3(1.0f));
  EXPECT_THROW(buildCellComplex(m, 0), Error);
  EXPECT_THROW(buildCellComplex(m, kMaxGridSize + 1), Error);
}

TEST(CellComplex, TriangleListsMatchBruteForceOnRandomMeshes) {
  for (uint32_t it = 0; it < 30; ++it) {
    SplitMix64 rng(it + 1000u);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f), scale(0.01f, 0.8f);
    Mesh m;
    int tris = 5 + int(it % 20);
    for (int t = 0; t < tris; ++t) {
      glm::vec3 c(u(rng), u(rng), u(rng));
      float s = scale(rng);
      for (int k = 0; k < 3; ++k) m.positions.push_back(c + s * glm::vec3(u(rng), u(rng), u(rng)));
      m.triangles.push_back(glm::uvec3(3 * t, 3 * t + 1, 3 * t + 2));
    }
    int n = 1 + int(it % 9);
    SCOPED_TRACE("iteration " + std::to_string(it) + ", N = " + std::to_string(n));
    checkDefinitions(buildCellComplex(m, n), m, true);
  }
}

TEST(CellComplex, ClosedSphereHasBlackInsideWhiteOutside) {
  Mesh m;
  const float r = 1.0f;
  addSphere(m, glm::vec3(0.0f), r, 48, 24);
  // The tessellation lies between r * cos(max half-angle) and r; a conservative inner radius.
  const float inner = r * std::cos(float(M_PI) / 24.0f);
  for (int n : {4, 16, 32}) {
    CellComplex cx = buildCellComplex(m, n);
    SCOPED_TRACE("N = " + std::to_string(n));
    checkDefinitions(cx, m, n <= 16);
    EXPECT_GT(cx.count(CellClass::Black), 0u);
    for (uint32_t i = 0; i < cx.grid.cellCount(); ++i) {
      Bounds3 b = cx.grid.cellBounds(cx.grid.coords(i));
      float dc = glm::length(b.center());
      if (cx.classes[i] == CellClass::White) {
        EXPECT_GT(dc, inner) << "W cell " << i;
      }
      if (cx.classes[i] == CellClass::Black) {
        EXPECT_LT(dc, r) << "B cell " << i;
      }
    }
  }
}

TEST(CellComplex, OpenBoxHasNoBlackCells) {
  Mesh closed, open;
  addBox(closed, glm::vec3(-1.0f), glm::vec3(1.0f));
  addBox(open, glm::vec3(-1.0f), glm::vec3(1.0f), 5);
  CellComplex c = buildCellComplex(closed, 8), o = buildCellComplex(open, 8);
  checkDefinitions(c, closed, true);
  checkDefinitions(o, open, true);
  EXPECT_GT(c.count(CellClass::Black), 0u);
  EXPECT_EQ(o.count(CellClass::Black), 0u) << "the inside must leak out through the open face";
}

TEST(CellComplex, QuadOnASharedFaceGoesToBothLayers) {
  // The quad z = 0 is the cube's middle plane; with N a power of two the grid coordinates are
  // exact (lo = -1.002, cell = 2.004 / N), so it lies exactly on the face between layers N/2 - 1
  // and N/2, and both layers must hold it.
  Mesh m;
  addQuad(m, {-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0});
  const int n = 4;
  CellComplex cx = buildCellComplex(m, n);
  ASSERT_EQ(cx.grid.toGrid(glm::vec3(0.0f)).z, double(n / 2));
  checkDefinitions(cx, m, true);
  EXPECT_EQ(cx.greyCount(), size_t(2 * n * n));
  for (size_t g = 0; g < cx.greyCount(); ++g) {
    glm::ivec3 c = cx.greyCoords(g);
    EXPECT_TRUE(c.z == n / 2 - 1 || c.z == n / 2) << "G cell at z = " << c.z;
    // The quad's diagonal y = x splits it; cells that touch the diagonal (|x - y| <= 1, closed
    // boxes) hold both triangles.
    EXPECT_EQ(cx.trianglesOf(g).size(), std::abs(c.x - c.y) <= 1 ? 2u : 1u) << "G cell " << g;
    // Below and above: W; across the quad: G (internal).
    uint8_t ext = cx.externalFaces[g];
    EXPECT_TRUE(ext & (c.z == n / 2 ? (1 << 5) : (1 << 4)));
    EXPECT_FALSE(ext & (c.z == n / 2 ? (1 << 4) : (1 << 5)));
  }
  EXPECT_EQ(cx.count(CellClass::Black), 0u);
}

TEST(CellComplex, MultipleComponents) {
  // Two separate spheres: each has its own B region and W runs between them.
  Mesh two;
  addSphere(two, {-2.0f, 0.0f, 0.0f}, 1.0f, 32, 16);
  addSphere(two, {2.0f, 0.0f, 0.0f}, 1.0f, 32, 16);
  CellComplex cx = buildCellComplex(two, 16);
  checkDefinitions(cx, two, false);
  size_t left = 0, right = 0;
  for (uint32_t i = 0; i < cx.grid.cellCount(); ++i) {
    glm::vec3 c = cx.grid.cellBounds(cx.grid.coords(i)).center();
    if (cx.classes[i] == CellClass::Black) (c.x < 0.0f ? left : right)++;
    if (std::abs(c.x) < 0.5f) {
      EXPECT_EQ(cx.classes[i], CellClass::White) << "cell " << i;
    }
  }
  EXPECT_GT(left, 0u);
  EXPECT_EQ(left, right);  // symmetric scene, symmetric grid

  // Nested shells: the gap between them is enclosed too, so it is B, like the inner ball.
  Mesh nested;
  addSphere(nested, glm::vec3(0.0f), 2.0f, 48, 24);
  addSphere(nested, glm::vec3(0.0f), 1.0f, 32, 16);
  CellComplex nx = buildCellComplex(nested, 16);
  checkDefinitions(nx, nested, false);
  EXPECT_EQ(nx.classOf(nx.grid.coords(uint32_t(nx.grid.linear({8, 8, 8})))), CellClass::Black);
  int gapBlack = 0;
  for (uint32_t i = 0; i < nx.grid.cellCount(); ++i) {
    float d = glm::length(nx.grid.cellBounds(nx.grid.coords(i)).center());
    if (d > 1.3f && d < 1.7f && nx.classes[i] == CellClass::Black) ++gapBlack;
    if (nx.classes[i] == CellClass::White) {
      EXPECT_GT(d, 1.8f) << "W cell inside the outer shell";
    }
  }
  EXPECT_GT(gapBlack, 0);
}

// A hollow ball: the inner sphere faces inwards, so the cavity is outside the solid, though G cells
// wall it in and the flood fill does not reach it. It must be W (a ray that starts or enters there
// is outside: as B, the relief search took the cavity's walls for the surface, as reflected rays
// did in the pocket between hand.off's fingers at N = 16), and the shell's material B.
TEST(CellComplex, ACavityOutsideAClosedMeshIsWhite) {
  Mesh m;
  addSphere(m, glm::vec3(0.0f), 2.0f, 48, 24);
  const size_t outer = m.triangles.size();
  addSphere(m, glm::vec3(0.0f), 1.0f, 32, 16);
  for (size_t t = outer; t < m.triangles.size(); ++t) std::swap(m.triangles[t].y, m.triangles[t].z);
  // Conservative radii of the tessellations (between r cos(half-angle) and r).
  const float cavity = 1.0f * std::cos(float(M_PI) / 16.0f), shellLo = 1.0f,
              shellHi = 2.0f * std::cos(float(M_PI) / 24.0f);
  for (int n : {8, 16}) {
    SCOPED_TRACE("N = " + std::to_string(n));
    CellComplex cx = buildCellComplex(m, n);
    checkDefinitions(cx, m, false);
    int cavityWhite = 0, shellBlack = 0;
    const float halfDiag = 0.5f * std::sqrt(3.0f) * cx.grid.cellSize;
    for (uint32_t i = 0; i < cx.grid.cellCount(); ++i) {
      const float d = glm::length(cx.grid.cellBounds(cx.grid.coords(i)).center());
      const CellClass k = cx.classes[i];
      if (d + halfDiag < cavity) {
        EXPECT_EQ(k, CellClass::White) << "cavity cell " << i;
        cavityWhite += k == CellClass::White;
      }
      if (d - halfDiag > shellLo && d + halfDiag < shellHi) {
        EXPECT_EQ(k, CellClass::Black) << "shell cell " << i;
        shellBlack += k == CellClass::Black;
      }
    }
    EXPECT_GT(cavityWhite, 0);
    EXPECT_GT(shellBlack, 0);
  }
}

TEST(CellComplex, IndependentOfThreadCount) {
  Mesh m;
  addSphere(m, glm::vec3(0.3f, -0.2f, 0.1f), 1.0f, 200, 100);  // several triangle chunks
  addBox(m, glm::vec3(-0.5f), glm::vec3(0.7f));
  CellComplex parallel = buildCellComplex(m, 24);
  CellComplex serial;
  tbb::task_arena one(1);
  one.execute([&] { serial = buildCellComplex(m, 24); });
  EXPECT_TRUE(sameComplex(parallel, serial));
}

TEST(CellComplex, GeometryCentroid) {
  // The plane z = y through a cubic grid: it crosses the cells (i, k, k) along their diagonal, so
  // the clipped part of those cells (away from the padded border) is centered in the cell.
  Mesh m;
  addQuad(m, {-1, -1, -1}, {1, -1, -1}, {1, 1, 1}, {-1, 1, 1});
  CellComplex cx = buildCellComplex(m, 4);
  int checked = 0;
  for (size_t g = 0; g < cx.greyCount(); ++g) {
    glm::ivec3 c = cx.greyCoords(g);
    bool interior = c.x > 0 && c.x < 3 && c.y > 0 && c.y < 3;  // the quad ends inside the border
    if (!interior || c.y != c.z) continue;
    glm::vec3 q = greyCellGeometryCentroid(cx, m, g);
    EXPECT_NEAR(glm::length(q - glm::vec3(0.5f)), 0.0f, 1e-4f) << "G cell " << g;
    ++checked;
  }
  EXPECT_EQ(checked, 4);

  // A small triangle alone in its cell: its own centroid, in cell-local coordinates.
  Mesh two;
  const glm::vec3 a(0.1f, 0.1f, 0.1f), b(0.2f, 0.1f, 0.15f), c(0.1f, 0.2f, 0.2f);
  two.positions = {a, b, c, {0.9f, 0.9f, 0.9f}, {1.0f, 0.95f, 0.9f}, {0.95f, 1.0f, 1.0f}};
  two.triangles = {{0, 1, 2}, {3, 4, 5}};
  CellComplex tx = buildCellComplex(two, 2);
  int32_t gi = tx.greyIndex[tx.grid.linear({0, 0, 0})];
  ASSERT_GE(gi, 0);
  ASSERT_EQ(tx.trianglesOf(size_t(gi)).size(), 1u);
  glm::vec3 expect = glm::vec3(tx.grid.toGrid((a + b + c) / 3.0f));
  EXPECT_NEAR(glm::length(greyCellGeometryCentroid(tx, two, size_t(gi)) - expect), 0.0f, 1e-5f);
}

// Build time at N = 64 on an icosphere of 1.3M triangles, and on CUBERELIEF_TIMING_MESH (a mesh
// file, Loop-subdivided until it has at least 1M triangles) when set. Opt-in (CUBERELIEF_TIMING=1):
// a timing on a shared machine is a report, not a gate; the bound only catches an
// order-of-magnitude regression.
TEST(CellComplex, TimingOnAMillionTriangles) {
  if (!std::getenv("CUBERELIEF_TIMING")) GTEST_SKIP() << "set CUBERELIEF_TIMING=1 to run";
  std::vector<std::pair<std::string, Mesh>> meshes;
  meshes.emplace_back("icosphere level 8", makeIcosphere(8));
  if (const char* path = std::getenv("CUBERELIEF_TIMING_MESH")) {
    Mesh m = loadMesh(path);
    while (m.faceCount() < 1000000) m = subdivideLoop(m, 1);
    meshes.emplace_back(path, std::move(m));
  }
  for (const auto& [name, m] : meshes) {
    auto t0 = std::chrono::steady_clock::now();
    CellComplex cx = buildCellComplex(m, 64);
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << name << ": " << m.faceCount() << " triangles, N = 64: " << cx.greyCount()
              << " G cells (" << cx.interiorGreyCount() << " IG), " << cx.count(CellClass::Black)
              << " B, " << cx.triangleIndices.size() << " cell-triangle pairs, " << s << " s on "
              << tbb::this_task_arena::max_concurrency() << " threads\n";
    EXPECT_LT(s, 5.0) << name;
  }
}

}  // namespace
}  // namespace cr
