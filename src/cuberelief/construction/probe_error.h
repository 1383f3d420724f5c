// SPDX-License-Identifier: MIT
// The stored surface's error, measured at build time (src/DESIGN.md 3.7): probe rays, random lines
// through the mesh's bounding sphere, are traced through the mesh by Embree and through a built
// representation by the CPU relief search, and compared as `compare` compares primary rays: the
// rays where only one of the two hits, and the position error where both hit, as a fraction of the
// bounding-box diagonal.
//
// Why random lines: a line uniform in direction and in its offset across the bounding sphere (the
// isotropic measure on lines) is what the pixels of orthographic views from every direction are,
// so the measure weighs each part of the surface by how often a camera sees it, counts silhouettes,
// ghost surfaces in front of the true one (single layers, src/DESIGN.md 3.1) and false hits in
// empty space alike, and needs no view. The same seed gives the same rays on every machine.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/render/ray.h>
#include <cuberelief/representation/representation.h>

namespace cr {

class EmbreeScene;

// Probe rays per measure: 2^17. Over the about 40% of them that hit a typical mesh, the budget's
// 0.05% of disagreeing rays is about 25 rays, counted to within a fifth (Poisson); the relief
// search traces them in about 0.07 s on two cores.
inline constexpr size_t kProbeRayCount = size_t(1) << 17;
inline constexpr uint64_t kProbeSeed = 0x5eed'c0be'2010ULL;

// `count` random lines through the bounding sphere of `bounds` (center, half the diagonal, a
// little larger), each a ray entering the sphere with unit direction, tmin 0 and tmax its chord.
std::vector<Ray> probeRays(const Bounds3& bounds, size_t count = kProbeRayCount,
                           uint64_t seed = kProbeSeed);

// The reference side, traced once per build: the mesh's first hit along each probe ray.
struct ProbeReference {
  std::vector<Ray> rays;
  std::vector<float> t;  // per ray, the hit distance, or -1 for a miss
  float diagonal = 1.0f;
};
ProbeReference traceProbeReference(const EmbreeScene& scene, size_t count = kProbeRayCount);

// Traces the probe rays through `rep` with the CPU relief search (the default search) and compares.
// (MeasuredError is in representation.h: the file keeps what each grid size measured.)
MeasuredError measureError(const Representation& rep, const ProbeReference& reference);

}  // namespace cr
