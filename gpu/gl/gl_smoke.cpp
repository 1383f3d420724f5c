// SPDX-License-Identifier: MIT
#include <cuberelief/gl/gl_smoke.h>

#include <algorithm>
#include <string>

#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_util.h>
#include <cuberelief/util/error.h>

namespace cr {

namespace {
constexpr uint32_t kSmokeMaxRounds = 64;  // shaders/smoke.comp: kSmokeMaxRounds
}  // namespace

uint32_t smokeValue(uint32_t i, uint32_t salt, uint32_t rounds) {
  uint32_t h = i ^ salt;
  for (uint32_t r = 0; r < std::min(rounds, kSmokeMaxRounds); ++r) h = h * 1664525u + 1013904223u;
  return h;
}

std::vector<uint32_t> runSmokeShader(uint32_t count, uint32_t salt, uint32_t rounds) {
  GlProgram program = buildComputeProgram({"smoke.comp"});
  GlBuffer out(count * sizeof(uint32_t), nullptr, GL_DYNAMIC_STORAGE_BIT, "smoke output");
  out.clearToZero();
  out.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
  program.use();
  program.setUniform("uCount", count);
  program.setUniform("uSalt", salt);
  program.setUniform("uRounds", rounds);
  dispatchCompute(workGroupsFor(glm::uvec3(count, 1, 1), program.computeLocalSize()));
  return out.download<uint32_t>(count);
}

void checkComputeWorks(uint32_t count) {
  constexpr uint32_t kSalt = 0x9e3779b9u, kRounds = 17;
  std::vector<uint32_t> got = runSmokeShader(count, kSalt, kRounds);
  for (uint32_t i = 0; i < count; ++i)
    if (got[i] != smokeValue(i, kSalt, kRounds))
      throw Error(ExitCode::NoGL, "Compute shaders do not work: smoke.comp wrote " +
                                      std::to_string(got[i]) + " at index " + std::to_string(i) +
                                      ", expected " +
                                      std::to_string(smokeValue(i, kSalt, kRounds)) + ".");
}

}  // namespace cr
