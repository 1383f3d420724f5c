// SPDX-License-Identifier: MIT
// A mesh file read and checked, before loadMesh (mesh.h) makes it a Mesh: the file's vertices and
// its polygons by their corner indices.
//
// PLY (ASCII and both binary byte orders), OFF (text and binary) and OBJ are read directly, one
// reader per format (src/mesh/read_ply.cpp, read_off.cpp, read_obj.cpp); text PLY and OFF, the
// formats large meshes come in, in parallel over the file's records. Every number is parsed and
// checked once, with the record's line in any error. STL goes through OpenMesh's reader
// (src/mesh/read_stl.cpp), after a scan of the file that checks what that reader trusts blindly
// (it merges corners by position, where a NaN corner vanishes with its faces); the vertices
// OpenMesh copies for non-manifold faces are mapped back to the file's.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/mesh/mesh.h>

namespace cr {

struct PolygonSoup {
  std::vector<glm::vec3>
      positions;                   // every vertex the file holds, finite and within kMaxCoordinate
  std::vector<glm::vec3> normals;  // one per position where the file has vertex normals, else none
  std::vector<glm::vec3> colors;   // one per position in [0,1] where the file has colors, else none
  // Polygon k has the corners corners[starts[k]] .. corners[starts[k + 1] - 1]: at least three,
  // each a valid and distinct index into positions. A polygon that is not (too few corners, an
  // index out of range or repeated) is refused and counted in report.dropped_invalid.
  std::vector<uint32_t> starts{0};
  std::vector<uint32_t> corners;
  // path, format, header counts, truncated_faces, loaded_vertices, loaded_polygons (= the
  // polygons here), dropped_invalid (or dropped_degenerate for STL), duplicated_vertices,
  // clamped_colors, file_normals, file_colors.
  LoadReport report;

  size_t polygonCount() const { return starts.size() - 1; }
};

// Throws cr::Error(ExitCode::BadInput) naming the file and the cause (mesh.h's loadMesh lists
// them).
PolygonSoup readMeshFile(const std::string& path);

}  // namespace cr
