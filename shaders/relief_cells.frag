// SPDX-License-Identifier: MIT
// The fragment path's search: the pixel's ray (the same ray the compute path would trace, read
// from the batch) searched by relief_trace.glsl inside the one G cell this fragment belongs to,
// from where the ray enters the cell's box to where it leaves it. The depth test keeps the
// nearest hit over all cells on the pixel; every cell's samples are summed per pixel.
// Composed as projection.glsl + octahedral.glsl + relief_layout.glsl + relief_storage.glsl +
// relief_trace.glsl + this file.
//
// The cell is searched as a grid of its own (ReliefParams with gridN = 1 and gridLo at the cell's
// corner, reliefCellEntry answering this cell for any point): the search then starts at the box
// entry with the ray outside the solid, as the paper's fragment shader does, and stops at the exit.

layout(std430, binding = kReliefRayBinding) readonly buffer ReliefRays {
  ReliefGpuRay reliefRays[];
};
layout(binding = kReliefSamplesImageUnit, r32ui) uniform uimage2D uSamples;

uniform int uImageWidth;
uniform float uDepthScale;  // gl_FragDepth = t * uDepthScale; 1 / (largest t on the grid)

flat in int vGrey;

layout(location = kReliefPositionAttachment) out vec4 outPositionT;
layout(location = kReliefNormalAttachment) out vec4 outNormalSamples;
layout(location = kReliefColorAttachment) out vec4 outColorHit;

// Every point the search asks about is in this fragment's cell (the search's grid is the cell).
int reliefCellEntry(ivec3 cell) {
  return vGrey;
}

int reliefSkipEntry(ivec3 cell) {
  return vGrey;
}

void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  ReliefGpuRay ray = reliefRays[pixel.y * uImageWidth + pixel.x];
  ivec3 c = reliefGreyCell(vGrey);
  ReliefParams P;
  P.gridLo = uGridLo + uCellSize * vec3(c);
  P.cellSize = uCellSize;
  P.gridN = 1;
  P.mapSize = uMapSize;
  P.linearSteps = uLinearSteps;
  P.binarySteps = uBinarySteps;
  P.layerCount = uLayerCount;
  P.twoSided = kReliefTwoSided;
  P.subcells = uSubcells;
  P.raysFromOutside = kReliefRaysFromOutside;
  ReliefHit h = reliefMiss();
  if (ray.directionTmax.w > ray.originTmin.w) {
#ifdef RELIEF_SEARCH_LINEAR
    h = traceRelief(P, ray.originTmin.xyz, ray.directionTmax.xyz, ray.originTmin.w,
                    ray.directionTmax.w);
#else
    h = traceReliefSkip(P, ray.originTmin.xyz, ray.directionTmax.xyz, ray.originTmin.w,
                        ray.directionTmax.w);
#endif
  }
  if (h.samples > 0.0) {
    imageAtomicAdd(uSamples, pixel, uint(h.samples));
  }
  if (!h.hit) {
    discard;
  }
  gl_FragDepth = clamp(h.t * uDepthScale, 0.0, 1.0);
  outPositionT = vec4(h.p, h.t);
  outNormalSamples = vec4(h.n, 0.0);  // samples come from uSamples, summed over the cells
  outColorHit = vec4(h.color, 1.0);
}
