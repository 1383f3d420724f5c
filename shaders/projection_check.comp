// SPDX-License-Identifier: MIT
// projectInCell on the GPU for a list of (projection, point) pairs, composed after projection.glsl
// ("projection.glsl" + "projection_check.comp"), so a test can compare every field with the C++
// compile of the same text (tests/gl/ProjectionGLTest.cpp). Records are vec4 / ivec4 only, so the
// std430 layout is the obvious one on both sides (64 and 48 bytes).

layout(local_size_x = 64) in;

struct ProjectionCheckInput {
  vec4 point;       // xyz: cell-local point
  vec4 origin;      // xyz: CellProjection.origin
  vec4 axis;        // xyz: CellProjection.axis
  ivec4 kindMask;   // x: kind, y: domainMask
};

struct ProjectionCheckOutput {
  vec4 facePointDist;    // xyz: facePoint, w: dist
  vec4 uvLineLength;     // xy: uv, z: lineLength
  ivec4 face;            // x: face
};

layout(std430, binding = 0) readonly buffer ProjectionCheckInputs {
  ProjectionCheckInput checkInputs[];
};
layout(std430, binding = 1) writeonly buffer ProjectionCheckOutputs {
  ProjectionCheckOutput checkOutputs[];
};

uniform uint uCount;

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uCount) return;
  ProjectionCheckInput record = checkInputs[i];
  CellProjection c;
  c.kind = record.kindMask.x;
  c.domainMask = uint(record.kindMask.y);
  c.origin = record.origin.xyz;
  c.axis = record.axis.xyz;
  CellPoint p = projectInCell(c, record.point.xyz);
  ProjectionCheckOutput result;
  result.facePointDist = vec4(p.facePoint, p.dist);
  result.uvLineLength = vec4(p.uv, p.lineLength, 0.0);
  result.face = ivec4(p.face, 0, 0, 0);
  checkOutputs[i] = result;
}
