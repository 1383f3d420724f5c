// SPDX-License-Identifier: MIT
// Compute dispatch end to end: a shader writes a buffer, the read-back matches the CPU, and a
// dispatch GL would refuse is an error instead of silently doing nothing.
#include <gtest/gtest.h>

#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_smoke.h>
#include <cuberelief/gl/gl_util.h>
#include "gl_test_support.h"

namespace cr {
namespace {

class ComputeGLTest : public test::GlTest {};

TEST_F(ComputeGLTest, DispatchWritesABuffer) {
  // Not a multiple of the work group size (64): the last group's bounds check matters.
  constexpr uint32_t kCount = 1000, kSalt = 12345u, kRounds = 9;
  std::vector<uint32_t> got = runSmokeShader(kCount, kSalt, kRounds);
  ASSERT_EQ(got.size(), kCount);
  for (uint32_t i = 0; i < kCount; ++i)
    ASSERT_EQ(got[i], smokeValue(i, kSalt, kRounds)) << "index " << i;
}

// The shader's loop is capped at 64 rounds whatever the uniform says (llvmpipe has no watchdog).
TEST_F(ComputeGLTest, LoopBoundHoldsForAHugeUniform) {
  std::vector<uint32_t> got = runSmokeShader(64, 7u, 0xffffffffu);
  for (uint32_t i = 0; i < 64; ++i) ASSERT_EQ(got[i], smokeValue(i, 7u, 64)) << "index " << i;
}

TEST_F(ComputeGLTest, BufferReadBackLeavesTheRestUntouched) {
  GlProgram program = buildComputeProgram({"smoke.comp"});
  std::vector<uint32_t> init(200, 0xabcdef01u);
  GlBuffer buffer = GlBuffer::fromSpan(std::span<const uint32_t>(init));
  buffer.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
  program.use();
  program.setUniform("uCount", 100u);
  program.setUniform("uSalt", 0u);
  program.setUniform("uRounds", 1u);
  dispatchCompute(workGroupsFor(glm::uvec3(100, 1, 1), program.computeLocalSize()));
  std::vector<uint32_t> got = buffer.download<uint32_t>(200);
  for (uint32_t i = 0; i < 100; ++i) ASSERT_EQ(got[i], smokeValue(i, 0u, 1)) << i;
  for (uint32_t i = 100; i < 200; ++i) ASSERT_EQ(got[i], 0xabcdef01u) << i;
  // Only the tail read back, at an offset.
  std::vector<uint32_t> tail = buffer.download<uint32_t>(2, 198 * sizeof(uint32_t));
  EXPECT_EQ(tail, (std::vector<uint32_t>{0xabcdef01u, 0xabcdef01u}));
  EXPECT_THROW(buffer.download<uint32_t>(201), Error);
  EXPECT_THROW(buffer.upload(init.data(), 4, 800), Error);
}

TEST_F(ComputeGLTest, DispatchBeyondTheLimitIsAnError) {
  GlProgram program = buildComputeProgram({"smoke.comp"});
  program.use();
  const GLuint over = static_cast<GLuint>(context().maxComputeWorkGroupCount(0)) + 1;
  try {
    dispatchCompute(glm::uvec3(over, 1, 1));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Failure);
    EXPECT_NE(std::string(e.what()).find("GL_MAX_COMPUTE_WORK_GROUP_COUNT"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(workGroupsFor(glm::uvec3(65, 1, 128), glm::uvec3(64, 1, 64)), glm::uvec3(2, 1, 2));
}

}  // namespace
}  // namespace cr
