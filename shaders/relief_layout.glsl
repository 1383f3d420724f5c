// SPDX-License-Identifier: MIT
// The relief backend's GPU interface, written once for C++ (gpu/cuberelief/gpu/relief_gpu_layout.h includes it
// through glsl_compat.h and checks the struct sizes) and GLSL (composed before the relief shaders):
// binding points, texture and image units, and the std430 records of the storage buffers. Records
// are vec4 / uvec4 only, so their std430 layout is the C++ one (16-byte members, no padding rules
// to get wrong); ReliefGLTest checks the offsets the driver reports against the C++ ones.

// Shader storage buffer bindings.
const int kReliefRayBinding = 0;   // ReliefGpuRay[], one per ray of the batch
const int kReliefHitBinding = 1;   // ReliefGpuHit[], written by the compute path
const int kReliefCellBinding = 2;  // ReliefGpuCell[], one per G cell, in G-index order (the
                                   // fragment path's boxes; the search reads kReliefCellRecordUnit)

// Texture units (texelFetch only; every texture is single-level, NEAREST). The maps are 2D array
// textures, or with RELIEF_MAPS_IN_BUFFERS buffer textures over buffers in Representation order
// (layer-major, row-major texels): distance and normal GL_R16UI, color GL_R32UI. A texelFetch from
// a buffer texture is cheaper than a storage-buffer load on llvmpipe (one gathered fetch against a
// loop over the lanes: results/bench/README.md), and costs the same on a GPU.
const int kReliefCellEntryUnit = 0;  // isampler3D, GL_R32I, N^3: G index, -1 (W) or -2 (B)
const int kReliefDistanceUnit = 1;   // sampler2DArray GL_R16 (unorm16 codes) / usamplerBuffer
const int kReliefNormalUnit = 2;     // usampler2DArray / usamplerBuffer, GL_R16UI (octahedral)
const int kReliefColorUnit = 3;      // usampler2DArray / usamplerBuffer, GL_R32UI (RGB8 sRGB, R
                                     // in the low byte); one texel, unread, without color maps
// Buffer textures whatever the maps' storage:
const int kReliefCellRecordUnit = 8;  // usamplerBuffer GL_RGBA32UI over kReliefCellBinding's
                                      // buffer: ReliefGpuCell g is texels 3g .. 3g + 2
const int kReliefFaceLayersUnit = 9;  // usamplerBuffer GL_R32UI, per domain face: packFaceLayers
                                      // (representation.h)
const int kReliefSkipEntryUnit = 10;  // isamplerBuffer GL_R32I, per grid cell: the skip search's
                                      // entry (src/cuberelief/search/skip_grid.h)
const int kReliefSubcellUnit = 11;    // usamplerBuffer GL_R8UI, per G cell B^3 sub-cell codes
const int kReliefStatusUnit = 12;     // usamplerBuffer GL_R32UI: the face point status, a bit per
                                      // first-layer texel (representation.h statusBit)

// Image units of the fragment path.
const int kReliefSamplesImageUnit = 0;  // uimage2D, GL_R32UI: samples per pixel, summed over cells

// Color attachments of the fragment path (RGBA32F each), same contents as ReliefGpuHit's vec4s.
const int kReliefPositionAttachment = 0;
const int kReliefNormalAttachment = 1;
const int kReliefColorAttachment = 2;

// Exactly cr::Ray's layout (o, tmin, d, tmax), so a batch uploads without a copy.
struct ReliefGpuRay {
  vec4 originTmin;
  vec4 directionTmax;  // tmax <= tmin: inactive, misses without a lookup
};

// A G cell's record: its CellProjection (projection.glsl) and where its maps start.
struct ReliefGpuCell {
  vec4 origin;  // xyz: CellProjection.origin (cell-local)
  vec4 axis;    // xyz: CellProjection.axis
  uvec4 meta;   // x: kind, y: domainMask, z: first map layer, w: linear cell index
};

struct ReliefGpuHit {
  vec4 positionT;      // xyz: hit point (world), w: t
  vec4 normalSamples;  // xyz: unit normal, w: samples (map lookups) the search made
  vec4 colorHit;       // xyz: linear RGB, w: 1 on a hit, 0 on a miss
};
