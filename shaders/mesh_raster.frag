// SPDX-License-Identifier: MIT
// The mesh raster's per-pixel outputs, those the ray-cast render writes for a primary hit: the
// point on the triangle at the pixel center (perspective-correct interpolation puts it on the
// pixel's ray) and its distance from the eye, the normal from the level-0 normal map by hardware
// (bilinear) filtering at the fragment's uv, as the paper does, and the face's color. The depth
// test keeps the nearest fragment. Composed as mesh_raster_layout.glsl + this file.

layout(binding = kMeshNormalUnit) uniform sampler2DArray uMeshNormal;
layout(binding = kMeshColorUnit) uniform sampler2DArray uMeshColor;
layout(std430, binding = kMeshLayerBinding) readonly buffer MeshLayers {
  uvec4 meshLayers[];
};

// The maps' tiling (MapTiling in relief_gpu.h): layer l is tile l & (2^shift_slice - 1) of slice
// l >> shift_slice, tiles 2^shift_x across, uMeshMapSize texels a side.
uniform int uMeshMapSize;
uniform int uMeshTileShiftX;
uniform int uMeshTileShiftSlice;
// Representation::color: 1 with color maps; without, every face has uMeshUniformColor (linear).
uniform int uMeshColorMaps;
uniform vec3 uMeshUniformColor;

uniform vec3 uEye;
uniform float uDepthScale;  // gl_FragDepth = t * uDepthScale: linear, like the fragment path's

in vec3 vWorld;
in vec2 vUV;
flat in int vLayer;

layout(location = kMeshPositionAttachment) out vec4 outPositionT;
layout(location = kMeshNormalAttachment) out vec4 outNormal;
layout(location = kMeshColorAttachment) out vec4 outColorHit;

// Where layer `layer`'s uv lies in the tiled array: uv clamped half a texel inside the tile, which
// filters as clamp-to-edge on a layer of its own would.
vec3 meshMapCoord(vec2 uv, int layer) {
  float half_texel = 0.5 / float(uMeshMapSize);
  vec2 inside = clamp(uv, vec2(half_texel), vec2(1.0 - half_texel));
  int tile = layer & ((1 << uMeshTileShiftSlice) - 1);
  ivec2 tileXY = ivec2(tile & ((1 << uMeshTileShiftX) - 1), tile >> uMeshTileShiftX);
  vec2 tiles = vec2(ivec2(1 << uMeshTileShiftX, 1 << (uMeshTileShiftSlice - uMeshTileShiftX)));
  return vec3((vec2(tileXY) + inside) / tiles, float(layer >> uMeshTileShiftSlice));
}

void main() {
  float t = length(vWorld - uEye);
  gl_FragDepth = clamp(t * uDepthScale, 0.0, 1.0);
  // Empty texels hold the zero vector, so the filter's weighted sum is over the stored normals.
  vec3 n = texture(uMeshNormal, meshMapCoord(vUV, vLayer)).xyz * 2.0 - 1.0;
  float len = length(n);
  outPositionT = vec4(vWorld, t);
  outNormal = vec4(len > 0.0 ? n / len : vec3(0.0), 0.0);
  vec3 color = uMeshColorMaps != 0
                   ? texture(uMeshColor, meshMapCoord(vUV, int(meshLayers[vLayer].x))).rgb
                   : uMeshUniformColor;
  outColorHit = vec4(color, 1.0);
}
