// SPDX-License-Identifier: MIT
// cuberelief_gl_probe as a child process: it reports the context, and every way of having no GL
// (no EGL vendor, a device that does not exist) ends with exit code 4 (NoGL) and a message that
// says so, never a crash. The environment is the child's own, so these cases need no GL here.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include <gtest/gtest.h>

#include <cuberelief/util/error.h>

namespace cr {
namespace {

struct ChildResult {
  int exitCode = -1;   // -1 when it did not exit normally
  std::string output;  // stdout and stderr
};

// `env` runs the probe with the given assignments; `-u` keeps a developer's CUBERELIEF_GL_DEVICE
// from changing what the test means.
ChildResult runProbe(const std::string& envAssignments, const std::string& args = "") {
  std::string command = "env -u CUBERELIEF_GL_DEVICE " + envAssignments + " '" +
                        CUBERELIEF_GL_PROBE + "' " + args + " 2>&1";
  ChildResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  int status = pclose(pipe);
  if (WIFEXITED(status)) r.exitCode = WEXITSTATUS(status);
  return r;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

constexpr int kNoGL = static_cast<int>(ExitCode::NoGL);

TEST(ProbeGLTest, NoEglVendorIsExitCodeNoGL) {
  // GLVND then loads no vendor library: EGL exists and offers nothing.
  ChildResult r = runProbe("__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent");
  EXPECT_EQ(r.exitCode, kNoGL) << r.output;
  EXPECT_TRUE(contains(r.output, "cuberelief_gl_probe: error: No OpenGL")) << r.output;
  EXPECT_FALSE(contains(r.output, "GL_RENDERER")) << r.output;
}

// CUBERELIEF_GL_OPTIONAL=1 (tests/gl/gl_test_support.h) and a probe that finds no GL: skip the
// tests that need a working EGL.
bool skipWithoutGl() {
  const char* optional = std::getenv("CUBERELIEF_GL_OPTIONAL");
  return optional != nullptr && std::string(optional) == "1" &&
         runProbe("", "--no-compute").exitCode == kNoGL;
}

TEST(ProbeGLTest, MissingDeviceIsExitCodeNoGL) {
  if (skipWithoutGl()) GTEST_SKIP() << "no GL here";
  ChildResult r = runProbe("CUBERELIEF_GL_DEVICE=999");
  EXPECT_EQ(r.exitCode, kNoGL) << r.output;
  EXPECT_TRUE(contains(r.output, "EGL device 999")) << r.output;
  r = runProbe("", "--gl-device 999");
  EXPECT_EQ(r.exitCode, kNoGL) << r.output;
}

TEST(ProbeGLTest, BadDeviceValueIsAUsageError) {
  ChildResult r = runProbe("CUBERELIEF_GL_DEVICE=gpu0");
  EXPECT_EQ(r.exitCode, static_cast<int>(ExitCode::Usage)) << r.output;
  EXPECT_TRUE(contains(r.output, "CUBERELIEF_GL_DEVICE='gpu0'")) << r.output;
}

TEST(ProbeGLTest, ReportsRendererAndVersion) {
  if (skipWithoutGl()) GTEST_SKIP() << "no GL here";
  ChildResult r = runProbe("", "--list --debug");
  std::cout << r.output;
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "GL_RENDERER: ")) << r.output;
  EXPECT_TRUE(contains(r.output, "GL_VERSION: ")) << r.output;
  EXPECT_TRUE(contains(r.output, "compute check: ok")) << r.output;
}

}  // namespace
}  // namespace cr
