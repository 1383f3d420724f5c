// SPDX-License-Identifier: MIT
// The relief backend's GPU interface on the C++ side: shaders/relief_layout.glsl compiled as C++
// (binding points, units and the std430 records), with the layout facts the upload relies on
// checked at compile time. ReliefGLTest checks the same offsets against what the driver reports.
#pragma once
#include <cstddef>

#include <cuberelief/render/ray.h>
#include <cuberelief/search/model_bytes.h>
#include <cuberelief/util/glsl_compat.h>

namespace cr::glsl {
#include "relief_layout.glsl"
}  // namespace cr::glsl

namespace cr {

inline constexpr const char* kReliefLayoutGlslPath = "shaders/relief_layout.glsl";

// vec4 members only: 16-byte strides with no padding, as std430 lays them out.
static_assert(sizeof(glsl::ReliefGpuRay) == 32 && sizeof(glsl::ReliefGpuCell) == 48 &&
              sizeof(glsl::ReliefGpuHit) == 48);
// The cell records are what model_bytes.h counts per G cell.
static_assert(sizeof(glsl::ReliefGpuCell) == kModelCellRecordBytes);
// A batch of cr::Ray is uploaded as ReliefGpuRay[] without a copy.
static_assert(sizeof(Ray) == sizeof(glsl::ReliefGpuRay) && offsetof(Ray, o) == 0 &&
              offsetof(Ray, tmin) == 12 && offsetof(Ray, d) == 16 && offsetof(Ray, tmax) == 28);

}  // namespace cr
