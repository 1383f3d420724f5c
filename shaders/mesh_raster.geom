// SPDX-License-Identifier: MIT
// The triangles of one 2 x 2 group of texels (mesh_raster.vert unprojected its four corners, in
// the order (0,0), (1,0), (0,1), (1,1)): src/cuberelief/lod/reconstruct.h's rules, so that the GPU draws the CPU
// reconstruction's triangles (with or without the border groups, as both are asked). Four corners holding the crossing and
// joined along the group's four edges (continuousSurface, distance_lod.h: the jump test the levels
// are built with) give two triangles, cut along the diagonal whose triangles agree best with the
// stored normals; otherwise three corners joined pairwise give one; otherwise none.
// Composed as mesh_raster_layout.glsl + this file.

layout(lines_adjacency) in;
layout(triangle_strip, max_vertices = 4) out;

layout(std430, binding = kMeshCounterBinding) buffer MeshCounter {
  uint meshTriangles;
};

uniform mat4 uViewProjection;
uniform int uMapSize;  // the level's texels per side: the jump test's spacing is 1 / uMapSize
// 1: count the triangles drawn. Off by default: the atomic costs time on llvmpipe, so it is for
// tests and measurements.
uniform int uCountTriangles;

in vec3 cPoint[];
in vec3 cNormal[];
in vec3 cWorld[];
in vec2 cUV[];
flat in int cFull[];
flat in int cLayer[];

out vec3 vWorld;
out vec2 vUV;
flat out int vLayer;

// reconstruct.cpp's splitAgreement: how well a triangle's plane agrees with its corners' normals.
float splitAgreement(int a, int b, int c) {
  vec3 g = cross(cPoint[b] - cPoint[a], cPoint[c] - cPoint[a]);
  float len = length(g);
  if (!(len > 0.0f)) return 0.0f;
  g = g / len;
  return abs(dot(g, cNormal[a]) + dot(g, cNormal[b]) + dot(g, cNormal[c]));
}

// continuousSurface (distance_lod.h) between two corners that hold the crossing.
bool joined(int a, int b) {
  if (cFull[a] == 0 || cFull[b] == 0) return false;
  vec3 d = cPoint[b] - cPoint[a];
  return min(abs(dot(d, cNormal[a])), abs(dot(d, cNormal[b]))) <= 1.0f / float(uMapSize);
}

void emitCorner(int c) {
  vWorld = cWorld[c];
  vUV = cUV[c];
  vLayer = cLayer[c];
  gl_Position = uViewProjection * vec4(cWorld[c], 1.0);
  EmitVertex();
}

void main() {
  int full = cFull[0] + cFull[1] + cFull[2] + cFull[3];
  if (full < 3) return;
  bool j01 = joined(0, 1), j02 = joined(0, 2), j13 = joined(1, 3), j23 = joined(2, 3);
  if (full == 4 && j01 && j02 && j13 && j23) {
    float a = splitAgreement(0, 1, 3) + splitAgreement(0, 3, 2);  // diagonal 0-3
    float b = splitAgreement(0, 1, 2) + splitAgreement(1, 3, 2);  // diagonal 1-2
    // As strips: 1, 3, 0, 2 is (1, 3, 0) and (3, 0, 2); 0, 1, 2, 3 is (0, 1, 2) and (1, 2, 3).
    if (b > a) {
      emitCorner(0); emitCorner(1); emitCorner(2); emitCorner(3);
    } else {
      emitCorner(1); emitCorner(3); emitCorner(0); emitCorner(2);
    }
    if (uCountTriangles != 0) atomicAdd(meshTriangles, 2u);
    return;
  }
  // One triangle of three corners joined pairwise, the first in reconstruct.cpp's order (omitting
  // corner 0, 1, 2, then 3, the rest taken around the group 0, 1, 3, 2).
  bool j03 = joined(0, 3), j12 = joined(1, 2);
  ivec3 t = ivec3(-1);
  if (j13 && j23 && j12)
    t = ivec3(1, 3, 2);
  else if (j03 && j23 && j02)
    t = ivec3(0, 3, 2);
  else if (j01 && j13 && j03)
    t = ivec3(0, 1, 3);
  else if (j01 && j12 && j02)
    t = ivec3(0, 1, 2);
  if (t.x < 0) return;
  emitCorner(t.x); emitCorner(t.y); emitCorner(t.z);
  if (uCountTriangles != 0) atomicAdd(meshTriangles, 1u);
}
