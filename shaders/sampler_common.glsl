// SPDX-License-Identifier: MIT
// What the GPU sampler's stages share: the mesh and face buffers, the grid uniforms, reading a
// face's projection and a vertex in the face's cell, and placing a face's image in its tile of the
// atlas. Composed after projection.glsl and sampler_layout.glsl.

layout(std430, binding = kSamplerVertexBinding) readonly buffer SamplerVertices {
  SamplerGpuVertex samplerVertices[];
};
layout(std430, binding = kSamplerTriangleBinding) readonly buffer SamplerTriangles {
  uint samplerTriangles[];
};
layout(std430, binding = kSamplerFaceBinding) readonly buffer SamplerFaces {
  SamplerGpuFace samplerFaces[];
};
layout(std430, binding = kSamplerDrawTriangleBinding) readonly buffer SamplerDrawTriangles {
  uint samplerDrawTriangles[];
};

uniform vec3 uGridLo;
uniform float uCellSize;
uniform int uMapSize;      // T
uniform ivec2 uAtlasTiles;  // tiles per row and rows of the framebuffer atlas

CellProjection samplerProjection(SamplerGpuFace f) {
  CellProjection c;
  c.kind = int(f.meta.x);
  c.domainMask = f.meta.y;
  c.origin = f.origin.xyz;
  c.axis = f.axis.xyz;
  return c;
}

// Vertex `corner` (0..2) of triangle `triangle`, cell-local in the face's cell.
vec3 samplerCellLocalVertex(SamplerGpuFace f, uint triangle, uint corner) {
  uint v = samplerTriangles[3u * triangle + corner];
  return worldToCellLocal(uGridLo, uCellSize, f.cell.xyz, samplerVertices[v].position.xyz);
}

// The atlas tile of the face at `slot`: (slot % tilesX, slot / tilesX).
vec2 samplerTile(uint slot) {
  return vec2(float(int(slot) % uAtlasTiles.x), float(int(slot) / uAtlasTiles.x));
}

// A point's image h = (u * w, v * w, w) on a face (projection.glsl facePlaneImage), in clip space:
// (tile + uv) / tiles in [0,1]^2 of the atlas, times w, to [-w, w]. Depth comes from the fragment
// shader (z = 0 is inside the clip volume for every w > 0).
vec4 samplerClipPosition(vec2 tile, vec3 h) {
  vec2 atlas = (tile * h.z + h.xy) / vec2(uAtlasTiles);
  return vec4(2.0 * atlas - vec2(h.z), 0.0, h.z);
}

// The tile's borders as clip distances, u >= 0, u <= 1, v >= 0, v <= 1 on the face, homogeneous
// (linear in clip space, so GL clips exactly at them where the map is projective).
vec4 samplerClipDistances(vec3 h) {
  return vec4(h.x, h.z - h.x, h.y, h.z - h.y);
}
