// SPDX-License-Identifier: MIT
// Octahedral normals, compiled for the CPU from the same text the shaders use
// (shaders/octahedral.glsl): cr::glsl::octEncode, octDecode, octPackPrecise, octPackNearest,
// octUnpack (32-bit codes), oct16PackPrecise, oct16Unpack (16-bit codes: what the samplers write
// and a Representation's normal map holds, representation.h).
#pragma once
#include <cmath>

#include <cuberelief/util/glsl_compat.h>

namespace cr::glsl {
#include "octahedral.glsl"
}  // namespace cr::glsl

namespace cr {

inline constexpr const char* kOctahedralGlslPath = "shaders/octahedral.glsl";

// Bound on the angle (radians) between a unit vector and its decoded code, for either encoder.
// The codes are a grid of step s = 1/32767 on the square, so the exact (u,v) is within
// sqrt(2) * s / 2 of the nearest code (and of the best of the four around it). The square-to-sphere
// map stretches lengths by at most 3: the unfolding (u,v) -> (u, v, 1-|u|-|v|) by at most sqrt(3)
// (the largest singular value of [[1,0],[0,1],[1,1]]), and the normalization of a point of the
// octahedron, at least 1/sqrt(3) from the origin, by at most sqrt(3). A few float ulps of the
// decode's arithmetic are covered by the factor 1.1. The bound is tight for the nearest encoder:
// at the centers of the octahedron's faces the stretch is 3 along the code cell's diagonal, which
// is where rounding errs most (measured 6.4e-5 against 7.1e-5 here); the precise encoder measured
// 4.3e-5 (Octahedral tests in sampling_test.cpp).
inline constexpr double kOctahedralMaxAngle = 1.1 * 3.0 * 1.4142135623730951 * 0.5 / 32767.0;
// The same bound for the 16-bit codes, step 1/127: 0.0184 rad, 1.05 degrees (measured: 0.64).
inline constexpr double kOctahedral16MaxAngle = 1.1 * 3.0 * 1.4142135623730951 * 0.5 / 127.0;

}  // namespace cr
