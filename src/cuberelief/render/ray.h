// SPDX-License-Identifier: MIT
// Rays, hits and the one interface both backends implement.
//
// Conventions (referred to everywhere else):
// - World space is the mesh's own coordinate system; directions need not be normalized but the
//   integrator always passes unit directions, so t is a distance.
// - A ray covers the open-closed interval (tmin, tmax].
// - Normals are unit length. `ng` is the geometric normal of the hit triangle, oriented by the
//   triangle's winding (counter-clockwise = front); `n` is the interpolated shading normal. Neither
//   is flipped towards the ray: the sign tells a front hit from a back hit.
#pragma once
#include <cstdint>
#include <span>
#include <string>

#include <glm/glm.hpp>

namespace cr {

struct Ray {
  glm::vec3 o{0.0f};
  float tmin = 0.0f;
  glm::vec3 d{0.0f, 0.0f, 1.0f};
  float tmax = 0.0f;  // tmax <= tmin marks an inactive ray: it is not traced and misses
};

inline constexpr uint32_t kNoPrim = 0xffffffffu;

struct Hit {
  float t = 0.0f;
  uint32_t prim = kNoPrim;    // triangle index in the source mesh, kNoPrim on a miss
  glm::vec3 p{0.0f};          // hit point
  glm::vec3 n{0.0f};          // shading normal
  glm::vec3 ng{0.0f};         // geometric normal
  glm::vec3 color{0.0f};      // surface color (linear RGB)
  float samples = 0.0f;       // relief backend: representation samples taken (0 for the reference)
  uint32_t object = kNoPrim;  // scenes (reference/cuberelief/reference/scene.h): the object hit, in
                              // the scene file's order; kNoPrim for single-model backends
  bool hit = false;
};

// What the caller knows about a batch, so a backend can choose its fastest path.
struct BatchHints {
  bool coherent = false;  // rays come from one camera, row-major over an image...
  int image_width = 0;    // ...of this width (0 when not an image)
};

class RayBackend {
 public:
  virtual ~RayBackend() = default;
  virtual std::string name() const = 0;
  // Finds the closest hit in (tmin, tmax] for every ray; hits.size() == rays.size().
  virtual void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) = 0;
};

}  // namespace cr
