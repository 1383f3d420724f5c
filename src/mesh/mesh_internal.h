// SPDX-License-Identifier: MIT
// What the Mesh's own files share (mesh.cpp, mesh_orient.cpp, subdivide.cpp): the steps that
// work on vertices already welded by position (weld[i]: the first vertex at i's position, as
// weldByPosition gives). Private to src/mesh/.
#pragma once
#include <cstdint>
#include <vector>

#include <cuberelief/mesh/mesh.h>

namespace cr::meshdetail {

// Angle-weighted vertex normals from the triangles, one per position, summed over welded
// vertices (mesh.cpp).
void angleWeightedNormals(Mesh& mesh, const std::vector<uint32_t>& weld);

// How the triangles share their edges between welded vertices (mesh_orient.cpp).
EdgeCounts edgeCounts(const Mesh& mesh, const std::vector<uint32_t>& weld);

// Re-winds triangles so that every manifold edge is used once in each direction; returns how
// many were re-wound (mesh_orient.cpp).
int64_t orientConsistently(Mesh& mesh, const std::vector<uint32_t>& weld);

}  // namespace cr::meshdetail
