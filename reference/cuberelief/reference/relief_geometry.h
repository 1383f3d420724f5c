// SPDX-License-Identifier: MIT
// A relief model inside a host ray tracer's Embree scene: an RTC_GEOMETRY_TYPE_USER geometry
// whose primitives are the occupied parts of the G cells (each G cell's skip-table sub-cells cut
// into kReliefRegionsPerSide^3 regions (2 x 2 x 2); a region that holds surface is a primitive, its
// bounds the box of those sub-cells), so Embree's BVH walks between them and culls the rays that
// pass only through empty space, in W, B and G cells alike; the intersect callback runs the CPU
// relief search (shaders/relief_skip.glsl, as ReliefCpuBackend) over the part of the ray's [tnear,
// tfar] that crosses the primitive's box.
//
//   ReliefGeometry relief(rep);                          // tables built once, maps shared
//   unsigned id = relief.attach(device, scene);          // in any number of scenes
//   ... rtcIntersect1/4/8/16/1M (scene, ...)              // hits: t, Ng, primID = the G cell,
//                                                        // geomID, instID; occluded: tfar = -inf
//   ReliefSurfacePoint s = relief.surfaceAt(primID, p, d);  // stored normal and color at the hit
//
// In the hit, Ng is the stored (shading) normal, unit length, in the geometry's object space:
// under an instance, transform it by the inverse transpose of the instance's transform, as for
// Embree's own geometries. Rays may have any direction length (an instance's transform scales
// them): the search runs on the unit direction and its t is mapped back.
//
// Each primitive's search takes the points the search of the whole grid takes (so that it returns
// the CPU backend's hits): it walks back over the G cells before its own to where the ray's
// linear steps started, starts at the last of them before its box with the point test there (the
// state the whole-grid search carries), and ends at the first past it. Where the ray's origin lies
// in the box, or the ray left the surface just before it (within kReliefStartReachCells), the
// search starts at the origin with the CPU backend's start rule (the refracted legs, reflected
// rays leaving the surface). A hit belongs to the region holding it, so it is reported once.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/representation/representation.h>
#include <cuberelief/search/relief_cpu.h>
#include <cuberelief/search/relief_cpu_env.h>
#include <cuberelief/search/skip_grid.h>

namespace cr {

// How far from its origin, in cell lengths, a ray entering a cell is still searched from its
// origin (above): the start band follows the surface the ray leaves for a few texels (2 at T = 64,
// relief_trace.glsl's kReliefStartBandTexels, along the surface at grazing angles), so a quarter
// cell holds it for rays down to about 1/8 of a radian from the surface; the cost is one more walk
// of at most that length per cell so entered.
inline constexpr float kReliefStartReachCells = 0.25f;

// Each G cell is cut into R x R x R regions of its skip tables' sub-cells, and each region that
// holds occupied sub-cells is one Embree primitive, its box the box of those: Embree's BVH then
// culls the empty space of the G cells as well as the W and B cells, and the search runs only
// where the stored surface may be. R by measurement (bunny00, N = 16, B = 24, view 6 at 512x512,
// rtcIntersect1 on 2 cores; M rays/s primary / reflected / refracted): R = 1 (the G cells'
// boxes) 3.29 / 0.83 / 0.54, R = 2 4.58 / 1.17 / 0.64, R = 3 4.47 / 1.09 / 0.60, R = 4 4.30 /
// 1.05 / 0.58, R = 8 3.81 / 0.90 / 0.48: past 2, more primitives cost more calls than the
// tighter boxes save.
inline constexpr int kReliefRegionsPerSide = 2;

// The stored attributes at a point of the relief surface, object space.
struct ReliefSurfacePoint {
  glm::vec3 n{0.0f};      // stored shading normal, unit
  glm::vec3 color{0.0f};  // linear RGB
};

class ReliefGeometry {
 public:
  // Builds the search's tables (the skip grid) for `rep`, which must outlive this and every scene
  // this is attached to. Only the skip search runs here (options.search is ignored).
  explicit ReliefGeometry(const Representation& rep, ReliefSearchOptions options = {});
  ReliefGeometry(const ReliefGeometry&) = delete;
  ReliefGeometry& operator=(const ReliefGeometry&) = delete;

  // Adds the model to `scene` as a committed user geometry (the primitives above) and
  // returns its geometry ID; the caller commits the scene. `this` must outlive the scene.
  unsigned attach(RTCDevice device, RTCScene scene) const;

  // The stored normal and color where a hit in G cell `cell` (a hit's primID) lies: p the hit
  // point and d the ray's direction, both in the geometry's object space.
  ReliefSurfacePoint surfaceAt(unsigned cell, const glm::vec3& p, const glm::vec3& d) const;

  // One primitive's search for one ray (what the callbacks run per lane): the closest hit of
  // primitive `prim` (0 .. primitiveCount()) in (tnear, tfar] of the ray o + t d (d of any
  // nonzero length), true with t and the stored normal when there is one. `samples` (optional)
  // is incremented by the samples taken. primitiveCell(prim) is its G cell.
  bool intersectPrimitive(unsigned prim, const glm::vec3& o, const glm::vec3& d, float tnear,
                          float tfar, float& t, glm::vec3& n, float* samples = nullptr) const;
  unsigned primitiveCell(unsigned prim) const { return regions_[prim].g; }

  const Representation& representation() const { return rep_; }
  const SkipGrid& skipGrid() const { return skip_; }
  size_t primitiveCount() const { return regions_.size(); }
  // Bytes this adds to the representation's maps: the skip tables and the regions.
  size_t bytes() const {
    return skip_.bytes() + regions_.size() * sizeof(Region) + regionOf_.size() * sizeof(int32_t);
  }

 private:
  // A primitive: the occupied sub-cells of one of the R^3 regions of a G cell, their box.
  struct Region {
    uint32_t g;
    glm::vec3 lo, hi;
  };
  std::vector<Region> buildRegions(std::vector<int32_t>& regionOf) const;
  // Whether a sub-cell of G cell g must be in a primitive: occupied, or a wall at the cell face.
  bool searched(unsigned g, const glm::ivec3& sub) const;

  static void boundsCallback(const RTCBoundsFunctionArguments* args);
  static void intersectCallback(const RTCIntersectFunctionNArguments* args);
  static void occludedCallback(const RTCOccludedFunctionNArguments* args);

  const Representation& rep_;
  ReliefSearchOptions options_;
  SkipGrid skip_;
  // The search's host over rep_'s arrays and skip_, and its parameters: set once, copied by each
  // query (the search's functions are members of the host).
  glsl::ReliefCpuEnv env_;
  glsl::ReliefCpuEnv::ReliefParams params_;
  int regionsPerSide_ = 1;  // R: kReliefRegionsPerSide, at most the sub-cells per side
  std::vector<Region> regions_;
  std::vector<int32_t> regionOf_;  // per G cell and region: its primitive, -1 where empty
};

// An instance's transform as its hits need it: object to world, world to object, and the
// normals' (the inverse transpose of the linear part).
struct InstanceTransform {
  glm::mat4 toWorld{1.0f};
  glm::mat4 toObject{1.0f};
  glm::mat3 normalToWorld{1.0f};
  InstanceTransform() = default;
  explicit InstanceTransform(const glm::mat4& objectToWorld);
};

// The world-space Hit of `ray` from Embree's record of a hit on `geometry` placed by `xf`: the
// point on the ray, the stored normal (through the inverse transpose) as both normals, the stored
// color, prim the G cell.
void fillReliefHit(const ReliefGeometry& geometry, const InstanceTransform& xf, const Ray& ray,
                   const EmbreeHitRecord& record, Hit& hit);

// One relief model traced through Embree as a RayBackend: its geometry alone in a scene, or, with
// a transform, in a scene of its own placed in the traced scene by an RTC_GEOMETRY_TYPE_INSTANCE
// (object to world: translation, rotation, non-uniform scale). Hits in world space: the point on
// the ray, the stored normal through the inverse transpose, the stored color, prim the G cell.
class ReliefEmbreeBackend final : public RayBackend, private EmbreeHitSink {
 public:
  ReliefEmbreeBackend(EmbreeDevice& device, const ReliefGeometry& geometry,
                      EmbreeCall call = EmbreeCall::Auto);
  ReliefEmbreeBackend(EmbreeDevice& device, const ReliefGeometry& geometry,
                      const glm::mat4& objectToWorld, EmbreeCall call = EmbreeCall::Auto);
  ~ReliefEmbreeBackend() override;
  ReliefEmbreeBackend(const ReliefEmbreeBackend&) = delete;
  ReliefEmbreeBackend& operator=(const ReliefEmbreeBackend&) = delete;

  std::string name() const override { return "relief-embree"; }
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override;
  void setCall(EmbreeCall call) { call_ = call; }

 private:
  void fill(const Ray& ray, const EmbreeHitRecord& record, Hit& hit) const override;

  EmbreeDevice& device_;
  const ReliefGeometry& geometry_;
  EmbreeCall call_;
  InstanceTransform xf_;       // identity when not instanced
  RTCScene object_ = nullptr;  // the geometry's own scene, when instanced
  RTCScene scene_ = nullptr;   // the traced scene
};

// Places `object` (a committed scene) in `scene` as an instance with the object-to-world
// transform and returns its geometry ID (the instID of its hits); the caller commits `scene`.
unsigned attachInstance(RTCDevice device, RTCScene scene, RTCScene object,
                        const glm::mat4& objectToWorld);

}  // namespace cr
