// SPDX-License-Identifier: MIT
// A headless OpenGL 4.5 core context through EGL (libepoxy), without a window or a display server:
// EGL device enumeration (EGL_EXT_device_enumeration + EGL_EXT_platform_device), preferring a
// hardware device, then a software one (Mesa llvmpipe), then EGL_MESA_platform_surfaceless; the
// context is made current with EGL_NO_SURFACE (EGL_KHR_surfaceless_context) on the calling thread.
// Any way of not getting there (no libEGL, no device, no GL 4.5 with compute shaders) throws
// cr::Error with ExitCode::NoGL and a message that says what was tried; nothing here aborts.
#pragma once
#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstddef>
#include <mutex>
#include <string>
#include <vector>

namespace cr {

// GlOptions::device: pick automatically (CUBERELIEF_GL_DEVICE when set, else the first hardware
// EGL device, else a software one, else the surfaceless platform).
inline constexpr int kGlDeviceAuto = -1;
// GlOptions::device: skip device enumeration and use EGL_MESA_platform_surfaceless.
inline constexpr int kGlDeviceSurfaceless = -2;
// The environment variable that picks a device when GlOptions::device is kGlDeviceAuto: an index
// into the EGL device list (as cuberelief_gl_probe --list prints it) or "surfaceless".
inline constexpr const char* kGlDeviceEnvVar = "CUBERELIEF_GL_DEVICE";

// A --gl-device value: "auto", "surfaceless" or an EGL device index (as cuberelief_gl_probe --list
// prints them) to a GlOptions::device. Throws cr::Error(ExitCode::Usage) naming `option`.
int parseGlDeviceOption(const std::string& value, const std::string& option = "--gl-device");

struct GlOptions {
  int device = kGlDeviceAuto;  // EGL device index (>= 0), kGlDeviceAuto or kGlDeviceSurfaceless
  // A debug context (EGL_CONTEXT_OPENGL_DEBUG) with a synchronous KHR_debug callback that records
  // every message in the context (GlContext::debugMessages). Slower; for tests and --debug runs.
  bool debug = false;
};

// One EGL device as eglQueryDevicesEXT lists it.
struct EglDeviceInfo {
  int index = 0;
  std::string extensions;  // eglQueryDeviceStringEXT(EGL_EXTENSIONS)
  std::string drmFile;     // EGL_DRM_DEVICE_FILE_EXT when the device has one, e.g. /dev/dri/card0
  bool software = false;   // lists EGL_MESA_device_software and has no DRM device file
};

// eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS): the platforms and device extensions EGL offers
// ("" when it has no client extensions). Throws NoGL only when libEGL cannot be loaded at all.
std::string eglClientExtensions();

// The EGL devices of this machine; empty when EGL has no device enumeration. Throws NoGL only when
// libEGL cannot be loaded at all.
std::vector<EglDeviceInfo> listEglDevices();

// One KHR_debug message (glDebugMessageCallback).
struct GlDebugMessage {
  GLenum source = 0;
  GLenum type = 0;
  GLuint id = 0;
  GLenum severity = 0;
  std::string text;
  // A GL error (GL_DEBUG_TYPE_ERROR) or GL_DEBUG_SEVERITY_HIGH: what tests must not see.
  bool severe() const;
  // "error, high: GL_INVALID_ENUM in glBindBuffer(target)" style, for logs and test failures.
  std::string describe() const;
};

class GlContext {
 public:
  // Creates the context and makes it current on this thread. Throws cr::Error(ExitCode::NoGL).
  explicit GlContext(const GlOptions& options = {});
  ~GlContext();
  // The debug callback holds `this`; the EGL handles are owned: neither copyable nor movable.
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Makes this context current on the calling thread (it is already current on the thread that
  // created it). Throws cr::Error(ExitCode::NoGL) when EGL refuses.
  void makeCurrent();

  // glGetString(GL_RENDERER / GL_VERSION / GL_VENDOR / GL_SHADING_LANGUAGE_VERSION). Every output
  // records renderer and version, so results can be traced to the implementation that made them.
  const std::string& renderer() const { return renderer_; }
  const std::string& version() const { return version_; }
  const std::string& vendor() const { return vendor_; }
  const std::string& glslVersion() const { return glslVersion_; }
  // "device" (EGL_EXT_platform_device) or "surfaceless" (EGL_MESA_platform_surfaceless).
  const std::string& eglPlatform() const { return eglPlatform_; }
  // The EGL device index for the device platform, -1 for surfaceless.
  int eglDeviceIndex() const { return deviceIndex_; }
  // One line naming the platform, device and its kind, e.g. "device 0 (software, EGL_MESA_...)".
  const std::string& eglDescription() const { return eglDescription_; }
  // EGL_VERSION of the display, e.g. "1.5".
  const std::string& eglVersion() const { return eglVersion_; }
  bool debug() const { return debug_; }

  // GL_MAX_COMPUTE_WORK_GROUP_COUNT / _SIZE / _INVOCATIONS, queried once at creation.
  int maxComputeWorkGroupCount(int axis) const { return maxWorkGroupCount_[axis]; }
  int maxComputeWorkGroupSize(int axis) const { return maxWorkGroupSize_[axis]; }
  int maxComputeWorkGroupInvocations() const { return maxWorkGroupInvocations_; }

  // KHR_debug messages recorded since creation or the last clear (debug contexts only; at most
  // kMaxDebugMessages are kept, later ones are counted in droppedDebugMessages).
  std::vector<GlDebugMessage> debugMessages() const;
  // The recorded messages, which are then cleared: a test that provokes an error takes it.
  std::vector<GlDebugMessage> takeDebugMessages();
  void clearDebugMessages();
  bool hasSevereDebugMessages() const;
  // Every severe message, one per line; empty when there is none.
  std::string describeSevereDebugMessages() const;
  std::size_t droppedDebugMessages() const;
  static constexpr std::size_t kMaxDebugMessages = 1000;

 private:
  bool tryCreate(EGLDisplay display, std::string& failure);
  void queryStrings();
  void installDebugCallback();
  static void GLAPIENTRY debugCallback(GLenum source, GLenum type, GLuint id, GLenum severity,
                                       GLsizei length, const GLchar* message, const void* self);

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  bool debug_ = false;
  int deviceIndex_ = -1;
  std::string eglPlatform_, eglDescription_, eglVersion_;
  std::string renderer_, version_, vendor_, glslVersion_;
  int maxWorkGroupCount_[3] = {0, 0, 0};
  int maxWorkGroupSize_[3] = {0, 0, 0};
  int maxWorkGroupInvocations_ = 0;

  // The callback is synchronous (GL_DEBUG_OUTPUT_SYNCHRONOUS) but a context may be made current on
  // another thread; the lock keeps the record consistent either way.
  mutable std::mutex messagesMutex_;
  std::vector<GlDebugMessage> messages_;
  std::size_t dropped_ = 0;
};

// glGetError until GL_NO_ERROR; throws cr::Error(ExitCode::Failure) naming `where` and every error
// seen. For code paths without a debug context, where KHR_debug reports nothing.
void checkGlError(const char* where);

}  // namespace cr
