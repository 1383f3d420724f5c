// SPDX-License-Identifier: MIT
// The headless context: what it reports, both EGL paths (device platform and surfaceless), device
// choice by environment, two contexts sharing a display, and the KHR_debug record.
#include <iostream>
#include <string>

#include <gtest/gtest.h>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gl/gl_smoke.h>
#include "gl_test_support.h"

namespace cr {
namespace {

using test::ScopedEnv;

class ContextGLTest : public test::GlTest {};

// Tests that make their own contexts (other platforms, devices, options).
class EglPlatformGLTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::glOptional()) return;
    try {
      GlContext probe;
    } catch (const Error& e) {
      if (e.code() == ExitCode::NoGL) GTEST_SKIP() << e.what();
    }
  }
};

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST_F(ContextGLTest, IsADebugGl45CoreContext) {
  std::cout << "GL_RENDERER: " << context().renderer() << "\nGL_VERSION: " << context().version()
            << "\nEGL: " << context().eglDescription() << " (" << context().eglPlatform()
            << ", EGL " << context().eglVersion() << ")\n";
  RecordProperty("GL_RENDERER", context().renderer());
  RecordProperty("GL_VERSION", context().version());
  EXPECT_FALSE(context().renderer().empty());
  EXPECT_FALSE(context().version().empty());
  EXPECT_FALSE(context().glslVersion().empty());
  GLint major = 0, minor = 0, profile = 0, flags = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  glGetIntegerv(GL_CONTEXT_FLAGS, &flags);
  EXPECT_GE(major * 10 + minor, 45) << context().version();
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT);
  EXPECT_TRUE(flags & GL_CONTEXT_FLAG_DEBUG_BIT);
  EXPECT_TRUE(context().debug());
  EXPECT_TRUE(context().eglPlatform() == "device" || context().eglPlatform() == "surfaceless")
      << context().eglPlatform();
  // GL 4.3 guarantees a work group of at least 1024 x 1024 x 64 and 1024 invocations.
  EXPECT_GE(context().maxComputeWorkGroupInvocations(), 1024);
  EXPECT_GE(context().maxComputeWorkGroupSize(2), 64);
}

TEST_F(EglPlatformGLTest, SurfacelessPlatformGivesAContext) {
  if (!contains(eglClientExtensions(), "EGL_MESA_platform_surfaceless"))
    GTEST_SKIP() << "EGL has no EGL_MESA_platform_surfaceless (not Mesa)";
  GlOptions options;
  options.device = kGlDeviceSurfaceless;
  options.debug = true;
  GlContext context(options);
  EXPECT_EQ(context.eglPlatform(), "surfaceless");
  EXPECT_EQ(context.eglDeviceIndex(), -1);
  checkComputeWorks(256);
  EXPECT_FALSE(context.hasSevereDebugMessages()) << context.describeSevereDebugMessages();
}

// Every listed device is tried: on Mesa without a GPU that is llvmpipe's software device, which
// must work; on a GPU machine at least one device must.
TEST_F(EglPlatformGLTest, DevicePlatformGivesAContext) {
  if (!contains(eglClientExtensions(), "EGL_EXT_platform_device"))
    GTEST_SKIP() << "EGL has no EGL_EXT_platform_device";
  std::vector<EglDeviceInfo> devices = listEglDevices();
  if (devices.empty()) GTEST_SKIP() << "EGL lists no device";
  int working = 0;
  for (const EglDeviceInfo& d : devices) {
    GlOptions options;
    options.device = d.index;
    options.debug = true;
    try {
      GlContext context(options);
      EXPECT_EQ(context.eglPlatform(), "device");
      EXPECT_EQ(context.eglDeviceIndex(), d.index);
      checkComputeWorks(256);
      std::cout << "EGL device " << d.index << (d.software ? " (software)" : " (hardware)") << ": "
                << context.renderer() << "\n";
      EXPECT_FALSE(context.hasSevereDebugMessages()) << context.describeSevereDebugMessages();
      ++working;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::NoGL) << e.what();
      std::cout << "EGL device " << d.index << ": " << e.what() << "\n";
    }
  }
  EXPECT_GE(working, 1);
}

// The automatic choice prefers hardware; here (no GPU) it must still find a working path.
TEST_F(EglPlatformGLTest, AutomaticChoicePrefersHardware) {
  ScopedEnv env(kGlDeviceEnvVar, std::nullopt);
  GlContext context;
  bool anyHardware = false;
  for (const EglDeviceInfo& d : listEglDevices()) anyHardware = anyHardware || !d.software;
  if (anyHardware && context.eglPlatform() == "device") {
    for (const EglDeviceInfo& d : listEglDevices()) {
      if (d.index == context.eglDeviceIndex()) {
        EXPECT_FALSE(d.software) << d.extensions;
      }
    }
  }
  EXPECT_FALSE(context.renderer().empty());
}

// eglTerminate would end every context of a display; two contexts on the same device share one.
TEST_F(EglPlatformGLTest, SecondContextOnTheSameDisplayCanGoFirst) {
  GlContext first;
  {
    GlContext second;
    EXPECT_EQ(second.eglDescription(), first.eglDescription());
    checkComputeWorks(64);
  }
  first.makeCurrent();
  checkComputeWorks(64);
}

TEST_F(EglPlatformGLTest, EnvironmentVariablePicksTheDevice) {
  if (contains(eglClientExtensions(), "EGL_MESA_platform_surfaceless")) {
    ScopedEnv env(kGlDeviceEnvVar, "surfaceless");
    GlContext context;
    EXPECT_EQ(context.eglPlatform(), "surfaceless");
  }
  if (!listEglDevices().empty()) {
    ScopedEnv env(kGlDeviceEnvVar, "0");
    GlContext context;
    EXPECT_EQ(context.eglPlatform(), "device");
    EXPECT_EQ(context.eglDeviceIndex(), 0);
  }
  // An explicit option wins over the environment.
  {
    ScopedEnv env(kGlDeviceEnvVar, "999");
    try {
      GlContext context;
      ADD_FAILURE() << "EGL device 999 gave a context";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::NoGL);
      EXPECT_TRUE(contains(e.what(), "EGL device 999")) << e.what();
    }
    GlOptions options;
    options.device = listEglDevices().empty() ? kGlDeviceSurfaceless : 0;
    EXPECT_NO_THROW(GlContext{options});
  }
  {
    ScopedEnv env(kGlDeviceEnvVar, "first-gpu");
    try {
      GlContext context;
      ADD_FAILURE() << "a bad " << kGlDeviceEnvVar << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::Usage);
      EXPECT_TRUE(contains(e.what(), "first-gpu")) << e.what();
    }
  }
}

TEST_F(ContextGLTest, DebugCallbackCatchesAGlError) {
  EXPECT_FALSE(context().hasSevereDebugMessages());
  glBindBuffer(0xDEAD, 0);  // not a buffer target: GL_INVALID_ENUM
  EXPECT_TRUE(context().hasSevereDebugMessages());
  std::vector<GlDebugMessage> messages = takeDeliberateErrors();
  bool sawError = false;
  for (const GlDebugMessage& m : messages) {
    std::cout << "KHR_debug: " << m.describe() << "\n";
    sawError = sawError || (m.type == GL_DEBUG_TYPE_ERROR && m.severe());
  }
  EXPECT_TRUE(sawError);
  // Taken: the fixture's check at the end sees a clean record.
  EXPECT_FALSE(context().hasSevereDebugMessages());
  EXPECT_TRUE(context().debugMessages().empty());
}

TEST_F(ContextGLTest, CheckGlErrorThrowsOnAnError) {
  EXPECT_NO_THROW(checkGlError("a clean state"));
  glBindBuffer(0xDEAD, 0);
  try {
    checkGlError("the bogus bind");
    ADD_FAILURE() << "no error reported";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Failure);
    EXPECT_TRUE(contains(e.what(), "the bogus bind")) << e.what();
    EXPECT_TRUE(contains(e.what(), "GL_INVALID_ENUM")) << e.what();
  }
  takeDeliberateErrors();
}

}  // namespace
}  // namespace cr
