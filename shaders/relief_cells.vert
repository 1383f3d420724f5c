// SPDX-License-Identifier: MIT
// The fragment path (the paper's, section 3.5): each G cell's box is drawn as one instance of a
// 36-vertex cube, so the rasterizer finds the pixels whose rays cross the cell; relief_cells.frag
// then searches the cell. Composed as relief_layout.glsl + this file.

layout(std430, binding = kReliefCellBinding) readonly buffer ReliefCells {
  ReliefGpuCell reliefCells[];
};

uniform mat4 uViewProjection;
uniform vec3 uGridLo;
uniform float uCellSize;
uniform int uGridN;

flat out int vGrey;

// The unit cube's 12 triangles, counter-clockwise seen from outside; corner c is
// (c & 1, (c >> 1) & 1, (c >> 2) & 1).
const int kCubeCorners[36] = int[36](
    0, 4, 6, 0, 6, 2,   // -x
    1, 3, 7, 1, 7, 5,   // +x
    0, 1, 5, 0, 5, 4,   // -y
    2, 6, 7, 2, 7, 3,   // +y
    0, 2, 3, 0, 3, 1,   // -z
    4, 5, 7, 4, 7, 6);  // +z

void main() {
  vGrey = gl_InstanceID;
  int n = uGridN;
  int cell = int(reliefCells[gl_InstanceID].meta.w);
  ivec3 c = ivec3(cell % n, (cell / n) % n, cell / (n * n));
  int k = kCubeCorners[gl_VertexID];
  vec3 q = vec3(float(k & 1), float((k >> 1) & 1), float((k >> 2) & 1));
  gl_Position = uViewProjection * vec4(uGridLo + uCellSize * (vec3(c) + q), 1.0);
}
