// SPDX-License-Identifier: MIT
// A relief model inside a host ray tracer's Embree scene: an RTC_GEOMETRY_TYPE_USER geometry of
// one primitive per G cell, its bounds the cell's box, so Embree's BVH walks between the cells
// and culls the rays that miss them all; the intersect callback runs the CPU relief search
// (shaders/relief_skip.glsl, as ReliefCpuBackend) inside the one cell, over the part of the ray's
// [tnear, tfar] in its box. W and B cells hold no surface and are no primitives.
//
//   ReliefGeometry relief(rep);                          // tables built once, maps shared
//   unsigned id = relief.attach(device, scene);          // in any number of scenes
//   ... rtcIntersect1/4/8/16/1M (scene, ...)              // hits: t, Ng, primID = G cell, geomID,
//                                                        // instID; occluded rays get tfar = -inf
//   ReliefSurfacePoint s = relief.surfaceAt(primID, p, d);  // stored normal and color at the hit
//
// In the hit, Ng is the stored (shading) normal, unit length, in the geometry's object space:
// under an instance, transform it by the inverse transpose of the instance's transform, as for
// Embree's own geometries. Rays may have any direction length (an instance's transform scales
// them): the search runs on the unit direction and its t is mapped back.
//
// The search per cell: where the ray's origin (at tnear) lies in the cell, the CPU backend's
// start rule applies there (the refracted legs, the reflected rays leaving the surface); where the
// ray enters the cell, the state at the entry is the point test there. A ray that left the
// surface just before entering the cell (within kReliefStartReachCells of its origin) is searched
// from its origin, so that the start band it walks in the cell it left goes on in this one, and
// only a hit in this cell's part of the ray counts.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

#include <cuberelief/embree_backend.h>
#include <cuberelief/relief_cpu.h>
#include <cuberelief/representation.h>
#include <cuberelief/skip_grid.h>

namespace cr {

// How far from its origin, in cell lengths, a ray entering a cell is still searched from its
// origin (above): the start band follows the surface the ray leaves for a few texels (2 at T = 64,
// relief_trace.glsl's kReliefStartBandTexels, along the surface at grazing angles), so a quarter
// cell holds it for rays down to about 1/8 of a radian from the surface; the cost is one more walk
// of at most that length per cell so entered.
inline constexpr float kReliefStartReachCells = 0.25f;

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

  // Adds the model to `scene` as a committed user geometry of one primitive per G cell and
  // returns its geometry ID; the caller commits the scene. `this` must outlive the scene.
  unsigned attach(RTCDevice device, RTCScene scene) const;

  // The stored normal and color where a hit of primitive `prim` lies: p the hit point and d the
  // ray's direction, both in the geometry's object space.
  ReliefSurfacePoint surfaceAt(unsigned prim, const glm::vec3& p, const glm::vec3& d) const;

  // One cell's search for one ray (what the callbacks run per lane): the closest hit of G cell
  // `prim` in (tnear, tfar] of the ray o + t d (d of any nonzero length), true with t and the
  // stored normal when there is one. `samples` (optional) is incremented by the samples taken.
  bool intersectCell(unsigned prim, const glm::vec3& o, const glm::vec3& d, float tnear, float tfar,
                     float& t, glm::vec3& n, float* samples = nullptr) const;

  const Representation& representation() const { return rep_; }
  const SkipGrid& skipGrid() const { return skip_; }
  size_t primitiveCount() const { return rep_.cells.size(); }
  // Bytes this adds to the representation's maps: the skip tables.
  size_t bytes() const { return skip_.bytes(); }

 private:
  static void boundsCallback(const RTCBoundsFunctionArguments* args);
  static void intersectCallback(const RTCIntersectFunctionNArguments* args);
  static void occludedCallback(const RTCOccludedFunctionNArguments* args);

  const Representation& rep_;
  ReliefSearchOptions options_;
  SkipGrid skip_;
};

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
  glm::mat4 toWorld_{1.0f};
  glm::mat4 toObject_{1.0f};
  glm::mat3 normalToWorld_{1.0f};
  RTCScene object_ = nullptr;  // the geometry's own scene, when instanced
  RTCScene scene_ = nullptr;   // the traced scene
};

// Places `object` (a committed scene) in `scene` as an instance with the object-to-world
// transform and returns its geometry ID (the instID of its hits); the caller commits `scene`.
unsigned attachInstance(RTCDevice device, RTCScene scene, RTCScene object,
                        const glm::mat4& objectToWorld);

}  // namespace cr
