// SPDX-License-Identifier: MIT
// The compute path: one invocation per ray of a batch, the relief search (relief_trace.glsl) over
// the whole grid. Composed as projection.glsl + octahedral.glsl + relief_layout.glsl +
// relief_storage.glsl + relief_trace.glsl + relief_skip.glsl + this file (gpu/relief_gpu.cpp). A batch longer than
// one dispatch is split: each dispatch covers rays [uRayBase, uRayBase + uRayCount).

layout(local_size_x = 64) in;

layout(std430, binding = kReliefRayBinding) readonly buffer ReliefRays {
  ReliefGpuRay reliefRays[];
};
layout(std430, binding = kReliefHitBinding) writeonly buffer ReliefHits {
  ReliefGpuHit reliefHits[];
};

uniform uint uRayBase;
uniform uint uRayCount;

int reliefCellEntry(ivec3 cell) {
  return reliefGridCellEntry(cell);
}

int reliefSkipEntry(ivec3 cell) {
  return reliefGridSkipEntry(cell);
}

void main() {
  if (gl_GlobalInvocationID.x >= uRayCount) {
    return;
  }
  uint i = uRayBase + gl_GlobalInvocationID.x;
  ReliefGpuRay ray = reliefRays[i];
  ReliefHit h = reliefMiss();
  if (ray.directionTmax.w > ray.originTmin.w) {
    ReliefParams P;
    P.gridLo = uGridLo;
    P.cellSize = uCellSize;
    P.gridN = uGridN;
    P.mapSize = uMapSize;
    P.linearSteps = uLinearSteps;
    P.binarySteps = uBinarySteps;
    P.layerCount = uLayerCount;
    P.twoSided = kReliefTwoSided;
    P.subcells = uSubcells;
    P.raysFromOutside = kReliefRaysFromOutside;
#ifdef RELIEF_SEARCH_LINEAR
    h = traceRelief(P, ray.originTmin.xyz, ray.directionTmax.xyz, ray.originTmin.w,
                    ray.directionTmax.w);
#else
    h = traceReliefSkip(P, ray.originTmin.xyz, ray.directionTmax.xyz, ray.originTmin.w,
                        ray.directionTmax.w);
#endif
  }
  ReliefGpuHit result;
  result.positionT = vec4(h.p, h.t);
  result.normalSamples = vec4(h.n, h.samples);
  result.colorHit = vec4(h.color, h.hit ? 1.0 : 0.0);
  reliefHits[i] = result;
}
