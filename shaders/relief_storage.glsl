// SPDX-License-Identifier: MIT
// The storage functions shaders/relief_trace.glsl needs, over the GPU copy of a Representation
// (gpu/relief_gpu.cpp uploads it; bindings and records in relief_layout.glsl). Shared by the
// compute path (relief_batch.comp) and the fragment path (relief_cells.frag). Composed after
// projection.glsl, octahedral.glsl and relief_layout.glsl, before relief_trace.glsl.
//
// The maps are array textures, or with RELIEF_MAPS_IN_BUFFERS buffer textures over plain buffers:
// on llvmpipe those make the search faster (a 2D array fetch computes and clamps a 3D address and
// converts a format, a buffer texture fetch reads an element), with the same codes.
//
// reliefCellEntry is only declared here: the grid's table answers it in the compute path
// (reliefGridCellEntry), the cell being rasterized in the fragment path.

layout(binding = kReliefCellEntryUnit) uniform isampler3D uCellEntry;
#ifdef RELIEF_MAPS_IN_BUFFERS
layout(binding = kReliefDistanceUnit) uniform usamplerBuffer uDistanceCodes;
layout(binding = kReliefNormalUnit) uniform usamplerBuffer uNormalCodes;
layout(binding = kReliefColorUnit) uniform usamplerBuffer uColorCodes;
#else
layout(binding = kReliefDistanceUnit) uniform sampler2DArray uDistanceMap;
layout(binding = kReliefNormalUnit) uniform usampler2DArray uNormalMap;
layout(binding = kReliefColorUnit) uniform usampler2DArray uColorMap;
#endif
layout(binding = kReliefCellRecordUnit) uniform usamplerBuffer uCellRecords;
layout(binding = kReliefFaceLayersUnit) uniform usamplerBuffer uFaceLayers;
layout(binding = kReliefSkipEntryUnit) uniform isamplerBuffer uSkipEntries;
layout(binding = kReliefSubcellUnit) uniform usamplerBuffer uSubcellCodes;
layout(binding = kReliefStatusUnit) uniform usamplerBuffer uStatusBits;

// The relief search's parameters (ReliefParams) as uniforms.
uniform vec3 uGridLo;
uniform float uCellSize;
uniform int uGridN;
uniform int uMapSize;
uniform int uLinearSteps;
uniform int uBinarySteps;
uniform int uLayerCount;
uniform int uSubcells;
// Representation::color: 1 with color maps; without, every crossing has uUniformColor.
uniform int uColorMaps;
uniform uint uUniformColor;
// SurfaceRule::TwoSided as a compile-time constant, so the solid search carries no two-sided code.
#ifdef RELIEF_TWO_SIDED
const bool kReliefTwoSided = true;
#else
const bool kReliefTwoSided = false;
#endif
// ReliefParams.raysFromOutside as a compile-time constant: the program for batches whose rays all
// start outside the grid carries no start rule.
#ifdef RELIEF_RAYS_FROM_OUTSIDE
const bool kReliefRaysFromOutside = true;
#else
const bool kReliefRaysFromOutside = false;
#endif

#ifdef RELIEF_MAPS_IN_BUFFERS
// Representation order (representation.h): layer-major, row-major. The backend keeps every map
// within GL_MAX_TEXTURE_BUFFER_SIZE texels (it falls back to textures beyond), so under 2^31.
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

// Texel (layer, texel) of the first layer in Representation order: bit t of the status words.
bool reliefFacePointInside(int layer, ivec2 texel) {
  uint t = (uint(layer) * uint(uMapSize) + uint(texel.y)) * uint(uMapSize) + uint(texel.x);
  return ((texelFetch(uStatusBits, int(t >> 5u)).r >> (t & 31u)) & 1u) != 0u;
}

int reliefGridCellEntry(ivec3 cell) {
  return texelFetch(uCellEntry, cell, 0).r;
}

int reliefCellEntry(ivec3 cell);
int reliefSkipEntry(ivec3 cell);

int reliefGridSkipEntry(ivec3 cell) {
  return texelFetch(uSkipEntries, cell.x + uGridN * (cell.y + uGridN * cell.z)).r;
}

uint reliefSubcellCode(int g, int sub) {
  return texelFetch(uSubcellCodes, g * (uSubcells * uSubcells * uSubcells) + sub).r;
}

uint reliefFaceLayers(int layer) {
  return texelFetch(uFaceLayers, layer).r;
}

CellProjection reliefCellProjection(int g) {
  uvec4 meta = texelFetch(uCellRecords, 3 * g + 2);
  CellProjection p;
  p.kind = int(meta.x);
  p.domainMask = meta.y;
  p.origin = uintBitsToFloat(texelFetch(uCellRecords, 3 * g).xyz);
  p.axis = uintBitsToFloat(texelFetch(uCellRecords, 3 * g + 1).xyz);
  return p;
}

int reliefFirstLayer(int g) {
  return int(texelFetch(uCellRecords, 3 * g + 2).z);
}

// The G cell's grid cell, as (i, j, k).
ivec3 reliefGreyCell(int g) {
  int cell = int(texelFetch(uCellRecords, 3 * g + 2).w);
  return ivec3(cell % uGridN, (cell / uGridN) % uGridN, cell / (uGridN * uGridN));
}

#ifdef RELIEF_MAPS_IN_BUFFERS
uint reliefDistanceCode(int layer, ivec2 texel) {
  return texelFetch(uDistanceCodes, int(reliefTexelIndex(layer, texel))).r;
}

uint reliefNormalCode(int layer, ivec2 texel) {
  return texelFetch(uNormalCodes, int(reliefTexelIndex(layer, texel))).r;
}

uvec4 reliefDistanceQuad(int layer, ivec2 a) {
  int i = int(reliefTexelIndex(layer, a));
  return uvec4(texelFetch(uDistanceCodes, i).r, texelFetch(uDistanceCodes, i + 1).r,
               texelFetch(uDistanceCodes, i + uMapSize).r,
               texelFetch(uDistanceCodes, i + uMapSize + 1).r);
}

uint reliefColorCode(int layer, ivec2 texel) {
  if (uColorMaps == 0) return uUniformColor;
  return texelFetch(uColorCodes, int(reliefTexelIndex(layer, texel))).r;
}
#else
uint reliefDistanceCode(int layer, ivec2 texel) {
  float v = texelFetch(uDistanceMap, reliefMapTexel(layer, texel), 0).r;
  return uint(v * kReliefUnorm16Max + 0.5);
}

uint reliefNormalCode(int layer, ivec2 texel) {
  return texelFetch(uNormalMap, reliefMapTexel(layer, texel), 0).r;
}

uvec4 reliefDistanceQuad(int layer, ivec2 a) {
  return uvec4(reliefDistanceCode(layer, a), reliefDistanceCode(layer, a + ivec2(1, 0)),
               reliefDistanceCode(layer, a + ivec2(0, 1)), reliefDistanceCode(layer, a + ivec2(1, 1)));
}

uint reliefColorCode(int layer, ivec2 texel) {
  if (uColorMaps == 0) return uUniformColor;
  return texelFetch(uColorMap, reliefMapTexel(layer, texel), 0).r;
}
#endif
