// SPDX-License-Identifier: MIT
// Embree 3 device and triangle scene of a Mesh. Used by the reference backend (reference/) and
// by construction, which traces each texel's projection line against the cell's triangles.
#pragma once
#include <atomic>
#include <memory>
#include <string>

#include <embree3/rtcore.h>

#include <cuberelief/mesh/mesh.h>

namespace cr {

// One ray of a single-ray query, its hit marked empty: every field Embree reads, in one place.
inline void setRtcRay(RTCRayHit& rh, const glm::vec3& o, const glm::vec3& d, float tnear,
                      float tfar) {
  rh.ray.org_x = o.x;
  rh.ray.org_y = o.y;
  rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x;
  rh.ray.dir_y = d.y;
  rh.ray.dir_z = d.z;
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

// The same for lane k of a packet of 16; mask 0 gives a lane no geometry can hit.
inline void setRtcRay16(RTCRayHit16& rh, int k, const glm::vec3& o, const glm::vec3& d, float tnear,
                        float tfar, unsigned mask = 0xffffffffu) {
  rh.ray.org_x[k] = o.x;
  rh.ray.org_y[k] = o.y;
  rh.ray.org_z[k] = o.z;
  rh.ray.dir_x[k] = d.x;
  rh.ray.dir_y[k] = d.y;
  rh.ray.dir_z[k] = d.z;
  rh.ray.tnear[k] = tnear;
  rh.ray.tfar[k] = tfar;
  rh.ray.time[k] = 0.0f;
  rh.ray.mask[k] = mask;
  rh.ray.id[k] = unsigned(k);
  rh.ray.flags[k] = 0;
  rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
}

// One Embree device. Errors go through the device error callback (set once, as Embree's
// tutorials do) and are re-thrown as cr::Error after the call that raised them.
class EmbreeDevice {
 public:
  // `config` is Embree's device configuration string, e.g. "isa=avx2" to pin the ISA for
  // reproducible images (src/DESIGN.md 4.7). Never "threads=N" (4.3).
  explicit EmbreeDevice(const std::string& config = "");
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }
  // Throws cr::Error if the error callback fired since the last check.
  void throwIfError(const std::string& what);
  // Bytes Embree currently holds, from the memory monitor callback (BVH, buffers).
  int64_t bytesInUse() const { return bytes_.load(); }
  // "Embree 3.13.5, ISA AVX512, TBB tasking".
  std::string describe() const;

 private:
  static void onError(void* user, RTCError code, const char* message);
  static bool onMemory(void* user, ssize_t bytes, bool post);
  RTCDevice device_ = nullptr;
  std::atomic<int64_t> bytes_{0};
  std::string last_error_;
  std::atomic<bool> failed_{false};
};

// A committed scene holding one triangle geometry (geometry id 0): the mesh's positions and
// triangles. Its vertex normals and colors stay in the mesh (interpolate), not copied into Embree.
class EmbreeScene {
 public:
  EmbreeScene(EmbreeDevice& device, const Mesh& mesh);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCScene get() const { return scene_; }
  const Mesh& mesh() const { return mesh_; }
  double buildSeconds() const { return build_seconds_; }
  int64_t bytes() const { return bytes_; }  // what the device gained while building this scene

  // A per-vertex attribute of the mesh (normals, colors) at barycentrics (u, v) of triangle prim,
  // as rtcInterpolate0 gives it: (1 - u - v) a0 + u a1 + v a2.
  glm::vec3 interpolate(const std::vector<glm::vec3>& attribute, unsigned prim, float u,
                        float v) const {
    const glm::uvec3 t = mesh_.triangles[prim];
    return (1.0f - u - v) * attribute[t.x] + u * attribute[t.y] + v * attribute[t.z];
  }

 private:
  RTCScene scene_ = nullptr;
  const Mesh& mesh_;
  double build_seconds_ = 0.0;
  int64_t bytes_ = 0;
};

}  // namespace cr
