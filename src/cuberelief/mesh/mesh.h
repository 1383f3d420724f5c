// SPDX-License-Identifier: MIT
// The validated triangle mesh every other part of the project reads.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/util/bounds.h>

namespace cr {

// What loading found and what it dropped. Nothing is dropped silently: every count here is
// printed by the tools (see formatLoadReport).
struct LoadReport {
  std::string path;
  std::string format;            // "off", "ply", "obj", "stl"
  int64_t header_vertices = -1;  // what the file says, -1 where the format has no count
  int64_t header_faces = -1;
  int64_t loaded_vertices = 0;        // what the reader read
  int64_t loaded_polygons = 0;        // polygons read before triangulation
  int64_t vertices = 0;               // vertices kept in the Mesh (referenced by a triangle)
  int64_t triangles = 0;              // triangles kept in the Mesh
  int64_t truncated_faces = 0;        // faces the header counts that the file does not hold whole
  int64_t dropped_invalid = 0;        // faces the reader refused (invalid index, ...)
  int64_t dropped_degenerate = 0;     // triangles with zero area or a repeated vertex
  int64_t dropped_duplicate = 0;      // triangles that repeat another one (same three points)
  int64_t duplicated_vertices = 0;    // vertices OpenMesh's reader (OBJ, STL, binary OFF)
                                      // duplicated for non-manifold faces
  int64_t unreferenced_vertices = 0;  // file vertices no kept triangle uses (left out of the Mesh)
  int64_t boundary_edges = 0;         // edges used by one triangle only (open mesh)
  int64_t inconsistent_edges = 0;     // edges used twice in the same direction (after re-winding)
  int64_t rewound_triangles = 0;      // triangles whose winding loadMesh reversed to agree with
                                      // their neighbours (closed pieces outward)
  int64_t nonmanifold_edges = 0;      // edges used by more than two triangles
  int64_t clamped_colors = 0;         // vertex colors outside [0,1] (or 0..255) clamped into it
  bool file_normals = false;          // vertex normals came from the file
  bool file_colors = false;           // vertex colors came from the file
  double read_seconds = 0.0;          // reading and checking the file
  double mesh_seconds = 0.0;  // triangles, drops, normals and edge counts from what was read
};

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;     // unit vertex normals, one per position (always filled)
  std::vector<glm::vec3> colors;      // linear RGB in [0,1], one per position (white if none)
  std::vector<glm::uvec3> triangles;  // counter-clockwise seen from outside
  Bounds3 bounds;
  LoadReport report;

  size_t faceCount() const { return triangles.size(); }
  // Bytes of the vertex positions and indices, the figure the representation is compared to.
  size_t geometryBytes() const {
    return positions.size() * sizeof(glm::vec3) + triangles.size() * sizeof(glm::uvec3);
  }
};

// Reads PLY, OFF, OBJ or STL (by extension), triangulates, validates, makes the windings
// consistent where neighbouring triangles disagree (LoadReport::rewound_triangles) and fills
// normals and colors (mesh_read.h reads the file, in parallel for text OFF and PLY). Throws
// cr::Error(ExitCode::BadInput) naming the file and the cause for: a missing or unreadable file, an
// unknown format, a header count the file cannot back, no faces, a NaN/Inf or |coordinate| >
// kMaxCoordinate, and no non-degenerate face. Vertices the reader duplicated for non-manifold faces
// are mapped back to the file's vertex at that position; vertices no triangle uses are left out.
// Safe to call from several threads (OpenMesh's readers keep state, so the calls into them are
// serialized).
Mesh loadMesh(const std::string& path);

// Writes PLY, OFF, OBJ or STL (by extension) with OpenMesh, with normals (and colors where the
// format has them). Throws cr::Error(ExitCode::OutputError) on failure.
// PLY is binary with normals and 8-bit colors; OFF text with both; OBJ text with normals
// (OpenMesh's OBJ writer has no vertex colors); STL binary, geometry only. Colors are written
// only when some vertex is not white. The file appears whole or not at all (temporary file
// next to it, then rename).
void saveMesh(const Mesh& mesh, const std::string& path);

// True when the extension (any case) names a format loadMesh and saveMesh handle.
bool hasMeshExtension(const std::string& path);

// Loop subdivision (OpenMesh's LoopT), `levels` times; each level multiplies faces by 4.
// Vertices are welded by exact position first so the result is smooth across split vertices.
// Colors are Loop-subdivided like positions (same masks, so they stay in [0,1]).
Mesh subdivideLoop(const Mesh& mesh, int levels);

// Recomputes bounds, and angle-weighted vertex normals from the triangles.
void computeBounds(Mesh& mesh);
void computeAngleWeightedNormals(Mesh& mesh);

// For each vertex, the first vertex with exactly the same position (-0 and +0 are the same).
std::vector<uint32_t> weldByPosition(const std::vector<glm::vec3>& positions);

// How the triangles share their edges, on vertices welded by position (so split vertices, as at
// a box's corners, do not open the mesh). All zero for a closed, consistently oriented manifold.
struct EdgeCounts {
  int64_t boundary = 0;      // used by one triangle
  int64_t inconsistent = 0;  // used by two triangles in the same direction
  int64_t nonmanifold = 0;   // used by more than two triangles
};
EdgeCounts countEdges(const Mesh& mesh);

// Signed volume (divergence theorem, in double); positive for a closed mesh whose triangles are
// counter-clockwise seen from outside.
double signedVolume(const Mesh& mesh);

// Human summary of a LoadReport: one line of counts, then one "  warning: ..." line for each
// kind of drop and for an open or inconsistently oriented mesh.
std::string formatLoadReport(const LoadReport& r);

// Embree drops vertices beyond ~1.844e18 silently (src/DESIGN.md 4.4); we refuse 1e18.
inline constexpr float kMaxCoordinate = 1e18f;

}  // namespace cr
