// SPDX-License-Identifier: MIT
// The GPU sampler's interface on the C++ side: shaders/sampler_layout.glsl compiled as C++
// (binding points, locations, limits and the std430 records), with the layout facts the upload
// relies on checked at compile time. GpuSamplerGLTest checks the same offsets against the driver.
#pragma once
#include <cuberelief/representation/representation.h>
#include <cuberelief/util/glsl_compat.h>

namespace cr::glsl {
#include "sampler_layout.glsl"
}  // namespace cr::glsl

namespace cr {

// vec4 members only: 16-byte strides with no padding, as std430 lays them out.
static_assert(sizeof(glsl::SamplerGpuVertex) == 48 && sizeof(glsl::SamplerGpuFace) == 64);
static_assert(glsl::kSamplerStatusFirstCrossing == uint32_t(StatusRule::FirstCrossing));

}  // namespace cr
