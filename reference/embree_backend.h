// SPDX-License-Identifier: MIT
// The reference backend: Embree 3 tracing the original mesh, on all cores through TBB, with the
// fastest call for each kind of batch (DEPENDENCIES.md pitfall 2; the bench measures them).
#pragma once
#include <memory>

#include "embree_scene.h"
#include "ray.h"

namespace cr {

// How a batch is handed to Embree.
enum class EmbreeCall {
  Auto,      // Packet16 on 4x4 pixel tiles for coherent image batches, else kIncoherentDefault
  Single,    // rtcIntersect1 per ray
  Packet16,  // rtcIntersect16 on groups of 16 (4x4 tiles when the batch is an image)
  Stream,    // rtcIntersect1M on chunks, flagged incoherent
};
const char* embreeCallName(EmbreeCall c);

class EmbreeBackend final : public RayBackend {
 public:
  EmbreeBackend(EmbreeDevice& device, const Mesh& mesh, EmbreeCall call = EmbreeCall::Auto);
  std::string name() const override;
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override;

  void setCall(EmbreeCall call) { call_ = call; }
  const EmbreeScene& scene() const { return scene_; }

  // The call Auto uses for incoherent batches, chosen by measurement (results/bench/README.md).
  static constexpr EmbreeCall kIncoherentDefault = EmbreeCall::Stream;

 private:
  void traceSingle(std::span<const Ray> rays, std::span<Hit> hits) const;
  void tracePackets(std::span<const Ray> rays, std::span<Hit> hits, int image_width) const;
  void traceStream(std::span<const Ray> rays, std::span<Hit> hits) const;
  void fillHit(const Ray& ray, float t, unsigned prim, float u, float v, Hit& hit) const;

  EmbreeDevice& device_;
  EmbreeScene scene_;
  EmbreeCall call_;
};

}  // namespace cr
