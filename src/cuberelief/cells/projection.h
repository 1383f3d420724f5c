// SPDX-License-Identifier: MIT
// The cell projections, compiled for the CPU from the same text the shaders use
// (shaders/projection.glsl, where the conventions for faces, (u,v), texels and distances are
// written down). Everything lives in cr::glsl: CellProjection, CellPoint, ProjectionLine,
// projectInCell, unprojectInCell, projectionLine, facePointFromUV, texelCenterUV,
// worldToCellLocal, ...
#pragma once
#include <cuberelief/util/glsl_compat.h>

namespace cr::glsl {
#include "projection.glsl"
}  // namespace cr::glsl

namespace cr {

// The shared GLSL source, relative to the repository root, for code that embeds it in a shader.
inline constexpr const char* kProjectionGlslPath = "shaders/projection.glsl";

}  // namespace cr
