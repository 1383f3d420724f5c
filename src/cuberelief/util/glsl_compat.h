// SPDX-License-Identifier: MIT
// The C++ side of the "write once" shader code (shaders/*.glsl): GLM supplies the GLSL types and
// built-ins, so a .glsl file written in the common subset of GLSL 4.50 and C++ compiles as C++ when
// included inside `namespace cr::glsl` after this header (see projection.h for the pattern).
//
// The common subset, as used by shaders/projection.glsl:
// - scalar and vector types (float, int, uint, bool, vec2/3/4, ivec2/3/4, uvec2/3/4), float
//   literals with the `f` suffix (glm's operators take no double scalar with a float vector),
//   explicit conversions written as constructors (float(i), int(x), vec3(iv));
// - structs built by declaring a local and assigning each field (no brace init, no constructors);
// - results returned by value (no `out`/`inout` parameters, no references);
// - functions prefixed CR_CPU_GPU: `inline` here (the header is included by many translation
//   units), nothing in GLSL, where the .glsl file defines it empty when nobody did;
//   CR_CPU_GPU_FLATTEN for one that takes and returns a large struct by value (the skip search's
//   start band): always inlined here, which keeps the struct out of memory (3% to 5% faster);
// - global constants as `const` scalars; no `auto`, templates, std::, `#include`.
#pragma once
#include <glm/glm.hpp>

#define CR_CPU_GPU inline
#define CR_CPU_GPU_FLATTEN inline __attribute__((always_inline))

namespace cr::glsl {

// Using-declarations (not a using-directive) so the names live in cr::glsl itself and hide the C
// library's ::abs, ::floor, ... instead of competing with them in overload resolution.
using glm::bvec3;
using glm::ivec2;
using glm::ivec3;
using glm::ivec4;
using glm::uint;
using glm::uvec2;
using glm::uvec3;
using glm::uvec4;
using glm::vec2;
using glm::vec3;
using glm::vec4;

using glm::abs;
using glm::bitCount;
using glm::ceil;
using glm::clamp;
using glm::cross;
using glm::dot;
using glm::findLSB;
using glm::floor;
using glm::greaterThanEqual;
using glm::length;
using glm::max;
using glm::min;
using glm::mix;
using glm::normalize;
using glm::pow;
using glm::sign;
using glm::sqrt;

}  // namespace cr::glsl
