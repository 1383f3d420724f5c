// SPDX-License-Identifier: MIT
// shaders/projection.glsl compiled twice, as C++ (src/cuberelief/cells/projection.h) and as GLSL in
// a compute shader (projection.glsl + projection_check.comp), must give the same projections: proof
// that the shared text really compiles on the GPU and that the CPU oracle describes what the GPU
// computes.
#include <iomanip>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/projection.h>
#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_util.h>
#include "gl_test_support.h"

namespace cr {
namespace {

class ProjectionGLTest : public test::GlTest {};

// The std430 records of projection_check.comp.
struct CheckInput {
  glm::vec4 point;
  glm::vec4 origin;
  glm::vec4 axis;
  glm::ivec4 kindMask;
};
struct CheckOutput {
  glm::vec4 facePointDist;
  glm::vec4 uvLineLength;
  glm::ivec4 face;
};
static_assert(sizeof(CheckInput) == 64 && sizeof(CheckOutput) == 48);

// GLSL 4.50 gives division 2.5 ulp and sqrt/length implementation-defined precision, and llvmpipe
// may fuse multiply-adds the C++ build does not; in the unit cell that is a few 1e-7 per step.
// 1e-5 (projection_test's round-trip bound) leaves an order of magnitude over that.
constexpr float kCpuGpuTol = 1e-5f;
constexpr int kRandomPointsPerConfiguration = 40;

TEST_F(ProjectionGLTest, GpuAgreesWithCpuForEveryConfiguration) {
  std::vector<CheckInput> inputs;
  std::vector<glsl::CellProjection> projections;
  for (int m = 0; m < 64; ++m) {
    glsl::CellProjection c = paperProjection(uint8_t(m));
    // The CoP / axis point (where the direction is degenerate and findLSB picks the face), the
    // cell center, and random points (reseeded per configuration).
    std::vector<glm::vec3> points = {c.origin, glm::vec3(0.5f), glm::vec3(0.1f, 0.7f, 0.3f)};
    std::mt19937 rng{uint32_t(m)};
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    for (int i = 0; i < kRandomPointsPerConfiguration; ++i)
      points.emplace_back(u01(rng), u01(rng), u01(rng));
    for (const glm::vec3& q : points) {
      CheckInput in;
      in.point = glm::vec4(q, 0.0f);
      in.origin = glm::vec4(c.origin, 0.0f);
      in.axis = glm::vec4(c.axis, 0.0f);
      in.kindMask = glm::ivec4(c.kind, int(c.domainMask), 0, 0);
      inputs.push_back(in);
      projections.push_back(c);
    }
  }
  const uint32_t count = uint32_t(inputs.size());

  GlProgram program = buildComputeProgram({"projection.glsl", "projection_check.comp"});
  GlBuffer in = GlBuffer::fromSpan(std::span<const CheckInput>(inputs));
  GlBuffer out(count * sizeof(CheckOutput));
  in.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
  out.bindBase(GL_SHADER_STORAGE_BUFFER, 1);
  program.use();
  program.setUniform("uCount", count);
  dispatchCompute(workGroupsFor(glm::uvec3(count, 1, 1), program.computeLocalSize()));
  std::vector<CheckOutput> gpu = out.download<CheckOutput>(count);

  int failures = 0;
  for (uint32_t i = 0; i < count && failures < 10; ++i) {
    const glsl::CellProjection& c = projections[i];
    glm::vec3 q(inputs[i].point);
    glsl::CellPoint cpu = glsl::projectInCell(c, q);
    const CheckOutput& g = gpu[i];
    bool ok = g.face.x == cpu.face &&
              glm::length(glm::vec3(g.facePointDist) - cpu.facePoint) <= kCpuGpuTol &&
              std::abs(g.facePointDist.w - cpu.dist) <= kCpuGpuTol &&
              glm::length(glm::vec2(g.uvLineLength) - cpu.uv) <= kCpuGpuTol &&
              std::abs(g.uvLineLength.z - cpu.lineLength) <= kCpuGpuTol;
    if (!ok) ++failures;
    EXPECT_TRUE(ok) << std::setprecision(9) << "kind " << c.kind << " domain 0x" << std::hex
                    << c.domainMask << std::dec << " q (" << q.x << ", " << q.y << ", " << q.z
                    << "): CPU face " << cpu.face << " P' (" << cpu.facePoint.x << ", "
                    << cpu.facePoint.y << ", " << cpu.facePoint.z << ") d " << cpu.dist << " L "
                    << cpu.lineLength << "; GPU face " << g.face.x << " P' (" << g.facePointDist.x
                    << ", " << g.facePointDist.y << ", " << g.facePointDist.z << ") d "
                    << g.facePointDist.w << " L " << g.uvLineLength.z;
  }
}

}  // namespace
}  // namespace cr
