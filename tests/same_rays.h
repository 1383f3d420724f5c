// SPDX-License-Identifier: MIT
// The batches the search tests trace through every backend alike: one camera's primary rays and
// the secondary rays Embree's hits spawn from them, so that two relief backends see the same rays.
#pragma once
#include <vector>

#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/render/integrator.h>
#include <cuberelief/render/ray.h>

namespace cr::test {

// The four kinds (RayKind order) on one camera: Embree's primary hits spawn the reflected rays
// and the refracted legs inside, Embree's exits the refracted rays out.
inline std::vector<std::vector<Ray>> sameRays(EmbreeBackend& embree, const Camera& cam,
                                              float ior = 1.5f) {
  RayPass primary;
  primary.rays = cam.generateRays();
  tracePass(embree, primary, BatchHints{true, cam.width});
  RayPass inside;
  inside.rays = spawnRefracted(primary, ior);
  tracePass(embree, inside, BatchHints{});
  return {primary.rays, spawnReflected(primary), inside.rays, spawnRefracted(inside, ior)};
}

inline std::vector<Hit> traceAll(RayBackend& b, const std::vector<Ray>& rays,
                                 const BatchHints& hints = {}) {
  std::vector<Hit> hits(rays.size());
  b.trace(rays, hits, hints);
  return hits;
}

}  // namespace cr::test
