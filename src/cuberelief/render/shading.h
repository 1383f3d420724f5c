// SPDX-License-Identifier: MIT
// Shading terms the shaded images share (aov.h's shadeImage, the scene backend's shadeScene).
#pragma once
#include <algorithm>
#include <cmath>

namespace cr {

// Schlick's approximation of the Fresnel reflectance of a dielectric of index `ior` in vacuum,
// for light meeting it at cosTheta (|cos| of the angle to the normal), clamped to [0, 1].
inline float schlickFresnel(float cosTheta, float ior) {
  const float r0 = std::pow((ior - 1.0f) / (ior + 1.0f), 2.0f);
  return std::clamp(r0 + (1.0f - r0) * std::pow(1.0f - cosTheta, 5.0f), 0.0f, 1.0f);
}

}  // namespace cr
