// SPDX-License-Identifier: MIT
#include <cuberelief/construction/embree_scene.h>

#include <chrono>
#include <cstring>

#include <cuberelief/util/error.h>

namespace cr {

EmbreeDevice::EmbreeDevice(const std::string& config) {
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!device_)
    throw Error(ExitCode::Failure, "cannot create the Embree device (config '" + config +
                                       "'): " + std::to_string(int(rtcGetDeviceError(nullptr))));
  rtcSetDeviceErrorFunction(device_, &EmbreeDevice::onError, this);
  rtcSetDeviceMemoryMonitorFunction(device_, &EmbreeDevice::onMemory, this);
}

EmbreeDevice::~EmbreeDevice() { rtcReleaseDevice(device_); }

void EmbreeDevice::onError(void* user, RTCError code, const char* message) {
  auto* self = static_cast<EmbreeDevice*>(user);
  self->last_error_ = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "");
  self->failed_ = true;
}

bool EmbreeDevice::onMemory(void* user, ssize_t bytes, bool /*post*/) {
  static_cast<EmbreeDevice*>(user)->bytes_ += int64_t(bytes);
  return true;  // never refuse an allocation
}

void EmbreeDevice::throwIfError(const std::string& what) {
  if (failed_.exchange(false)) throw Error(ExitCode::Failure, what + ": " + last_error_);
}

std::string EmbreeDevice::describe() const {
  const auto get = [&](RTCDeviceProperty p) { return rtcGetDeviceProperty(device_, p); };
  const ssize_t v = get(RTC_DEVICE_PROPERTY_VERSION);
  std::string s = "Embree " + std::to_string(v / 10000) + "." + std::to_string((v / 100) % 100) +
                  "." + std::to_string(v % 100);
  const ssize_t tasking = get(RTC_DEVICE_PROPERTY_TASKING_SYSTEM);
  s += tasking == 1 ? ", TBB tasking" : tasking == 2 ? ", internal tasking" : ", other tasking";
  s += get(RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED)  ? ", native ray16 (AVX512)"
       : get(RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) ? ", native ray8 (AVX/AVX2)"
                                                        : ", native ray4 (SSE)";
  return s;
}

EmbreeScene::EmbreeScene(EmbreeDevice& device, const Mesh& mesh) : mesh_(mesh) {
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t bytes_before = device.bytesInUse();
  RTCDevice dev = device.get();
  scene_ = rtcNewScene(dev);
  // Robust mode: no arithmetic shortcuts at edges, so rays do not slip through shared edges
  // (the reference must not have cracks the representation is then blamed for).
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Buffers made by rtcSetNewGeometryBuffer are padded for Embree's 16-byte loads; the mesh's
  // arrays are not, so they are copied (src/DESIGN.md 4.6).
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        mesh.positions.size()));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             mesh.triangles.size()));
  device.throwIfError("cannot allocate the Embree buffers for " + mesh.report.path);
  std::memcpy(v, mesh.positions.data(), mesh.positions.size() * sizeof(glm::vec3));
  std::memcpy(idx, mesh.triangles.data(), mesh.triangles.size() * sizeof(glm::uvec3));
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene_, geom, 0);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene_);
  device.throwIfError("cannot build the Embree scene for " + mesh.report.path);
  build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bytes_ = device.bytesInUse() - bytes_before;
}

EmbreeScene::~EmbreeScene() { rtcReleaseScene(scene_); }

}  // namespace cr
