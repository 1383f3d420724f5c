// SPDX-License-Identifier: MIT
// cuberelief_gl_probe: can this machine run the relief backend? Creates the same headless GL
// context the renderer would (same device choice, CUBERELIEF_GL_DEVICE included), prints what it
// got, and runs shaders/smoke.comp. Exit codes as cuberelief's (src/cuberelief/util/error.h): 0
// works, 4 (NoGL) no EGL, no device or no GL 4.5 with working compute shaders.
#include <cstdio>

#include <CLI/CLI.hpp>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gl/gl_smoke.h>
#include <cuberelief/util/error.h>

int main(int argc, char** argv) {
  CLI::App app{
      "cuberelief_gl_probe: create the relief backend's headless OpenGL 4.5 context and "
      "report it."};
  cr::GlOptions options;
  bool list = false;
  bool skipCompute = false;
  app.add_option("--gl-device", options.device,
                 "EGL device index (see --list); -1 automatic, -2 surfaceless. Default: "
                 "CUBERELIEF_GL_DEVICE, else automatic");
  app.add_flag("--debug", options.debug, "debug context with KHR_debug messages");
  app.add_flag("--list", list, "list the EGL devices first");
  app.add_flag("--no-compute", skipCompute, "do not run the compute check");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? 0 : static_cast<int>(cr::ExitCode::Usage);
  }
  return cr::runReportingErrors("cuberelief_gl_probe", [&] {
    if (list) {
      std::vector<cr::EglDeviceInfo> devices = cr::listEglDevices();
      std::printf("EGL devices: %zu\n", devices.size());
      for (const cr::EglDeviceInfo& d : devices)
        std::printf("  %d: %s%s%s, extensions: %s\n", d.index, d.software ? "software" : "hardware",
                    d.drmFile.empty() ? "" : ", ", d.drmFile.c_str(), d.extensions.c_str());
    }
    cr::GlContext context(options);
    std::printf("EGL: %s (platform %s, EGL %s)\n", context.eglDescription().c_str(),
                context.eglPlatform().c_str(), context.eglVersion().c_str());
    std::printf("GL_VENDOR: %s\n", context.vendor().c_str());
    std::printf("GL_RENDERER: %s\n", context.renderer().c_str());
    std::printf("GL_VERSION: %s\n", context.version().c_str());
    std::printf("GL_SHADING_LANGUAGE_VERSION: %s\n", context.glslVersion().c_str());
    std::printf(
        "compute: work group size up to %d x %d x %d, %d invocations; counts up to %d x %d "
        "x %d\n",
        context.maxComputeWorkGroupSize(0), context.maxComputeWorkGroupSize(1),
        context.maxComputeWorkGroupSize(2), context.maxComputeWorkGroupInvocations(),
        context.maxComputeWorkGroupCount(0), context.maxComputeWorkGroupCount(1),
        context.maxComputeWorkGroupCount(2));
    if (!skipCompute) {
      cr::checkComputeWorks();
      std::printf("compute check: ok (smoke.comp)\n");
    }
    if (context.hasSevereDebugMessages()) {
      std::fprintf(stderr, "cuberelief_gl_probe: error: GL reported:\n%s",
                   context.describeSevereDebugMessages().c_str());
      return static_cast<int>(cr::ExitCode::Failure);
    }
    return 0;
  });
}
