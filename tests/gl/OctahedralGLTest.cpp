// SPDX-License-Identifier: MIT
// shaders/octahedral.glsl compiled twice, as C++ (src/cuberelief/cells/octahedral.h) and as GLSL in
// a compute shader (octahedral.glsl + octahedral_check.comp): the GPU must decode the codes
// construction writes to the same vectors, and its encoders must stay within the encoding's error
// bound.
#include <cmath>
#include <iomanip>
#include <random>

#include <gtest/gtest.h>

#include <cuberelief/cells/octahedral.h>
#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_util.h>
#include "gl_test_support.h"

namespace cr {
namespace {

class OctahedralGLTest : public test::GlTest {};

struct CheckInput {
  glm::vec4 normal;
  glm::uvec4 code;
};
struct CheckOutput {
  glm::uvec4 codes;
  glm::vec4 decoded;
};
static_assert(sizeof(CheckInput) == 32 && sizeof(CheckOutput) == 32);

// GLSL 4.50 allows 2.5 ulp divisions and an implementation-defined sqrt; on unit vectors that is a
// few 1e-7 per component, so decodes agree to 1e-6. Encoders may then pick a neighbouring code
// where two candidates are within that much of each other: both are within the error bound.
constexpr float kDecodeTol = 1e-6f;

double angleBetween(glm::dvec3 a, glm::dvec3 b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

TEST_F(OctahedralGLTest, GpuAgreesWithCpu) {
  std::vector<CheckInput> inputs;
  std::mt19937 rng{11};
  std::normal_distribution<float> g;
  const glm::vec3 fixed[] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},   {0, -1, 0},         {0, 0, 1},
                             {0, 0, -1}, {1, 1, 1},  {-1, 2, -3}, {0.5f, -0.5f, 0.0f}};
  for (const glm::vec3& n : fixed) inputs.push_back({glm::vec4(n, 0.0f), glm::uvec4(rng())});
  for (int k = 0; k < 4096; ++k)
    inputs.push_back({glm::vec4(g(rng), g(rng), g(rng), 0.0f), glm::uvec4(rng())});
  const uint32_t count = uint32_t(inputs.size());

  GlProgram program = buildComputeProgram({"octahedral.glsl", "octahedral_check.comp"});
  GlBuffer in = GlBuffer::fromSpan(std::span<const CheckInput>(inputs));
  GlBuffer out(count * sizeof(CheckOutput));
  in.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
  out.bindBase(GL_SHADER_STORAGE_BUFFER, 1);
  program.use();
  program.setUniform("uCount", count);
  dispatchCompute(workGroupsFor(glm::uvec3(count, 1, 1), program.computeLocalSize()));
  const std::vector<CheckOutput> gpu = out.download<CheckOutput>(count);

  int failures = 0;
  for (uint32_t i = 0; i < count && failures < 10; ++i) {
    const glm::vec3 n(inputs[i].normal);
    const glm::dvec3 unit = glm::normalize(glm::dvec3(n));
    const glm::vec3 cpuDecoded = glsl::octUnpack(inputs[i].code.x);
    const glm::vec3 gpuDecoded(gpu[i].decoded);
    const double precise = angleBetween(glm::dvec3(glsl::octUnpack(gpu[i].codes.x)), unit);
    const double nearest = angleBetween(glm::dvec3(glsl::octUnpack(gpu[i].codes.y)), unit);
    const bool ok = glm::length(gpuDecoded - cpuDecoded) <= kDecodeTol &&
                    precise <= kOctahedralMaxAngle && nearest <= kOctahedralMaxAngle;
    if (!ok) ++failures;
    EXPECT_TRUE(ok) << std::setprecision(9) << "normal (" << n.x << ", " << n.y << ", " << n.z
                    << ") code 0x" << std::hex << inputs[i].code.x << std::dec << ": CPU decode ("
                    << cpuDecoded.x << ", " << cpuDecoded.y << ", " << cpuDecoded.z
                    << ") GPU decode (" << gpuDecoded.x << ", " << gpuDecoded.y << ", "
                    << gpuDecoded.z << "); GPU precise code error " << precise << " rad, nearest "
                    << nearest << " rad";
  }
}

}  // namespace
}  // namespace cr
