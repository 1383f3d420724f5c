// SPDX-License-Identifier: MIT
// The mesh raster's GPU interface (gpu/cuberelief/gpu/mesh_raster.h), written once for C++ (gpu/mesh_raster.cpp
// includes it through glsl_compat.h) and GLSL (composed before mesh_raster.vert / .frag). Its
// bindings and units sit past relief_layout.glsl's, whose cell records and maps the vertex shader
// reads through relief_storage.glsl.

// Shader storage buffer bindings.
const int kMeshLayerBinding = 7;    // uvec4 per distance layer: face layer, G index, face, crossing
const int kMeshCounterBinding = 8;  // uint: triangles drawn (atomicAdd by their first vertex)
// uvec2 per 2 x 2 group drawn: distance layer, x | y << 16 (the group's first corner; with border
// groups corner k is texel k - 1). Only groups with three or more crossings are listed: the others
// make no triangle, and on the five default models they are about half of all.
const int kMeshGroupBinding = 9;

// Texture units: level-0 maps for hardware filtering at the fragment's uv.
const int kMeshNormalUnit = 4;  // sampler2DArray, GL_RGB10_A2: n * 0.5 + 0.5, (0.5, 0.5, 0.5) empty
const int kMeshColorUnit = 5;   // sampler2DArray, GL_SRGB8_ALPHA8: the face's first crossing

// Color attachments (RGBA32F each), the relief fragment path's contents (ReliefGpuHit's vec4s).
const int kMeshPositionAttachment = 0;  // xyz: hit point (world), w: t
const int kMeshNormalAttachment = 1;    // xyz: unit normal
const int kMeshColorAttachment = 2;     // xyz: linear RGB, w: 1 where a triangle covers the pixel

// Where a dropped triangle's vertices go: one point outside the clip volume, so the whole
// triangle is discarded before rasterization.
const vec4 kMeshDroppedPosition = vec4(2.0f, 2.0f, 2.0f, 1.0f);
