// SPDX-License-Identifier: MIT
// A triangle mesh from a representation's maps (the paper's section 3.5.1: the maps are
// geometry images). For each distance layer (every stored crossing of every domain face) of a
// level (distance_lod.h), each texel holding a crossing gives a vertex: its center's projection
// line at the stored distance (texelSurfacePoint), in world coordinates, with the normal of that
// crossing and the color of its face (the first crossing's; all crossings of a face share it).
// Each 2 x 2 group of texels of one layer gives two triangles where all four hold that crossing
// and no jump separates them (continuousSurface, the same test the levels are built with); where
// exactly three do, those three give one triangle, which closes the staircase a patch's diagonal
// edge would leave. Of the quad's two diagonals, the one whose triangles' geometric normals agree
// best with the four stored normals is taken (it follows a ridge or a valley instead of cutting
// across it). Triangles are wound counter-clockwise seen from the side the stored normals face.
//
// Patches: the triangles of one distance layer. Where a sheet turns back along the lines (a
// contour: crossing m of a texel and crossing m + 1 of the same texel are the two sides of one
// fold, and the texels beyond hold neither), the fold lies between two texel lines and neither
// layer's quads cover it; it is up to 2 sqrt(2 R h) wide for a fold of radius R and texel pitch h,
// several texels on real meshes. On request (stitch_folds) such an edge, on the boundary of both
// layers' patches and not along the face's border, is stitched: a quad joins the two sheets'
// copies of the edge (fold quads), when both sheets' normals lean the same way across the edge
// (towards the open side for a convex contour, away for a concave one). It is off by default:
// on bunny00 it closes 10% of the cracks and lowers the original-to-reconstruction p99 from
// 1.4e-3 to 9.2e-4 of the diagonal, but some quads bridge two unrelated sheets, and points on the
// reconstruction's surface then lie farther from the original (p99 6.0e-5 to 1.6e-3), which is
// worse.
//
// Seams (border groups, on by default): the groups go on past the last texel centers to the face's
// border, as render --mode mesh draws them (gpu/mesh_raster.cpp, shaders/mesh_raster.vert), so that
// the patches of neighbouring faces (of one cell, or of the next cell) meet instead of each
// stopping at its last texel center, half a texel inside its face. A border corner takes its edge
// texel's crossing, normal and color for the tests above, and sits on the face's border at the
// distance the ray-cast search extrapolates there (storedFraction, distance_lod.h). Off, the mesh
// is the groups between texel centers alone (the GPU's setBorderGroups(false)). Where patches still
// fail to meet is measured as cracks (point_distance.h, measureCracks; results/reconstruction).
#pragma once
#include <cstdint>
#include <vector>

#include <cuberelief/lod/distance_lod.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/representation/representation.h>

namespace cr {

struct ReconstructedMesh {
  Mesh mesh;  // world positions, unit normals, linear RGB colors, CCW triangles; bounds set
  std::vector<uint32_t> triangle_layer;  // per triangle: its distance layer (patch)
  int level = 0;
  int size = 0;                   // texels per map side at this level
  float texel_world = 0.0f;       // one texel's pitch in world units: cell_size / size
  uint64_t quads = 0;             // 2 x 2 groups that gave two triangles
  uint64_t corner_triangles = 0;  // groups of three texels that gave one
  uint64_t jump_groups = 0;       // groups with three or four crossings refused for a jump
  uint64_t isolated_texels = 0;   // texels with a crossing but in no triangle (left out)
  uint64_t fold_quads = 0;        // quads stitched across contours between crossing layers
  double seconds = 0.0;           // wall time of the reconstruction (not of the levels)
};

// An edge used by one triangle only, a -> b as in that triangle (whose third vertex is
// `opposite`), of patch `layer`.
struct BoundaryEdge {
  uint32_t a, b, opposite, layer;
};
std::vector<BoundaryEdge> boundaryEdges(const Mesh& mesh,
                                        const std::vector<uint32_t>& triangle_layer);
// The key of an undirected edge.
uint64_t edgeKey(uint32_t a, uint32_t b);

struct ReconstructOptions {
  bool border_groups = true;  // groups out to each face's border (see above), as render --mode mesh
  bool stitch_folds =
      false;  // stitch the folds (see above; off by default, see results/reconstruction)
};

// The mesh of one level (levels from buildDistanceLevels(rep, ...)).
ReconstructedMesh reconstructMesh(const Representation& rep, const DistanceLevel& level,
                                  int levelIndex, const ReconstructOptions& options = {});
// The same, building the levels it needs (checkDistanceLevel first).
ReconstructedMesh reconstructMesh(const Representation& rep, int level,
                                  const ReconstructOptions& options = {});

}  // namespace cr
