// SPDX-License-Identifier: MIT
// The one integrator every backend is driven by: primary rays from a camera, then reflected and
// refracted rays spawned from the hits. A difference in the outputs of two backends is then a
// difference between their intersections, never between two integrators.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <cuberelief/render/camera.h>
#include <cuberelief/render/ray.h>

namespace cr {

// Ray kinds, in the order of the outputs. RefractedInside is the leg inside the object from the
// entry point to the exit point; Refracted is the ray that leaves the object after it.
enum class RayKind { Primary, Reflected, RefractedInside, Refracted };
inline constexpr int kRayKindCount = 4;
const char* rayKindName(RayKind k);

// One ray per pixel (or per slot of a batch); inactive rays have tmax <= tmin and d == 0.
struct RayPass {
  std::vector<Ray> rays;
  std::vector<Hit> hits;
  size_t active = 0;  // rays actually traced
  size_t hit_count = 0;
  double seconds = 0.0;  // wall time of the backend's trace call(s) alone
  double raysPerSecond() const { return seconds > 0.0 ? double(active) / seconds : 0.0; }
};

struct IntegratorOptions {
  float ior = 1.5f;  // index of refraction of the object; outside is vacuum (1.0)
  // Scenes of several objects: the index of refraction of the object a hit lies on (for the
  // refracted legs entering and leaving it), instead of `ior` for every hit. Empty: `ior`.
  std::function<float(const Hit&)> ior_of{};
};

struct RenderResult {
  Camera camera;
  RayPass passes[kRayKindCount];
  RayPass& pass(RayKind k) { return passes[int(k)]; }
  const RayPass& pass(RayKind k) const { return passes[int(k)]; }
};

// Renders all ray kinds for the camera with the backend.
RenderResult renderAll(RayBackend& backend, const Camera& camera, const IntegratorOptions& options);

// Traces the active rays of `pass` (compacted, so backends only see live rays) and fills its
// hits and counters. `hints` describe the full, uncompacted batch.
void tracePass(RayBackend& backend, RayPass& pass, const BatchHints& hints);

// The secondary rays for each slot of a pass that hit: mirror about the shading normal (kept
// above the geometric surface, validReflection), and Snell refraction through the surface (total
// internal reflection reflects instead).
std::vector<Ray> spawnReflected(const RayPass& from);
std::vector<Ray> spawnRefracted(const RayPass& from, float ior);
// The same with each hit's own index of refraction (IntegratorOptions::ior_of).
std::vector<Ray> spawnRefracted(const RayPass& from,
                                const std::function<float(const Hit&)>& ior_of);

// Building blocks, exposed for tests.
// Mirror of unit d about unit n (either orientation of n).
glm::vec3 reflectDirection(const glm::vec3& d, const glm::vec3& n);
// The reflection of unit d about the shading normal ns, kept above the triangle it leaves (unit
// geometric normal ng facing against d): mirroring about an interpolated normal sends a ray
// grazing a smooth mesh below its own triangle's plane, where the mesh is hit again at t ~ 0 while
// the smooth surface it approximates (and any representation of it) lets the ray go. As
// production tracers do (Blender Cycles' ensure_valid_reflection), such a ray is bent to the
// nearest direction whose cosine with ng is min(0.9 cos_i, kMinReflectionCosine); others are the
// mirror direction.
inline constexpr float kMinReflectionCosine = 0.01f;
glm::vec3 validReflection(const glm::vec3& d, const glm::vec3& ng, const glm::vec3& ns);
// Refraction of unit d through a surface with unit normal n facing against d (dot(d, n) < 0),
// eta = n_incident / n_transmitted. Returns false on total internal reflection.
bool refractDirection(const glm::vec3& d, const glm::vec3& n, float eta, glm::vec3& out);
// Wächter and Binder, "A Fast and Robust Method for Avoiding Self-Intersection" (Ray Tracing
// Gems, ch. 6): moves p off the surface along n by a few float ULPs (scaled with |p|), or by a
// fixed amount near the origin where ULPs are too small. Pass -ng for transmitted rays.
glm::vec3 offsetRayOrigin(const glm::vec3& p, const glm::vec3& n);

}  // namespace cr
