// SPDX-License-Identifier: MIT
// Waits on the GPU: a fence signals after the work, a fence that is not reached in time is an
// error (not a hang), and GL_TIME_ELAPSED timers measure it. The slow work is a full-screen draw
// with a (bounded) loop per pixel: llvmpipe runs a compute dispatch inside glDispatchCompute, but
// rasterizes draws on its own threads after the flush, so only a draw can still be running when
// the fence is asked.
#include <algorithm>
#include <chrono>
#include <iostream>

#include <gtest/gtest.h>

#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_smoke.h>
#include <cuberelief/gl/gl_util.h>
#include "gl_test_support.h"

namespace cr {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

class SyncGLTest : public test::GlTest {};

constexpr int kTargetSize = 256;
// How long the slow draw should take: far over the 1 ms the timeout test allows, far under the
// test's ctest timeout.
constexpr double kSlowDrawSeconds = 0.3;

// A full-screen triangle whose fragments each run `iterations` steps of a loop (capped at
// kMaxIterations in the shader, so even a wrong uniform ends).
class SlowDraw {
 public:
  SlowDraw() {
    ShaderStage vertex{GL_VERTEX_SHADER,
                       {{"slow.vert",
                         "void main() {\n"
                         "  vec2 p = vec2((gl_VertexID & 1) * 4 - 1, (gl_VertexID & 2) * 2 - 1);\n"
                         "  gl_Position = vec4(p, 0.0, 1.0);\n"
                         "}\n"}}};
    ShaderStage fragment{GL_FRAGMENT_SHADER,
                         {{"slow.frag",
                           "uniform int uIterations;\n"
                           "const int kMaxIterations = 1 << 20;\n"
                           "layout(location = 0) out vec4 color;\n"
                           "void main() {\n"
                           "  float x = gl_FragCoord.x * 1e-3;\n"
                           "  int n = min(uIterations, kMaxIterations);\n"
                           "  for (int i = 0; i < n; ++i) x = fract(sin(x) * 43758.5453 + 0.1);\n"
                           "  color = vec4(x, 0.0, 0.0, 1.0);\n"
                           "}\n"}}};
    program_ = buildProgram("slow draw", {vertex, fragment});
    target_ = GlTexture::create2D(GL_RGBA8, kTargetSize, kTargetSize);
    glCreateFramebuffers(1, &fbo_);
    glNamedFramebufferTexture(fbo_, GL_COLOR_ATTACHMENT0, target_.id(), 0);
    glCreateVertexArrays(1, &vao_);
  }
  ~SlowDraw() {
    glDeleteVertexArrays(1, &vao_);
    glDeleteFramebuffers(1, &fbo_);
  }
  SlowDraw(const SlowDraw&) = delete;
  SlowDraw& operator=(const SlowDraw&) = delete;

  void issue(int iterations) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, kTargetSize, kTargetSize);
    glBindVertexArray(vao_);
    program_.use();
    program_.setUniform("uIterations", iterations);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }

  // Iterations for a draw of about `seconds` on this machine, found by timing growing draws
  // (llvmpipe and a large GPU differ by four orders of magnitude).
  int calibrate(double seconds) {
    // The first draw also compiles the shader variant (llvmpipe JITs at draw time): not timed.
    issue(1);
    finishGpuWork("a warm-up draw");
    int iterations = 16;
    for (;;) {
      auto start = Clock::now();
      issue(iterations);
      finishGpuWork("a calibration draw");
      double t = std::chrono::duration<double>(Clock::now() - start).count();
      if (t > 0.02 || iterations >= (1 << 20)) {
        double scaled = iterations * seconds / std::max(t, 1e-6);
        return static_cast<int>(std::clamp(scaled, 1.0, double(1 << 20)));
      }
      iterations *= 4;
    }
  }

 private:
  GlProgram program_;
  GlTexture target_;
  GLuint fbo_ = 0, vao_ = 0;
};

TEST_F(SyncGLTest, FenceSignalsAfterTheWork) {
  runSmokeShader(256, 1u, 1u);
  GlFence fence;
  EXPECT_EQ(fence.waitFor(10s), FenceStatus::Signaled);
  EXPECT_TRUE(fence.signaled());
  EXPECT_NO_THROW(fence.wait("nothing left"));
  EXPECT_NO_THROW(finishGpuWork("nothing left"));
}

TEST_F(SyncGLTest, FenceTimeoutIsAnErrorNotAHang) {
  SlowDraw draw;
  int iterations = draw.calibrate(kSlowDrawSeconds);
  draw.issue(iterations);
  GlFence fence;
  EXPECT_FALSE(fence.signaled());
  EXPECT_EQ(fence.waitFor(0ns), FenceStatus::TimedOut);
  auto start = Clock::now();
  try {
    fence.wait("the slow draw", 1ms);
    ADD_FAILURE() << "a " << kSlowDrawSeconds << " s draw finished within 1 ms";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Failure);
    EXPECT_NE(std::string(e.what()).find("did not finish the slow draw within"), std::string::npos)
        << e.what();
  }
  // The timeout is kept: the 1 ms wait returned while the draw was still running.
  EXPECT_FALSE(fence.signaled());
  // The work is bounded, so a long wait sees it end.
  EXPECT_EQ(fence.waitFor(60s), FenceStatus::Signaled);
  std::cout << "slow draw of " << iterations
            << " iterations: " << std::chrono::duration<double>(Clock::now() - start).count()
            << " s\n";
}

TEST_F(SyncGLTest, TimerQueryMeasuresGpuTime) {
  SlowDraw draw;
  int iterations = draw.calibrate(0.05);
  GlTimerQuery timer;
  EXPECT_FALSE(timer.tryResult().has_value());
  EXPECT_THROW(timer.result(), Error);  // never begun
  {
    GlTimerScope scope(timer);
    draw.issue(iterations);
  }
  double ms = timer.milliseconds();
  std::cout << "slow draw of " << iterations << " iterations: " << ms << " ms GPU time\n";
  EXPECT_GT(ms, 0.0);
  EXPECT_LT(ms, 60000.0);
  EXPECT_TRUE(timer.tryResult().has_value());
}

}  // namespace
}  // namespace cr
