// SPDX-License-Identifier: MIT
// The reference backend: Embree 3 tracing the original mesh, on all cores through TBB, with the
// fastest call for each kind of batch (src/DESIGN.md 4.2; the bench measures them).
#pragma once
#include <memory>

#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/render/ray.h>

namespace cr {

// How a batch is handed to Embree.
enum class EmbreeCall {
  Auto,      // Packet16 on 4x4 pixel tiles for coherent image batches, else kIncoherentDefault
  Single,    // rtcIntersect1 per ray
  Packet16,  // rtcIntersect16 on groups of 16 (4x4 tiles when the batch is an image)
  Stream,    // rtcIntersect1M on chunks, flagged incoherent
};
const char* embreeCallName(EmbreeCall c);

// What Embree reports of a ray's closest hit.
struct EmbreeHitRecord {
  float t;
  unsigned geom;  // geomID
  unsigned prim;  // primID
  unsigned inst;  // instID[0]: the instance in the top scene, RTC_INVALID_GEOMETRY_ID if none
  float u, v;
  glm::vec3 ng;  // Embree's Ng: unnormalized, in the object space of the geometry hit
};

// Turns Embree's record of a hit into the Hit of the ray (every field of it).
class EmbreeHitSink {
 public:
  virtual ~EmbreeHitSink() = default;
  virtual void fill(const Ray& ray, const EmbreeHitRecord& record, Hit& hit) const = 0;
};

// Traces the active rays through a committed scene with `call` (Auto: kIncoherentDefault, or
// Packet16 on 4x4 tiles for coherent image batches) on all cores; each hit goes through `sink`,
// every other slot gets Hit{}. The tracing of every Embree scene here: the triangles of
// EmbreeBackend, the relief geometry (relief_geometry.h), the scenes of both (scene.h).
void traceEmbreeScene(RTCScene scene, EmbreeCall call, std::span<const Ray> rays,
                      std::span<Hit> hits, const BatchHints& hints, const EmbreeHitSink& sink);

class EmbreeBackend final : public RayBackend, private EmbreeHitSink {
 public:
  EmbreeBackend(EmbreeDevice& device, const Mesh& mesh, EmbreeCall call = EmbreeCall::Auto);
  std::string name() const override;
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override;
  void setCall(EmbreeCall call) { call_ = call; }
  const EmbreeScene& scene() const { return scene_; }

  // The call Auto uses for incoherent batches, chosen by measurement (results/bench/README.md).
  static constexpr EmbreeCall kIncoherentDefault = EmbreeCall::Stream;

 private:
  void fill(const Ray& ray, const EmbreeHitRecord& record, Hit& hit) const override;

  EmbreeDevice& device_;
  EmbreeScene scene_;
  EmbreeCall call_;
};

}  // namespace cr
