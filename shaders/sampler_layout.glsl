// SPDX-License-Identifier: MIT
// The GPU sampler's interface (gpu/cuberelief/gpu/gpu_sampler.h), written once for C++ (gpu/cuberelief/gpu/gpu_sampler_layout.h
// includes it through glsl_compat.h and checks the struct sizes) and GLSL (composed before
// sampler.vert, sampler.geom and sampler.frag): binding points, locations, attachments, limits and
// the std430 records. Records are vec4 / ivec4 / uvec4 only, so their std430 layout is the C++ one.

// Shader storage buffer bindings.
const int kSamplerVertexBinding = 0;    // SamplerGpuVertex[], the mesh's vertices
const int kSamplerTriangleBinding = 1;  // uint[3 * triangles], the mesh's vertex indices
const int kSamplerFaceBinding = 2;      // SamplerGpuFace[], the domain faces of one draw, by slot
const int kSamplerDrawTriangleBinding = 3;  // uint[]: the indexed draws' triangles, by face

// Vertex attribute locations. The cells of the perspective, planar and parallel kinds are drawn as
// indexed triangles, one indirect draw per domain face (sampler.vert): the mesh's position and
// the draw's slot (an instanced attribute, read at the draw's base instance). Axial cells' are
// drawn as points, one per (domain face, triangle of its cell, run of rows):
// uvec4(slot, triangle, first row, rows), kSamplerRowsPerPoint rows at most (sampler_axial.geom).
const int kSamplerPositionLocation = 0;
const int kSamplerSlotLocation = 1;
const int kSamplerPointLocation = 0;
const int kSamplerRowsPerPoint = 16;

// The one color attachment (GL_RGBA32UI): distance code (representation.h), 16-bit octahedral
// normal code (oct16PackPrecise), sRGB color code with the face point's status in its alpha (representation.h), triangle
// index with the top bit set where the line meets it from its back. The depth-stencil attachment
// holds d / L as depth and the count of fragments (surface points) on the texel as stencil.
const int kSamplerSampleAttachment = 0;

// sampler.frag: a point where the texel's line meets the triangle's plane farther than this many
// texel widths (1 / T of a cell) outside the triangle is no sample. The rasterizer's own error is
// 1/256 of a texel on llvmpipe (1/16 at GL's minimum subpixel precision); past that, only lines
// grazing the plane put the point outside, and there far outside.
const float kSamplerEdgeSlackTexels = 0.0625f;

// representation.h's face point status in the color's alpha byte: the rule that decided it when
// inside, 255 minus the rule when outside; the fragment shader decides by the first crossing (the
// caller settles the empty texels).
const uint kSamplerStatusFirstCrossing = 1u;  // StatusRule::FirstCrossing

struct SamplerGpuVertex {
  vec4 position;  // xyz: world
  vec4 normal;    // xyz: unit vertex normal
  vec4 color;     // xyz: linear RGB in [0,1]
};

// One domain face of a draw, at its slot: the face's tile of the atlas is (slot % tilesX,
// slot / tilesX).
struct SamplerGpuFace {
  vec4 origin;  // xyz: CellProjection.origin (cell-local)
  vec4 axis;    // xyz: CellProjection.axis
  ivec4 cell;   // xyz: the G cell's grid coordinates, w: the face (projection.glsl numbering)
  uvec4 meta;   // x: CellProjection.kind, y: domainMask, z: the face's first triangle in
                // samplerDrawTriangles (indexed draws), w: unused
};
