// SPDX-License-Identifier: MIT
#include <cuberelief/reference/embree_backend.h>

#include <algorithm>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

namespace cr {

namespace {

// Rays per TBB task for single rays and streams: large enough to amortize scheduling, small
// enough to balance two to a hundred cores.
constexpr size_t kRaysPerTask = 1024;
constexpr unsigned kStreamChunk = 256;

bool active(const Ray& r) { return r.tmax > r.tmin; }

}  // namespace

const char* embreeCallName(EmbreeCall c) {
  switch (c) {
    case EmbreeCall::Auto: return "auto";
    case EmbreeCall::Single: return "rtcIntersect1";
    case EmbreeCall::Packet16: return "rtcIntersect16";
    case EmbreeCall::Stream: return "rtcIntersect1M";
  }
  return "?";
}

EmbreeBackend::EmbreeBackend(EmbreeDevice& device, const Mesh& mesh, EmbreeCall call)
    : device_(device), scene_(device, mesh), call_(call) {}

std::string EmbreeBackend::name() const { return "embree"; }

void EmbreeBackend::fill(const Ray&, const EmbreeHitRecord& rec, Hit& hit) const {
  const Mesh& m = scene_.mesh();
  const unsigned prim = rec.prim;
  const glm::uvec3 tri = m.triangles[prim];
  const glm::vec3 p0 = m.positions[tri.x], p1 = m.positions[tri.y], p2 = m.positions[tri.z];
  hit.hit = true;
  hit.t = rec.t;
  hit.prim = prim;
  // The point from the barycentrics lies on the triangle to float precision, which the
  // origin offset of secondary rays relies on; o + t d can be off by the error in t.
  const float w = 1.0f - rec.u - rec.v;
  hit.p = w * p0 + rec.u * p1 + rec.v * p2;
  const glm::vec3 ng = glm::cross(p1 - p0, p2 - p0);
  hit.ng = glm::normalize(ng);
  const glm::vec3 n = scene_.interpolate(m.normals, prim, rec.u, rec.v);
  const float len = glm::length(n);
  hit.n = len > 0.0f ? n / len : hit.ng;
  hit.color = scene_.interpolate(m.colors, prim, rec.u, rec.v);
  hit.samples = 0.0f;
}

void EmbreeBackend::trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) {
  traceEmbreeScene(scene_.get(), call_, rays, hits, hints, *this);
  device_.throwIfError("Embree failed while tracing " + std::to_string(rays.size()) + " rays");
}

namespace {

EmbreeHitRecord record(const RTCRayHit& rh) {
  return {rh.ray.tfar,
          rh.hit.geomID,
          rh.hit.primID,
          rh.hit.instID[0],
          rh.hit.u,
          rh.hit.v,
          glm::vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z)};
}

EmbreeHitRecord record(const RTCRayHit16& rh, int k) {
  return {rh.ray.tfar[k],
          rh.hit.geomID[k],
          rh.hit.primID[k],
          rh.hit.instID[0][k],
          rh.hit.u[k],
          rh.hit.v[k],
          glm::vec3(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k])};
}

void traceSingle(RTCScene scene, std::span<const Ray> rays, std::span<Hit> hits,
                 const EmbreeHitSink& sink) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), kRaysPerTask), [&](const auto& r) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t i = r.begin(); i != r.end(); ++i) {
      hits[i] = Hit{};
      if (!active(rays[i])) continue;
      RTCRayHit rh;
      setRtcRay(rh, rays[i].o, rays[i].d, rays[i].tmin, rays[i].tmax);
      rtcIntersect1(scene, &ctx, &rh);
      if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) sink.fill(rays[i], record(rh), hits[i]);
    }
  });
}

void traceStream(RTCScene scene, std::span<const Ray> rays, std::span<Hit> hits,
                 const EmbreeHitSink& sink) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), kRaysPerTask), [&](const auto& r) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    std::vector<RTCRayHit> buf(kStreamChunk);
    std::vector<uint32_t> slot(kStreamChunk);
    size_t i = r.begin();
    while (i < r.end()) {
      unsigned m = 0;
      for (; i < r.end() && m < kStreamChunk; ++i) {
        hits[i] = Hit{};
        if (!active(rays[i])) continue;
        setRtcRay(buf[m], rays[i].o, rays[i].d, rays[i].tmin, rays[i].tmax);
        slot[m++] = uint32_t(i);
      }
      if (m == 0) continue;
      rtcIntersect1M(scene, &ctx, buf.data(), m, sizeof(RTCRayHit));
      for (unsigned k = 0; k < m; ++k)
        if (buf[k].hit.geomID != RTC_INVALID_GEOMETRY_ID)
          sink.fill(rays[slot[k]], record(buf[k]), hits[slot[k]]);
    }
  });
}

void tracePackets(RTCScene scene, std::span<const Ray> rays, std::span<Hit> hits, int image_width,
                  const EmbreeHitSink& sink) {
  // Packets of 16: 4x4 pixel tiles for an image, so the rays of a packet are neighbours and
  // traverse the same BVH nodes; consecutive runs of 16 otherwise.
  const size_t n = rays.size();
  const bool image = image_width > 0 && n % size_t(image_width) == 0;
  const size_t w = image ? size_t(image_width) : 16;
  const size_t h = image ? n / w : (n + 15) / 16;
  const size_t tile_w = image ? 4 : 16, tile_h = image ? 4 : 1;
  const size_t tiles_x = (w + tile_w - 1) / tile_w, tiles_y = (h + tile_h - 1) / tile_h;
  tbb::parallel_for(tbb::blocked_range2d<size_t>(0, tiles_y, 0, tiles_x), [&](const auto& r) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    size_t slot[16];
    for (size_t ty = r.rows().begin(); ty != r.rows().end(); ++ty)
      for (size_t tx = r.cols().begin(); tx != r.cols().end(); ++tx) {
        for (int k = 0; k < 16; ++k) {
          const size_t x = tx * tile_w + size_t(k) % tile_w, y = ty * tile_h + size_t(k) / tile_w;
          const size_t i = y * w + x;
          valid[k] = 0;
          slot[k] = i;
          if (x >= w || y >= h || i >= n) continue;
          hits[i] = Hit{};
          const Ray& ray = rays[i];
          if (!active(ray)) continue;
          valid[k] = -1;
          setRtcRay16(rh, k, ray.o, ray.d, ray.tmin, ray.tmax);
        }
        rtcIntersect16(valid, scene, &ctx, &rh);
        for (int k = 0; k < 16; ++k)
          if (valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID)
            sink.fill(rays[slot[k]], record(rh, k), hits[slot[k]]);
      }
  });
}

}  // namespace

void traceEmbreeScene(RTCScene scene, EmbreeCall call, std::span<const Ray> rays,
                      std::span<Hit> hits, const BatchHints& hints, const EmbreeHitSink& sink) {
  if (call == EmbreeCall::Auto)
    call = hints.coherent ? EmbreeCall::Packet16 : EmbreeBackend::kIncoherentDefault;
  switch (call) {
    case EmbreeCall::Packet16:
      tracePackets(scene, rays, hits, hints.coherent ? hints.image_width : 0, sink);
      break;
    case EmbreeCall::Stream: traceStream(scene, rays, hits, sink); break;
    default: traceSingle(scene, rays, hits, sink); break;
  }
}

}  // namespace cr
