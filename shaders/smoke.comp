// SPDX-License-Identifier: MIT
// The smallest useful compute shader: a context that compiles it, dispatches it and reads back the
// expected values can run compute work (cuberelief_gl_probe, tests/gl/ComputeGLTest.cpp). Each
// value is `rounds` steps of a linear congruential generator from index ^ salt, so every
// invocation's result depends on its index, the uniforms and a loop. Built after the
// "#version 450 core" prelude (gpu/cuberelief/gl/gl_program.h).

#ifndef SMOKE_LOCAL_SIZE
#define SMOKE_LOCAL_SIZE 64
#endif
layout(local_size_x = SMOKE_LOCAL_SIZE) in;

layout(std430, binding = 0) writeonly buffer SmokeOutput {
  uint smokeValues[];
};

uniform uint uCount;
uniform uint uSalt;
uniform uint uRounds;

// llvmpipe has no watchdog: the loop is bounded by a constant whatever the uniform says.
const uint kSmokeMaxRounds = 64u;

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uCount) return;
  uint h = i ^ uSalt;
  uint rounds = min(uRounds, kSmokeMaxRounds);
  for (uint r = 0u; r < rounds; ++r) h = h * 1664525u + 1013904223u;
  smokeValues[i] = h;
}
