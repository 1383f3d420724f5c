// SPDX-License-Identifier: MIT
#include <cuberelief/gl/gl_context.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>

#ifdef CUBERELIEF_SANITIZED
#include <dlfcn.h>
#include <link.h>
#endif

#include <cuberelief/util/error.h>

namespace cr {

namespace {

bool hasExtension(const char* list, std::string_view name) {
  if (list == nullptr) return false;
  std::string_view rest(list);
  while (!rest.empty()) {
    std::size_t space = rest.find(' ');
    std::string_view token = rest.substr(0, space);
    if (token == name) return true;
    if (space == std::string_view::npos) break;
    rest.remove_prefix(space + 1);
  }
  return false;
}

std::string eglErrorName(EGLint error) {
  switch (error) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    default: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "EGL error 0x%04x", unsigned(error));
      return buf;
    }
  }
}

std::string lastEglError() { return eglErrorName(eglGetError()); }

// Client extensions (EGL_EXT_client_extensions): null when EGL predates them, which also means
// there is no platform or device extension to use.
const char* clientExtensions() {
  const char* ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (ext == nullptr) eglGetError();  // EGL_BAD_DISPLAY is the documented answer; clear it
  return ext;
}

// eglTerminate ends every context of a display, and eglGetPlatformDisplayEXT hands out the same
// display for the same device: count the contexts per display so one context's destruction does
// not pull the display from under another.
std::mutex gDisplayMutex;
std::map<EGLDisplay, int> gDisplayUsers;

#ifdef CUBERELIEF_SANITIZED
// Under the sanitizers only (cmake/Sanitizers.cmake): every shared library loaded so far, the GL
// driver that eglInitialize brought in among them, stays loaded to the end of the process.
// eglTerminate unloads the driver, and LeakSanitizer, which checks at exit, then cannot name the
// module of the driver's own leaks, so tests/lsan.supp could not suppress them by name.
void pinLoadedLibraries() {
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void*) {
        if (info->dlpi_name && *info->dlpi_name)
          (void)dlopen(info->dlpi_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
        return 0;
      },
      nullptr);
}
#endif

bool acquireDisplay(EGLDisplay display, EGLint& major, EGLint& minor) {
  std::lock_guard<std::mutex> lock(gDisplayMutex);
  if (!eglInitialize(display, &major, &minor)) return false;
#ifdef CUBERELIEF_SANITIZED
  pinLoadedLibraries();
#endif
  ++gDisplayUsers[display];
  return true;
}

void releaseDisplay(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(gDisplayMutex);
  auto it = gDisplayUsers.find(display);
  if (it == gDisplayUsers.end()) return;
  if (--it->second == 0) {
    gDisplayUsers.erase(it);
    eglTerminate(display);
  }
}

struct Device {
  EGLDeviceEXT handle = EGL_NO_DEVICE_EXT;
  EglDeviceInfo info;
};

void requireLibEgl() {
  // libepoxy aborts the process when a call needs libEGL and it cannot be loaded; ask first.
  if (!epoxy_has_egl())
    throw Error(ExitCode::NoGL,
                "No OpenGL: libEGL.so.1 cannot be loaded (install libegl1 and a driver such as "
                "libegl-mesa0).");
}

std::vector<Device> enumerateDevices() {
  requireLibEgl();
  const char* client = clientExtensions();
  // libepoxy aborts on a call whose function EGL does not provide, so every extension function is
  // called only after its extension was found.
  bool enumeration = hasExtension(client, "EGL_EXT_device_enumeration") ||
                     hasExtension(client, "EGL_EXT_device_base");
  bool query =
      hasExtension(client, "EGL_EXT_device_query") || hasExtension(client, "EGL_EXT_device_base");
  std::vector<Device> devices;
  if (!enumeration) return devices;
  EGLint count = 0;
  if (!eglQueryDevicesEXT(0, nullptr, &count) || count <= 0) {
    eglGetError();
    return devices;
  }
  std::vector<EGLDeviceEXT> handles(static_cast<std::size_t>(count));
  if (!eglQueryDevicesEXT(count, handles.data(), &count)) {
    eglGetError();
    return devices;
  }
  handles.resize(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < handles.size(); ++i) {
    Device d;
    d.handle = handles[i];
    d.info.index = static_cast<int>(i);
    if (query) {
      const char* ext = eglQueryDeviceStringEXT(d.handle, EGL_EXTENSIONS);
      if (ext != nullptr) d.info.extensions = ext;
      if (hasExtension(ext, "EGL_EXT_device_drm")) {
        const char* file = eglQueryDeviceStringEXT(d.handle, EGL_DRM_DEVICE_FILE_EXT);
        if (file != nullptr) d.info.drmFile = file;
      }
      eglGetError();
    }
    // Mesa marks llvmpipe's device with EGL_MESA_device_software; a device with a DRM node that
    // exists is hardware whatever else it says.
    std::error_code ec;
    bool drmExists = !d.info.drmFile.empty() && std::filesystem::exists(d.info.drmFile, ec);
    d.info.software =
        hasExtension(d.info.extensions.c_str(), "EGL_MESA_device_software") && !drmExists;
    devices.push_back(std::move(d));
  }
  return devices;
}

std::string describeDevice(const EglDeviceInfo& d) {
  std::string s =
      "EGL device " + std::to_string(d.index) + " (" + (d.software ? "software" : "hardware");
  if (!d.drmFile.empty()) s += ", " + d.drmFile;
  return s + ")";
}

// CUBERELIEF_GL_DEVICE: unset or empty = automatic.
int deviceFromEnvironment() {
  const char* value = std::getenv(kGlDeviceEnvVar);
  if (value == nullptr || *value == '\0') return kGlDeviceAuto;
  std::string_view v(value);
  if (v == "surfaceless") return kGlDeviceSurfaceless;
  if (v == "auto") return kGlDeviceAuto;
  char* end = nullptr;
  long k = std::strtol(value, &end, 10);
  if (end == value || *end != '\0' || k < 0 || k > 1 << 20)
    throw Error(ExitCode::Usage, std::string(kGlDeviceEnvVar) + "='" + value +
                                     "' is not an EGL device index, 'surfaceless' or 'auto'.");
  return static_cast<int>(k);
}

const char* debugSourceName(GLenum s) {
  switch (s) {
    case GL_DEBUG_SOURCE_API: return "api";
    case GL_DEBUG_SOURCE_WINDOW_SYSTEM: return "window system";
    case GL_DEBUG_SOURCE_SHADER_COMPILER: return "shader compiler";
    case GL_DEBUG_SOURCE_THIRD_PARTY: return "third party";
    case GL_DEBUG_SOURCE_APPLICATION: return "application";
    default: return "other source";
  }
}

const char* debugTypeName(GLenum t) {
  switch (t) {
    case GL_DEBUG_TYPE_ERROR: return "error";
    case GL_DEBUG_TYPE_DEPRECATED_BEHAVIOR: return "deprecated";
    case GL_DEBUG_TYPE_UNDEFINED_BEHAVIOR: return "undefined behavior";
    case GL_DEBUG_TYPE_PORTABILITY: return "portability";
    case GL_DEBUG_TYPE_PERFORMANCE: return "performance";
    case GL_DEBUG_TYPE_MARKER: return "marker";
    case GL_DEBUG_TYPE_PUSH_GROUP: return "push group";
    case GL_DEBUG_TYPE_POP_GROUP: return "pop group";
    default: return "other";
  }
}

const char* debugSeverityName(GLenum s) {
  switch (s) {
    case GL_DEBUG_SEVERITY_HIGH: return "high";
    case GL_DEBUG_SEVERITY_MEDIUM: return "medium";
    case GL_DEBUG_SEVERITY_LOW: return "low";
    default: return "notification";
  }
}

const char* glErrorName(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_STACK_UNDERFLOW: return "GL_STACK_UNDERFLOW";
    case GL_STACK_OVERFLOW: return "GL_STACK_OVERFLOW";
    case GL_CONTEXT_LOST: return "GL_CONTEXT_LOST";
    default: return "unknown GL error";
  }
}

std::string glString(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s != nullptr ? reinterpret_cast<const char*>(s) : std::string();
}

}  // namespace

int parseGlDeviceOption(const std::string& value, const std::string& option) {
  if (value == "auto") return kGlDeviceAuto;
  if (value == "surfaceless") return kGlDeviceSurfaceless;
  try {
    size_t used = 0;
    const int k = std::stoi(value, &used);
    if (used == value.size() && k >= 0) return k;
  } catch (const std::exception&) {
  }
  throw Error(ExitCode::Usage, option + " '" + value +
                                   "' must be auto, surfaceless or an EGL device index (as "
                                   "cuberelief_gl_probe --list prints them).");
}

std::string eglClientExtensions() {
  requireLibEgl();
  const char* ext = clientExtensions();
  return ext != nullptr ? ext : "";
}

std::vector<EglDeviceInfo> listEglDevices() {
  std::vector<EglDeviceInfo> infos;
  for (Device& d : enumerateDevices()) infos.push_back(std::move(d.info));
  return infos;
}

bool GlDebugMessage::severe() const {
  return type == GL_DEBUG_TYPE_ERROR || severity == GL_DEBUG_SEVERITY_HIGH;
}

std::string GlDebugMessage::describe() const {
  std::ostringstream os;
  os << debugTypeName(type) << ", " << debugSeverityName(severity) << ", "
     << debugSourceName(source) << " #" << id << ": " << text;
  return os.str();
}

GlContext::GlContext(const GlOptions& options) : debug_(options.debug) {
  requireLibEgl();
  int device = options.device;
  if (device < kGlDeviceSurfaceless)
    throw Error(ExitCode::Usage, "GL device " + std::to_string(device) +
                                     " is not an EGL device index (>= 0), -1 (automatic) or -2 "
                                     "(surfaceless).");
  if (device == kGlDeviceAuto) device = deviceFromEnvironment();
  const char* client = clientExtensions();
  // GLVND's libEGL without a vendor library (none installed, or __EGL_VENDOR_LIBRARY_FILENAMES
  // pointing nowhere) has no client extensions at all.
  if (client == nullptr || *client == '\0')
    throw Error(ExitCode::NoGL,
                "No OpenGL: EGL has no driver (no client extensions). Install a vendor library "
                "(libegl-mesa0, or the GPU's driver) and check __EGL_VENDOR_LIBRARY_FILENAMES / "
                "__EGL_VENDOR_LIBRARY_DIRS.");
  if (!hasExtension(client, "EGL_EXT_platform_base"))
    throw Error(ExitCode::NoGL,
                "No OpenGL: EGL lacks EGL_EXT_platform_base, so no headless display can be "
                "opened (EGL client extensions: '" +
                    std::string(client) + "').");
  bool devicePlatform = hasExtension(client, "EGL_EXT_platform_device");
  bool surfaceless = hasExtension(client, "EGL_MESA_platform_surfaceless");

  std::vector<std::string> failures;
  // A context on the display of `platform` for `native`, recorded as `platformName`, `index` and
  // `description`; when there is none, a line in `failures` that starts with `what`.
  auto tryPlatform = [&](EGLenum platform, void* native, const std::string& what,
                         const char* platformName, int index, const std::string& description) {
    EGLDisplay display = eglGetPlatformDisplayEXT(platform, native, nullptr);
    if (display == EGL_NO_DISPLAY) {
      failures.push_back(what + ": eglGetPlatformDisplayEXT failed (" + lastEglError() + ")");
      return false;
    }
    std::string failure;
    if (!tryCreate(display, failure)) {
      failures.push_back(what + ": " + failure);
      return false;
    }
    eglPlatform_ = platformName;
    deviceIndex_ = index;
    eglDescription_ = description;
    return true;
  };
  auto tryDevice = [&](const Device& d) {
    const std::string what = describeDevice(d.info);
    return tryPlatform(EGL_PLATFORM_DEVICE_EXT, d.handle, what, "device", d.info.index,
                       what + (d.info.extensions.empty() ? "" : ", " + d.info.extensions));
  };
  auto trySurfaceless = [&]() {
    const std::string what = "EGL_MESA_platform_surfaceless";
    return tryPlatform(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, what, "surfaceless", -1,
                       what);
  };
  auto fail = [&](const std::string& head) {
    std::string message = "No OpenGL 4.5 core context with compute shaders: " + head;
    for (const std::string& f : failures) message += "; " + f;
    throw Error(ExitCode::NoGL, message + ".");
  };

  if (device >= 0) {
    if (!devicePlatform)
      fail("EGL device " + std::to_string(device) +
           " was requested but EGL lacks EGL_EXT_platform_device");
    std::vector<Device> devices = enumerateDevices();
    if (static_cast<std::size_t>(device) >= devices.size())
      fail("EGL device " + std::to_string(device) + " was requested (--gl-device or " +
           kGlDeviceEnvVar + ") but EGL lists " + std::to_string(devices.size()) + " device(s)");
    if (!tryDevice(devices[static_cast<std::size_t>(device)]))
      fail("the requested EGL device " + std::to_string(device) + " did not give one");
  } else if (device == kGlDeviceSurfaceless) {
    if (!surfaceless)
      fail(
          "the surfaceless platform was requested but EGL lacks "
          "EGL_MESA_platform_surfaceless");
    if (!trySurfaceless()) fail("the surfaceless platform did not give one");
  } else {
    // Hardware first; llvmpipe's software device next (its context is the same as surfaceless
    // gives, but the device path is the one that also works on NVIDIA's EGL); surfaceless last.
    std::vector<Device> devices;
    if (devicePlatform) devices = enumerateDevices();
    bool done = false;
    for (int pass = 0; pass < 2 && !done; ++pass)
      for (const Device& d : devices)
        if (d.info.software == (pass == 1) && tryDevice(d)) {
          done = true;
          break;
        }
    if (!done && surfaceless) done = trySurfaceless();
    if (!done) {
      if (failures.empty())
        fail("EGL offers no device (EGL_EXT_platform_device " +
             std::string(devicePlatform ? "lists none" : "missing") +
             ") and no EGL_MESA_platform_surfaceless");
      fail("every EGL display failed");
    }
  }
  queryStrings();
  if (debug_) installDebugCallback();
}

bool GlContext::tryCreate(EGLDisplay display, std::string& failure) {
  EGLint major = 0, minor = 0;
  if (!acquireDisplay(display, major, minor)) {
    failure = "eglInitialize failed (" + lastEglError() + ")";
    return false;
  }
  auto giveUp = [&](const std::string& why) {
    failure = why;
    releaseDisplay(display);
    return false;
  };
  const char* ext = eglQueryString(display, EGL_EXTENSIONS);
  bool egl15 = major > 1 || (major == 1 && minor >= 5);
  if (!egl15 && !hasExtension(ext, "EGL_KHR_create_context"))
    return giveUp("EGL " + std::to_string(major) + "." + std::to_string(minor) +
                  " without EGL_KHR_create_context cannot ask for GL 4.5 core");
  if (!hasExtension(ext, "EGL_KHR_surfaceless_context"))
    return giveUp("no EGL_KHR_surfaceless_context");
  if (!eglBindAPI(EGL_OPENGL_API))
    return giveUp("no desktop OpenGL API (eglBindAPI: " + lastEglError() + ")");

  // Without a surface the config only has to allow OpenGL; EGL_KHR_no_config_context skips it.
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!hasExtension(ext, "EGL_KHR_no_config_context")) {
    const EGLint configAttribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0,
                                    EGL_NONE};
    EGLint n = 0;
    if (!eglChooseConfig(display, configAttribs, &config, 1, &n) || n < 1)
      return giveUp("no EGL config for OpenGL (" + lastEglError() + ")");
  }
  std::vector<EGLint> attribs = {
      EGL_CONTEXT_MAJOR_VERSION_KHR,       4,
      EGL_CONTEXT_MINOR_VERSION_KHR,       5,
      EGL_CONTEXT_OPENGL_PROFILE_MASK_KHR, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT_KHR};
  if (debug_) {
    if (egl15) {
      attribs.insert(attribs.end(), {EGL_CONTEXT_OPENGL_DEBUG, EGL_TRUE});
    } else {
      attribs.insert(attribs.end(), {EGL_CONTEXT_FLAGS_KHR, EGL_CONTEXT_OPENGL_DEBUG_BIT_KHR});
    }
  }
  attribs.push_back(EGL_NONE);
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, attribs.data());
  if (context == EGL_NO_CONTEXT)
    return giveUp("no OpenGL 4.5 core context (eglCreateContext: " + lastEglError() + ")");
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    std::string error = lastEglError();
    eglDestroyContext(display, context);
    return giveUp("eglMakeCurrent without a surface failed (" + error + ")");
  }
  // The context is current: GL calls are safe from here on. Drivers may hand out a newer version
  // than asked for, never an older one without failing; check anyway, and check compute.
  GLint glMajor = 0, glMinor = 0, invocations = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &glMajor);
  glGetIntegerv(GL_MINOR_VERSION, &glMinor);
  glGetIntegerv(GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS, &invocations);
  if (glMajor * 10 + glMinor < 45 || invocations <= 0) {
    std::string got = glString(GL_VERSION) + " on " + glString(GL_RENDERER);
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display, context);
    return giveUp("got " + got + ", not OpenGL 4.5 with compute shaders");
  }
  display_ = display;
  context_ = context;
  eglVersion_ = std::to_string(major) + "." + std::to_string(minor);
  return true;
}

void GlContext::queryStrings() {
  renderer_ = glString(GL_RENDERER);
  version_ = glString(GL_VERSION);
  vendor_ = glString(GL_VENDOR);
  glslVersion_ = glString(GL_SHADING_LANGUAGE_VERSION);
  for (GLuint a = 0; a < 3; ++a) {
    glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_COUNT, a, &maxWorkGroupCount_[a]);
    glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_SIZE, a, &maxWorkGroupSize_[a]);
  }
  glGetIntegerv(GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS, &maxWorkGroupInvocations_);
}

void GlContext::installDebugCallback() {
  GLint flags = 0;
  glGetIntegerv(GL_CONTEXT_FLAGS, &flags);
  // KHR_debug guarantees messages only in a debug context (src/DESIGN.md 4.11); say so
  // when the driver ignored the request instead of pretending the record is complete.
  debug_ = (flags & GL_CONTEXT_FLAG_DEBUG_BIT) != 0;
  if (!debug_) {
    std::fprintf(stderr, "cuberelief: warning: %s gave no debug context; KHR_debug is off\n",
                 renderer_.c_str());
    return;
  }
  glEnable(GL_DEBUG_OUTPUT);
  // Synchronous: the message arrives inside the offending call, so a test (or a debugger) sees it
  // at the call that caused it.
  glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
  glDebugMessageCallback(&GlContext::debugCallback, this);
  glDebugMessageControl(GL_DONT_CARE, GL_DONT_CARE, GL_DONT_CARE, 0, nullptr, GL_TRUE);
}

void GLAPIENTRY GlContext::debugCallback(GLenum source, GLenum type, GLuint id, GLenum severity,
                                         GLsizei length, const GLchar* message, const void* self) {
  auto* context = static_cast<GlContext*>(const_cast<void*>(self));
  GlDebugMessage m;
  m.source = source;
  m.type = type;
  m.id = id;
  m.severity = severity;
  m.text =
      length >= 0 ? std::string(message, static_cast<std::size_t>(length)) : std::string(message);
  while (!m.text.empty() && (m.text.back() == '\n' || m.text.back() == '\0')) m.text.pop_back();
  std::lock_guard<std::mutex> lock(context->messagesMutex_);
  if (context->messages_.size() < kMaxDebugMessages) {
    context->messages_.push_back(std::move(m));
  } else {
    ++context->dropped_;
  }
}

GlContext::~GlContext() {
  if (context_ == EGL_NO_CONTEXT) return;
  if (eglGetCurrentContext() == context_) {
    if (debug_) glDebugMessageCallback(nullptr, nullptr);
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  eglDestroyContext(display_, context_);
  releaseDisplay(display_);
}

void GlContext::makeCurrent() {
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
    throw Error(ExitCode::NoGL, "Cannot make the OpenGL context on " + eglDescription_ +
                                    " current (" + lastEglError() + ").");
}

std::vector<GlDebugMessage> GlContext::debugMessages() const {
  std::lock_guard<std::mutex> lock(messagesMutex_);
  return messages_;
}

std::vector<GlDebugMessage> GlContext::takeDebugMessages() {
  std::lock_guard<std::mutex> lock(messagesMutex_);
  std::vector<GlDebugMessage> taken;
  taken.swap(messages_);
  dropped_ = 0;
  return taken;
}

void GlContext::clearDebugMessages() { takeDebugMessages(); }

bool GlContext::hasSevereDebugMessages() const {
  std::lock_guard<std::mutex> lock(messagesMutex_);
  for (const GlDebugMessage& m : messages_)
    if (m.severe()) return true;
  return false;
}

std::string GlContext::describeSevereDebugMessages() const {
  std::lock_guard<std::mutex> lock(messagesMutex_);
  std::string s;
  for (const GlDebugMessage& m : messages_)
    if (m.severe()) s += m.describe() + "\n";
  return s;
}

std::size_t GlContext::droppedDebugMessages() const {
  std::lock_guard<std::mutex> lock(messagesMutex_);
  return dropped_;
}

void checkGlError(const char* where) {
  std::string errors;
  // A lost context can report errors on every call; a handful is enough to say what happened.
  for (int i = 0; i < 16; ++i) {
    GLenum e = glGetError();
    if (e == GL_NO_ERROR) break;
    if (!errors.empty()) errors += ", ";
    errors += glErrorName(e);
  }
  if (!errors.empty())
    throw Error(ExitCode::Failure, std::string("OpenGL error in ") + where + ": " + errors + ".");
}

}  // namespace cr
