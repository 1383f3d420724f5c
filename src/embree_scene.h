// SPDX-License-Identifier: MIT
// Embree 3 device and triangle scene of a Mesh. Used by the reference backend (reference/) and
// by construction, which traces each texel's projection line against the cell's triangles.
#pragma once
#include <atomic>
#include <memory>
#include <string>

#include <embree3/rtcore.h>

#include "mesh.h"

namespace cr {

// One Embree device. Errors go through the device error callback (set once, as Embree's
// tutorials do) and are re-thrown as cr::Error after the call that raised them.
class EmbreeDevice {
 public:
  // `config` is Embree's device configuration string, e.g. "isa=avx2" to pin the ISA for
  // reproducible images (DEPENDENCIES.md pitfall 7). Never "threads=N" (pitfall 3).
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

// A committed scene holding one triangle geometry (geometry id 0) with two vertex attributes:
// slot 0 vertex normals, slot 1 vertex colors, for rtcInterpolate0.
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

 private:
  RTCScene scene_ = nullptr;
  const Mesh& mesh_;
  double build_seconds_ = 0.0;
  int64_t bytes_ = 0;
};

}  // namespace cr
