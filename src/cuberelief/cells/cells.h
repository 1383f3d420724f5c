// SPDX-License-Identifier: MIT
// The cubic cell complex of the paper (section 3.1, 3.3.1): an N x N x N grid over the mesh's
// bounding cube, its W/G/B classification, each G cell's triangle list and external faces.
// Face numbering, cell-local coordinates and (u,v) follow shaders/projection.glsl.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/util/bounds.h>

namespace cr {

// The bounding cube's side is the mesh's largest extent grown by this fraction on each side, and
// it is centered on the bounding box. Without it the surface's extreme points lie exactly on the
// grid's boundary planes, where the world-to-grid rounding decides whether they fall inside the
// grid or on a cell index of N; with it every triangle is strictly inside the cube, and the grid's
// boundary faces are never touched by the surface. 1e-3 is far above float rounding and below
// half a cell up to N = 500.
inline constexpr float kCubePadding = 1e-3f;

struct Grid {
  glm::vec3 lo{0.0f};     // minimum corner of the cube
  float cellSize = 1.0f;  // world length of a cell edge; the cube's side is n * cellSize
  int n = 1;              // cells per side

  // The padded bounding cube of `bounds` (see kCubePadding). A box of zero extent (one point) gets
  // a cube of side 1.
  static Grid aroundBounds(const Bounds3& bounds, int n);

  size_t cellCount() const { return size_t(n) * size_t(n) * size_t(n); }
  // Linear index of cell (i,j,k): i + n * (j + n * k), x fastest.
  uint32_t linear(glm::ivec3 c) const { return uint32_t(c.x + n * (c.y + n * c.z)); }
  glm::ivec3 coords(uint32_t index) const {
    return {int(index % uint32_t(n)), int(index / uint32_t(n) % uint32_t(n)),
            int(index / (uint32_t(n) * uint32_t(n)))};
  }
  bool contains(glm::ivec3 c) const {
    return c.x >= 0 && c.y >= 0 && c.z >= 0 && c.x < n && c.y < n && c.z < n;
  }
  glm::vec3 cellLo(glm::ivec3 c) const { return lo + cellSize * glm::vec3(c); }
  Bounds3 cellBounds(glm::ivec3 c) const;
  Bounds3 cubeBounds() const;
  // Grid coordinates: world / cellSize relative to lo, so cell c is the box [c, c+1]. In double, so
  // the overlap test sees the float vertices without a second rounding.
  glm::dvec3 toGrid(glm::vec3 world) const {
    return (glm::dvec3(world) - glm::dvec3(lo)) / double(cellSize);
  }
};

enum class CellClass : uint8_t {
  White = 0,  // W: not crossed by the surface and reachable from outside the grid through W cells
  Grey = 1,   // G: overlapped by at least one triangle
  Black = 2,  // B: neither (enclosed by G cells), and inside the mesh where it is closed
};

// Face f of cell c is shared with the cell c + kFaceNeighbor[f].
inline constexpr glm::ivec3 kFaceNeighbor[6] = {{-1, 0, 0}, {1, 0, 0},  {0, -1, 0},
                                                {0, 1, 0},  {0, 0, -1}, {0, 0, 1}};

struct CellComplex {
  Grid grid;
  std::vector<CellClass> classes;  // per cell, by Grid::linear
  std::vector<int32_t> greyIndex;  // per cell: its index among the G cells, or -1

  // The G cells, in ascending linear index; everything below is indexed by this "G index".
  std::vector<uint32_t> greyCells;
  // CSR triangle lists: G cell g holds triangleIndices[triangleOffsets[g] .. triangleOffsets[g+1]),
  // ascending triangle index.
  std::vector<uint32_t> triangleOffsets;
  std::vector<uint32_t> triangleIndices;
  // Bit f set: face f is external (shared with a W cell or on the grid's boundary).
  std::vector<uint8_t> externalFaces;

  size_t greyCount() const { return greyCells.size(); }
  std::span<const uint32_t> trianglesOf(size_t g) const {
    return {triangleIndices.data() + triangleOffsets[g],
            triangleIndices.data() + triangleOffsets[g + 1]};
  }
  glm::ivec3 greyCoords(size_t g) const { return grid.coords(greyCells[g]); }
  CellClass classOf(glm::ivec3 c) const {
    return grid.contains(c) ? classes[grid.linear(c)] : CellClass::White;
  }
  size_t count(CellClass c) const;
  // G cells with no external face (the paper's IG cells, case 6).
  size_t interiorGreyCount() const;
};

// Builds the complex over the padded bounding cube of the vertices the triangles use: G cells by
// exact triangle-box overlap, then W by a 6-connected flood fill from outside the grid through
// non-G cells, B the rest, except that a component of B cells outside a closed mesh (by the
// orientation of the triangles its axis rays meet first) is W too, then the external faces. A
// triangle on a face shared by two cells belongs to both (see overlappedCells in cells.cpp for
// why). Deterministic: the output does not depend on the number of threads. Throws cr::Error(Usage)
// for n outside [1, kMaxGridSize].
CellComplex buildCellComplex(const Mesh& mesh, int n);
// Building takes about 10 bytes per cell besides the triangle lists (N = 512: 1.3 GiB).
inline constexpr int kMaxGridSize = 1024;

// Separating-axis test (Akenine-Moller 2001: the box's 3 normals, the triangle's normal and the 9
// edge cross products) of a triangle against a closed axis-aligned box, in double so that float
// input is tested without rounding that matters: true when they share at least one point, so a
// triangle touching the box (on a face, an edge or a corner) overlaps it. Degenerate triangles
// (segments, points) are handled.
bool triangleOverlapsBox(const glm::dvec3& boxCenter, const glm::dvec3& boxHalfSize,
                         const glm::dvec3& v0, const glm::dvec3& v1, const glm::dvec3& v2);

// The area-weighted centroid of the part of the cell's triangles inside the cell (each triangle
// clipped to the cell), cell-local; the cell center when that part has no area.
glm::vec3 greyCellGeometryCentroid(const CellComplex& cells, const Mesh& mesh, size_t g);

}  // namespace cr
