// SPDX-License-Identifier: MIT
// The octahedral encoders and decoder on the GPU for a list of vectors and codes, composed after
// octahedral.glsl ("octahedral.glsl" + "octahedral_check.comp"), so a test can compare them with
// the C++ compile of the same text (tests/gl/OctahedralGLTest.cpp). Records are vec4 / uvec4 only.

layout(local_size_x = 64) in;

struct OctahedralCheckInput {
  vec4 normal;  // xyz: a vector to encode (any length but zero)
  uvec4 code;   // x: a packed code to decode
};

struct OctahedralCheckOutput {
  uvec4 codes;    // x: octPackPrecise(normal), y: octPackNearest(normal)
  vec4 decoded;   // xyz: octUnpack(code)
};

layout(std430, binding = 0) readonly buffer OctahedralCheckInputs {
  OctahedralCheckInput octInputs[];
};
layout(std430, binding = 1) writeonly buffer OctahedralCheckOutputs {
  OctahedralCheckOutput octOutputs[];
};

uniform uint uCount;

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uCount) return;
  OctahedralCheckInput record = octInputs[i];
  OctahedralCheckOutput result;
  result.codes = uvec4(octPackPrecise(record.normal.xyz), octPackNearest(record.normal.xyz), 0u, 0u);
  result.decoded = vec4(octUnpack(record.code.x), 0.0);
  octOutputs[i] = result;
}
