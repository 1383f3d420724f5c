// SPDX-License-Identifier: MIT
// The storage functions shaders/relief_trace.glsl needs, over the GPU copy of a Representation
// (gpu/relief_gpu.cpp uploads it; bindings and records in relief_layout.glsl). Shared by the
// compute path (relief_batch.comp) and the fragment path (relief_cells.frag). Composed after
// projection.glsl, octahedral.glsl and relief_layout.glsl, before relief_trace.glsl.
//
// The maps are array textures, or with RELIEF_MAPS_IN_BUFFERS storage buffers: on llvmpipe the
// buffers make the whole search 1.6 times faster (a texelFetch there is an address computation
// with per-texel clamping and a format conversion, a buffer read one load), with the same codes.
//
// reliefCellEntry is only declared here: the grid's table answers it in the compute path
// (reliefGridCellEntry), the cell being rasterized in the fragment path.

layout(binding = kReliefCellEntryUnit) uniform isampler3D uCellEntry;
#ifdef RELIEF_MAPS_IN_BUFFERS
layout(std430, binding = kReliefDistanceBinding) readonly buffer ReliefDistanceMap {
  uint reliefDistanceWords[];
};
layout(std430, binding = kReliefNormalBinding) readonly buffer ReliefNormalMap {
  uint reliefNormalCodes[];
};
layout(std430, binding = kReliefColorBinding) readonly buffer ReliefColorMap {
  uint reliefColorCodes[];
};
#else
layout(binding = kReliefDistanceUnit) uniform sampler2DArray uDistanceMap;
layout(binding = kReliefNormalUnit) uniform usampler2DArray uNormalMap;
layout(binding = kReliefColorUnit) uniform usampler2DArray uColorMap;
#endif

layout(std430, binding = kReliefCellBinding) readonly buffer ReliefCells {
  ReliefGpuCell reliefCells[];
};
layout(std430, binding = kReliefFaceLayersBinding) readonly buffer ReliefFaceLayers {
  uint reliefFaceLayerWords[];
};

// The relief search's parameters (ReliefParams) as uniforms.
uniform vec3 uGridLo;
uniform float uCellSize;
uniform int uGridN;
uniform int uMapSize;
uniform int uLinearSteps;
uniform int uBinarySteps;
uniform int uLayerCount;
// SurfaceRule::TwoSided as a compile-time constant, so the solid search carries no two-sided code.
#ifdef RELIEF_TWO_SIDED
const bool kReliefTwoSided = true;
#else
const bool kReliefTwoSided = false;
#endif

#ifdef RELIEF_MAPS_IN_BUFFERS
// Representation order (representation.h): layer-major, row-major. uint arithmetic: the backend
// keeps every map under 2^32 texels (it falls back to textures beyond GL's storage block size).
uint reliefTexelIndex(int layer, ivec2 texel) {
  return (uint(layer) * uint(uMapSize) + uint(texel.y)) * uint(uMapSize) + uint(texel.x);
}
#else
// Map layer l is a T x T tile of an array slice: tile l & (2^uMapTileShiftSlice - 1) of slice
// l >> uMapTileShiftSlice, tiles 2^uMapTileShiftX across. This lets a model with more domain faces
// than GL_MAX_ARRAY_TEXTURE_LAYERS (2048 on llvmpipe) fit; powers of two keep it to shifts and
// masks, and both shifts are 0 (one layer per slice) whenever the layers fit.
uniform int uMapTileShiftX;
uniform int uMapTileShiftSlice;

// unorm16 texelFetch returns code / 65535 (the normalization GL specifies for R16); the code comes
// back exactly by rounding, since adjacent codes are 1.5e-5 apart and the conversion errs by ulps.
const float kReliefUnorm16Max = 65535.0;

ivec3 reliefMapTexel(int layer, ivec2 texel) {
  int tile = layer & ((1 << uMapTileShiftSlice) - 1);
  ivec2 tileXY = ivec2(tile & ((1 << uMapTileShiftX) - 1), tile >> uMapTileShiftX);
  return ivec3(tileXY * uMapSize + texel, layer >> uMapTileShiftSlice);
}
#endif

int reliefGridCellEntry(ivec3 cell) {
  return texelFetch(uCellEntry, cell, 0).r;
}

int reliefCellEntry(ivec3 cell);

uint reliefFaceLayers(int layer) {
  return reliefFaceLayerWords[layer];
}

CellProjection reliefCellProjection(int g) {
  CellProjection p;
  p.kind = int(reliefCells[g].meta.x);
  p.domainMask = reliefCells[g].meta.y;
  p.origin = reliefCells[g].origin.xyz;
  p.axis = reliefCells[g].axis.xyz;
  return p;
}

int reliefFirstLayer(int g) {
  return int(reliefCells[g].meta.z);
}

#ifdef RELIEF_MAPS_IN_BUFFERS
uint reliefDistanceCode(int layer, ivec2 texel) {
  uint i = reliefTexelIndex(layer, texel);
  return (reliefDistanceWords[i >> 1u] >> ((i & 1u) * 16u)) & 0xffffu;
}

uint reliefNormalCode(int layer, ivec2 texel) {
  return reliefNormalCodes[reliefTexelIndex(layer, texel)];
}

uint reliefColorCode(int layer, ivec2 texel) {
  return reliefColorCodes[reliefTexelIndex(layer, texel)];
}
#else
uint reliefDistanceCode(int layer, ivec2 texel) {
  float v = texelFetch(uDistanceMap, reliefMapTexel(layer, texel), 0).r;
  return uint(v * kReliefUnorm16Max + 0.5);
}

uint reliefNormalCode(int layer, ivec2 texel) {
  return texelFetch(uNormalMap, reliefMapTexel(layer, texel), 0).r;
}

uint reliefColorCode(int layer, ivec2 texel) {
  return texelFetch(uColorMap, reliefMapTexel(layer, texel), 0).r;
}
#endif
