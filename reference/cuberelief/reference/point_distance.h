// SPDX-License-Identifier: MIT
// Distances between surfaces, for the accuracy of the reconstruction (lod/reconstruct.h): from
// points to a triangle mesh by Embree's point queries (rtcPointQuery over a BVH of the triangles,
// the closest point on each candidate triangle computed here), points sampled on a mesh by area,
// the two directions' statistics as fractions of the original's bounding-box diagonal, and the
// cracks of a reconstruction.
#pragma once
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/lod/reconstruct.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/representation/representation.h>

namespace cr {

// The point of triangle (a, b, c) closest to p (by the regions of the triangle's Voronoi
// diagram: a vertex, an edge or the inside).
glm::vec3 closestPointOnTriangle(glm::vec3 p, glm::vec3 a, glm::vec3 b, glm::vec3 c);

inline constexpr uint32_t kNoPatch = 0xffffffffu;

// A BVH of a triangle set for closest-point queries. Thread-safe queries once built.
class PointDistance {
 public:
  // `patch` (optional, one per triangle) lets a query leave out the triangles of one patch.
  PointDistance(EmbreeDevice& device, const std::vector<glm::vec3>& positions,
                const std::vector<glm::uvec3>& triangles, std::vector<uint32_t> patch = {});
  ~PointDistance();
  PointDistance(const PointDistance&) = delete;
  PointDistance& operator=(const PointDistance&) = delete;

  // Distance from p to the nearest triangle whose patch is not `skip`, if one is within
  // `radius`; infinity otherwise (and when there are no triangles).
  float distance(glm::vec3 p, float radius = std::numeric_limits<float>::infinity(),
                 uint32_t skip = kNoPatch) const;
  // distance() of every point, in parallel.
  std::vector<float> distances(const std::vector<glm::vec3>& points) const;
  bool empty() const { return triangle_count_ == 0; }

 private:
  static bool query(RTCPointQueryFunctionArguments* args);
  const float* vertices_ = nullptr;    // Embree's copy of the positions (xyz per vertex)
  const uint32_t* indices_ = nullptr;  // and of the triangles
  size_t triangle_count_ = 0;
  std::vector<uint32_t> patch_;
  RTCScene scene_ = nullptr;
};

// `count` points on the mesh, each on a triangle picked with probability proportional to its
// area and uniform on it; the same seed gives the same points.
std::vector<glm::vec3> samplePointsOnMesh(const Mesh& mesh, size_t count, uint64_t seed);

// Statistics of a set of distances, each divided by `scale` (the bounding-box diagonal).
struct DistanceStats {
  size_t points = 0;
  double mean = 0.0, p99 = 0.0, max = 0.0;  // p99 nearest-rank; all infinite when nothing to reach
};
DistanceStats distanceStats(std::vector<float> distances, double scale);
nlohmann::json distanceStatsJson(const DistanceStats& s);

// The reconstruction against the original, both ways, as fractions of the original's diagonal:
// every reconstruction vertex to the original mesh, and `samples` points of the original
// (samplePointsOnMesh with `seed`) to the reconstruction. The symmetric Hausdorff distance is
// the larger max.
struct SurfaceDistance {
  DistanceStats to_original;  // reconstruction vertices -> original
  // Points sampled on the reconstruction's triangles (as many, same seed) -> original: what the
  // vertices miss, triangles that bridge the wrong places (a bad jump test or fold stitch).
  DistanceStats surface_to_original;
  DistanceStats from_original;  // original samples -> reconstruction
  double seconds = 0.0;
};
inline constexpr size_t kDefaultDistanceSamples = 200000;
inline constexpr uint64_t kDefaultDistanceSeed = 1;
// `original_bvh` is the original's PointDistance (built once for several reconstructions).
SurfaceDistance measureSurfaceDistance(EmbreeDevice& device, const Mesh& original,
                                       const PointDistance& original_bvh,
                                       const Mesh& reconstruction,
                                       size_t samples = kDefaultDistanceSamples,
                                       uint64_t seed = kDefaultDistanceSeed);

// Cracks of a reconstruction: boundary edges (used by one triangle) whose farthest point (an end
// or the midpoint) is more than one texel (rec.texel_world) from every triangle of another patch.
// Sizes are that distance in texels of the level.
struct CrackStats {
  uint64_t boundary_edges = 0;
  uint64_t cracks = 0;
  double max_texels = 0.0;         // largest gap of any boundary edge (0 when none)
  double p99_texels = 0.0;         // nearest-rank, over the boundary edges
  double mean_crack_texels = 0.0;  // over the cracks (0 when none)
};
// Gaps are searched up to kCrackSearchTexels texels; a boundary edge with nothing within that is
// reported at that size (an open boundary, not a seam).
inline constexpr float kCrackSearchTexels = 64.0f;
CrackStats measureCracks(EmbreeDevice& device, const ReconstructedMesh& rec);
nlohmann::json crackStatsJson(const CrackStats& s);

// The report hook: every level of `rep` reconstructed and measured against the original mesh
// (the one rep was built from), as {"levels": [{"level", "size", "vertices", "faces", "cracks",
// "boundary_edges", "max_crack_texels", "to_original", "from_original", "seconds",
// "measure_seconds"}, ...], "bbox_diagonal", "samples", "seed"}. `progress` (optional) gets a line
// per level.
nlohmann::json reconstructionJson(EmbreeDevice& device, const Representation& rep,
                                  const Mesh& original, size_t samples = kDefaultDistanceSamples,
                                  uint64_t seed = kDefaultDistanceSeed, bool progress = false);
// One level's block of reconstructionJson.
nlohmann::json reconstructionLevelJson(const ReconstructedMesh& rec, const CrackStats& cracks,
                                       const std::optional<SurfaceDistance>& distance);

}  // namespace cr
