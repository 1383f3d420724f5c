// SPDX-License-Identifier: MIT
// A compute check small enough to run at every start: shaders/smoke.comp writes a buffer, and the
// values are compared with the same arithmetic on the CPU. Used by cuberelief_gl_probe and the GL
// tests; needs a current context.
#pragma once
#include <cstdint>
#include <vector>

namespace cr {

// What smoke.comp writes at index i: `rounds` (at most 64) LCG steps from i ^ salt.
uint32_t smokeValue(uint32_t i, uint32_t salt, uint32_t rounds);

// Dispatches smoke.comp over `count` values and reads them back (fence with the default timeout).
std::vector<uint32_t> runSmokeShader(uint32_t count, uint32_t salt, uint32_t rounds);

// runSmokeShader compared with smokeValue; throws cr::Error(ExitCode::NoGL) naming the first wrong
// value, since a context whose compute shaders compute wrong values is no usable context.
void checkComputeWorks(uint32_t count = 4096);

}  // namespace cr
