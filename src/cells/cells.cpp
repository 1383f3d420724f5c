// SPDX-License-Identifier: MIT
#include <cuberelief/cells/cells.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cuberelief/util/error.h>

namespace cr {

Grid Grid::aroundBounds(const Bounds3& bounds, int n) {
  Grid g;
  g.n = n;
  if (bounds.empty()) {
    g.lo = glm::vec3(-0.5f);
    g.cellSize = 1.0f / float(n);
    return g;
  }
  glm::vec3 extent = bounds.extent();
  float side = std::max({extent.x, extent.y, extent.z});
  if (!(side > 0.0f)) side = 1.0f;
  side *= 1.0f + 2.0f * kCubePadding;
  g.cellSize = side / float(n);
  g.lo = bounds.center() - glm::vec3(0.5f * side);
  return g;
}

Bounds3 Grid::cellBounds(glm::ivec3 c) const {
  Bounds3 b;
  b.lo = cellLo(c);
  b.hi = cellLo(c + glm::ivec3(1));
  return b;
}

Bounds3 Grid::cubeBounds() const {
  Bounds3 b;
  b.lo = lo;
  b.hi = lo + glm::vec3(cellSize * float(n));
  return b;
}

size_t CellComplex::count(CellClass c) const {
  return size_t(std::count(classes.begin(), classes.end(), c));
}

size_t CellComplex::interiorGreyCount() const {
  return size_t(std::count(externalFaces.begin(), externalFaces.end(), uint8_t(0)));
}

bool triangleOverlapsBox(const glm::dvec3& boxCenter, const glm::dvec3& h, const glm::dvec3& a0,
                         const glm::dvec3& a1, const glm::dvec3& a2) {
  using glm::dvec3;
  const dvec3 v[3] = {a0 - boxCenter, a1 - boxCenter, a2 - boxCenter};

  // The box's face normals: the triangle's bounding box against the box.
  for (int i = 0; i < 3; ++i) {
    double lo = std::min({v[0][i], v[1][i], v[2][i]});
    double hi = std::max({v[0][i], v[1][i], v[2][i]});
    if (lo > h[i] || hi < -h[i]) return false;
  }

  const dvec3 e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};

  // The triangle's plane. A degenerate triangle has n = 0 and passes; the edge axes decide then.
  dvec3 n = glm::cross(e[0], e[1]);
  double radius = h.x * std::abs(n.x) + h.y * std::abs(n.y) + h.z * std::abs(n.z);
  if (std::abs(glm::dot(n, v[0])) > radius) return false;

  // The nine cross products of a box edge direction with a triangle edge. An edge parallel to a
  // box axis gives the zero axis, which separates nothing (0 > 0 is false).
  for (const dvec3& ed : e) {
    const dvec3 axes[3] = {{0.0, -ed.z, ed.y}, {ed.z, 0.0, -ed.x}, {-ed.y, ed.x, 0.0}};
    for (const dvec3& a : axes) {
      double p0 = glm::dot(a, v[0]), p1 = glm::dot(a, v[1]), p2 = glm::dot(a, v[2]);
      double r = h.x * std::abs(a.x) + h.y * std::abs(a.y) + h.z * std::abs(a.z);
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  }
  return true;
}

namespace {

struct CellTriangle {
  uint32_t cell;
  uint32_t triangle;
};

// Triangles per task. Fixed (not left to TBB's partitioner) so the per-chunk outputs, concatenated
// in chunk order, come out in triangle order whatever the number of threads.
constexpr size_t kTrianglesPerChunk = 8192;

// Emits every cell that triangle t overlaps. A cell c is the closed box [c, c+1] in grid
// coordinates, so the candidates along an axis are ceil(lo) - 1 .. floor(hi): a triangle whose
// bounding box starts exactly on a cell boundary also touches the cell below it. That is the rule
// for a triangle lying on a face shared by two cells: both get it. A point on the shared face
// belongs to both closed cells, and which of the two a tracer's sample there is looked up in
// depends on the rounding of floor((p - lo) / cellSize), so both cells' maps must hold that
// surface. (Either cell alone would classify consistently; it is the lookup that needs both.)
void overlappedCells(const Grid& grid, const glm::dvec3 v[3], uint32_t t,
                     std::vector<CellTriangle>& out) {
  glm::dvec3 lo = glm::min(v[0], glm::min(v[1], v[2]));
  glm::dvec3 hi = glm::max(v[0], glm::max(v[1], v[2]));
  glm::ivec3 first, last;
  for (int i = 0; i < 3; ++i) {
    first[i] = std::clamp(int(std::ceil(lo[i])) - 1, 0, grid.n - 1);
    last[i] = std::clamp(int(std::floor(hi[i])), 0, grid.n - 1);
  }
  if (first == last) {  // the bounding box lies in one cell, so the triangle does
    out.push_back({grid.linear(first), t});
    return;
  }
  const glm::dvec3 half(0.5);
  for (int z = first.z; z <= last.z; ++z)
    for (int y = first.y; y <= last.y; ++y)
      for (int x = first.x; x <= last.x; ++x) {
        glm::dvec3 center = glm::dvec3(x, y, z) + half;
        if (triangleOverlapsBox(center, half, v[0], v[1], v[2]))
          out.push_back({grid.linear({x, y, z}), t});
      }
}

Bounds3 usedVertexBounds(const Mesh& mesh) {
  Bounds3 b;
  for (const glm::uvec3& tri : mesh.triangles)
    for (int k = 0; k < 3; ++k) b.extend(mesh.positions[tri[k]]);
  return b;
}

// 6-connected flood fill of the non-G cells reachable from outside the grid (everything outside
// counts as W, so every non-G boundary cell is a seed); what it does not reach is B.
void classifyWhiteAndBlack(const Grid& grid, std::vector<CellClass>& classes) {
  std::vector<uint8_t> reached(classes.size(), 0);
  std::vector<uint32_t> stack;
  auto push = [&](glm::ivec3 c) {
    uint32_t i = grid.linear(c);
    if (classes[i] != CellClass::Grey && !reached[i]) {
      reached[i] = 1;
      stack.push_back(i);
    }
  };
  const int n = grid.n;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        if (x == 0 || y == 0 || z == 0 || x == n - 1 || y == n - 1 || z == n - 1) push({x, y, z});
  while (!stack.empty()) {
    glm::ivec3 c = grid.coords(stack.back());
    stack.pop_back();
    for (const glm::ivec3& d : kFaceNeighbor)
      if (grid.contains(c + d)) push(c + d);
  }
  for (size_t i = 0; i < classes.size(); ++i)
    if (classes[i] != CellClass::Grey)
      classes[i] = reached[i] ? CellClass::White : CellClass::Black;
}

// The nearest crossing of the axis ray from the grid point o (direction +-e_axis) with the
// triangles of the G cells it passes, by walking the cells along the axis: +1 when it is a front
// face (o is outside there), -1 a back face (inside), 0 when the ray leaves the grid without one.
int axisRayFacing(const CellComplex& cx, const std::vector<glm::dvec3>& gridPos, const Mesh& mesh,
                  glm::dvec3 o, int axis, int sign) {
  const Grid& grid = cx.grid;
  glm::ivec3 c = glm::ivec3(glm::floor(o));
  glm::dvec3 d(0.0);
  d[axis] = double(sign);
  for (; grid.contains(c); c[axis] += sign) {
    const int32_t g = cx.greyIndex[grid.linear(c)];
    if (g < 0) continue;
    // Hits beyond this cell's span are found again, nearer ones first, in the cells ahead.
    const double t0 = sign > 0 ? double(c[axis]) - o[axis] : o[axis] - double(c[axis] + 1);
    const double t1 = t0 + 1.0;
    double best = t1;
    int facing = 0;
    for (uint32_t t : cx.trianglesOf(size_t(g))) {
      const glm::uvec3& tri = mesh.triangles[t];
      const glm::dvec3 v0 = gridPos[tri.x], e1 = gridPos[tri.y] - v0, e2 = gridPos[tri.z] - v0;
      // Moller-Trumbore.
      const glm::dvec3 pv = glm::cross(d, e2);
      const double det = glm::dot(e1, pv);
      if (det == 0.0) continue;
      const glm::dvec3 tv = o - v0;
      const double u = glm::dot(tv, pv) / det;
      if (u < 0.0 || u > 1.0) continue;
      const glm::dvec3 qv = glm::cross(tv, e1);
      const double v = glm::dot(d, qv) / det;
      if (v < 0.0 || u + v > 1.0) continue;
      const double th = glm::dot(e2, qv) / det;
      if (th < std::max(t0, 0.0) || th > best) continue;
      best = th;
      facing = glm::dot(glm::cross(e1, e2), d) < 0.0 ? 1 : -1;
    }
    if (facing != 0) return facing;
  }
  return 0;
}

// The flood fill calls B every non-G cell it does not reach, but on a closed mesh a pocket of
// outside space can be walled in by G cells (between a hand's fingers at N = 16: reflected rays
// that entered it hit the pocket's walls, 3-5% of the diagonal from any triangle). Each component
// of B cells is tested by the 6 axis rays from one cell's center: it is W where most of them meet
// a front face first or leave the grid (the mesh's orientation, src/DESIGN.md 3.3). Only on a
// closed, consistently oriented mesh; elsewhere the fill's answer stands.
void whitenOutsidePockets(CellComplex& cx, const std::vector<glm::dvec3>& gridPos,
                          const Mesh& mesh) {
  if (mesh.report.boundary_edges != 0 || mesh.report.inconsistent_edges != 0) return;
  const Grid& grid = cx.grid;
  std::vector<uint8_t> seen(cx.classes.size(), 0);
  std::vector<uint32_t> component, stack;
  for (uint32_t i = 0; i < cx.classes.size(); ++i) {
    if (cx.classes[i] != CellClass::Black || seen[i]) continue;
    component.clear();
    stack.assign(1, i);
    seen[i] = 1;
    while (!stack.empty()) {
      const uint32_t k = stack.back();
      stack.pop_back();
      component.push_back(k);
      const glm::ivec3 c = grid.coords(k);
      for (const glm::ivec3& d : kFaceNeighbor) {
        if (!grid.contains(c + d)) continue;
        const uint32_t j = grid.linear(c + d);
        if (cx.classes[j] == CellClass::Black && !seen[j]) {
          seen[j] = 1;
          stack.push_back(j);
        }
      }
    }
    const glm::dvec3 o = glm::dvec3(grid.coords(i)) + glm::dvec3(0.5);
    int outside = 0;
    for (int axis = 0; axis < 3; ++axis)
      for (int sign = -1; sign <= 1; sign += 2)
        outside += axisRayFacing(cx, gridPos, mesh, o, axis, sign) >= 0 ? 1 : 0;
    if (outside > 3)
      for (uint32_t k : component) cx.classes[k] = CellClass::White;
  }
}

}  // namespace

CellComplex buildCellComplex(const Mesh& mesh, int n) {
  if (n < 1 || n > kMaxGridSize)
    throw Error(ExitCode::Usage, "Grid size " + std::to_string(n) + " is outside [1, " +
                                     std::to_string(kMaxGridSize) + "].");
  CellComplex cx;
  cx.grid = Grid::aroundBounds(usedVertexBounds(mesh), n);
  const Grid& grid = cx.grid;

  std::vector<glm::dvec3> gridPos(mesh.positions.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, gridPos.size(), 1 << 14),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t i = r.begin(); i < r.end(); ++i)
                        gridPos[i] = grid.toGrid(mesh.positions[i]);
                    });

  const size_t triCount = mesh.triangles.size();
  const size_t chunkCount = (triCount + kTrianglesPerChunk - 1) / kTrianglesPerChunk;
  std::vector<std::vector<CellTriangle>> chunks(chunkCount);
  tbb::parallel_for(size_t(0), chunkCount, [&](size_t c) {
    std::vector<CellTriangle>& out = chunks[c];
    out.reserve(2 * kTrianglesPerChunk);
    size_t end = std::min(triCount, (c + 1) * kTrianglesPerChunk);
    for (size_t t = c * kTrianglesPerChunk; t < end; ++t) {
      const glm::uvec3& tri = mesh.triangles[t];
      const glm::dvec3 v[3] = {gridPos[tri.x], gridPos[tri.y], gridPos[tri.z]};
      overlappedCells(grid, v, uint32_t(t), out);
    }
  });

  // Counting sort by cell; scattering the chunks in order keeps each list in triangle order.
  std::vector<uint32_t> perCell(grid.cellCount(), 0);
  for (const auto& chunk : chunks)
    for (const CellTriangle& ct : chunk) ++perCell[ct.cell];

  cx.classes.assign(grid.cellCount(), CellClass::Black);
  cx.greyIndex.assign(grid.cellCount(), -1);
  cx.triangleOffsets.push_back(0);
  for (uint32_t i = 0; i < perCell.size(); ++i) {
    if (perCell[i] == 0) continue;
    cx.classes[i] = CellClass::Grey;
    cx.greyIndex[i] = int32_t(cx.greyCells.size());
    cx.greyCells.push_back(i);
    cx.triangleOffsets.push_back(cx.triangleOffsets.back() + perCell[i]);
  }
  cx.triangleIndices.resize(cx.triangleOffsets.back());
  {
    std::vector<uint32_t> cursor(cx.triangleOffsets.begin(), cx.triangleOffsets.end() - 1);
    for (const auto& chunk : chunks)
      for (const CellTriangle& ct : chunk)
        cx.triangleIndices[cursor[size_t(cx.greyIndex[ct.cell])]++] = ct.triangle;
  }
  chunks.clear();

  classifyWhiteAndBlack(grid, cx.classes);
  whitenOutsidePockets(cx, gridPos, mesh);

  cx.externalFaces.resize(cx.greyCells.size());
  for (size_t g = 0; g < cx.greyCells.size(); ++g) {
    glm::ivec3 c = grid.coords(cx.greyCells[g]);
    uint8_t mask = 0;
    for (int f = 0; f < 6; ++f)
      if (cx.classOf(c + kFaceNeighbor[f]) == CellClass::White) mask |= uint8_t(1u << f);
    cx.externalFaces[g] = mask;
  }
  return cx;
}

namespace {

// Sutherland-Hodgman clip of a convex polygon to the half-space sign * (p[axis] - bound) <= 0.
// A triangle clipped by six planes has at most 9 vertices.
struct Polygon {
  std::array<glm::dvec3, 12> v;
  int count = 0;
};

Polygon clipToHalfSpace(const Polygon& in, int axis, double bound, double sign) {
  Polygon out;
  for (int i = 0; i < in.count; ++i) {
    const glm::dvec3& a = in.v[size_t(i)];
    const glm::dvec3& b = in.v[size_t((i + 1) % in.count)];
    double da = sign * (a[axis] - bound), db = sign * (b[axis] - bound);
    if (da <= 0.0) out.v[size_t(out.count++)] = a;
    if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0))
      out.v[size_t(out.count++)] = a + (b - a) * (da / (da - db));
  }
  return out;
}

}  // namespace

glm::vec3 greyCellGeometryCentroid(const CellComplex& cells, const Mesh& mesh, size_t g) {
  // In cell-local coordinates (grid coordinates minus the cell's corner), so the cell is [0,1]^3.
  const glm::dvec3 corner(cells.greyCoords(g));
  glm::dvec3 weighted(0.0);
  double area = 0.0;
  for (uint32_t t : cells.trianglesOf(g)) {
    const glm::uvec3& tri = mesh.triangles[t];
    Polygon poly;
    poly.count = 3;
    for (int k = 0; k < 3; ++k)
      poly.v[size_t(k)] = cells.grid.toGrid(mesh.positions[tri[k]]) - corner;
    for (int axis = 0; axis < 3 && poly.count > 0; ++axis) {
      poly = clipToHalfSpace(poly, axis, 0.0, -1.0);
      if (poly.count > 0) poly = clipToHalfSpace(poly, axis, 1.0, 1.0);
    }
    for (int k = 1; k + 1 < poly.count; ++k) {  // fan of the convex clipped polygon
      const glm::dvec3& a = poly.v[0];
      const glm::dvec3& b = poly.v[size_t(k)];
      const glm::dvec3& c = poly.v[size_t(k + 1)];
      double w = 0.5 * glm::length(glm::cross(b - a, c - a));
      weighted += w * (a + b + c) / 3.0;
      area += w;
    }
  }
  if (!(area > 0.0)) return glm::vec3(0.5f);
  return glm::vec3(glm::clamp(weighted / area, glm::dvec3(0.0), glm::dvec3(1.0)));
}

}  // namespace cr
