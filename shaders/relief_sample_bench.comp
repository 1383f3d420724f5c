// SPDX-License-Identifier: MIT
// The skip search's sample alone (relief_skip.glsl's skipSampleCell), for the bench's ns-per-sample
// figure (ReliefGpuBackend::timeSamples): each invocation sets up one G cell and takes
// uSamplesPerProbe samples along a segment inside it, so the set-up and the read of its probe are
// a small share of its time. Composed as relief_batch.comp is, with this file last.

layout(local_size_x = 64) in;

// A probe: a point of a G cell and a direction (ReliefGpuRay's layout): originTmin.w holds the G
// index (as float bits), directionTmax.w the spacing of the samples along the direction.
layout(std430, binding = kReliefRayBinding) readonly buffer ReliefProbes {
  ReliefGpuRay reliefProbes[];
};
layout(std430, binding = kReliefHitBinding) writeonly buffer ReliefProbeSums {
  uint reliefProbeSums[];
};

uniform uint uProbeCount;
uniform int uSamplesPerProbe;

int reliefCellEntry(ivec3 cell) {
  return reliefGridCellEntry(cell);
}

int reliefSkipEntry(ivec3 cell) {
  return reliefGridSkipEntry(cell);
}

void main() {
  if (gl_GlobalInvocationID.x >= uProbeCount) {
    return;
  }
  uint i = gl_GlobalInvocationID.x;
  ReliefGpuRay probe = reliefProbes[i];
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
  P.raysFromOutside = false;
  int g = floatBitsToInt(probe.originTmin.w);
  SkipCell c = skipCellSetup(P, g, reliefGreyCell(g));
  vec3 d = probe.directionTmax.xyz;
  // The answers are summed, so that the compiler keeps every sample.
  uint sum = 0u;
  for (int k = 0; k < uSamplesPerProbe; ++k) {
    SkipSample s = skipSampleCell(P, c, probe.originTmin.xyz + float(k) * probe.directionTmax.w * d, d);
    sum += (s.inside ? 1u : 0u) + uint(s.crossingLayer) + floatBitsToUint(s.gap);
  }
  reliefProbeSums[i] = sum;
}
