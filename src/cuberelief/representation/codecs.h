// SPDX-License-Identifier: MIT
// How the maps' values are coded (paper section 3.4: 16-bit distances; normal and color maps):
// distances as unorm16 of the projection line's length, colors as sRGB8. Construction encodes,
// the readers of the maps (AOVs, levels of detail, reconstruction, exports) decode. The face
// point status and the crossing layers' codes are in representation.h, the octahedral normal in
// cells/octahedral.h.
#pragma once
#include <cstdint>
#include <span>

#include <glm/glm.hpp>

#include <cuberelief/representation/representation.h>

namespace cr {

// The distance code of distance `dist` on a line of length `lineLength` (both cell-local):
// round(dist / L * kDistanceMaxCode), clamped to [0, kDistanceMaxCode].
uint16_t encodeDistance(float dist, float lineLength);
// Inverse of encodeDistance for codes <= kDistanceMaxCode (not for kDistanceEmpty).
float decodeDistance(uint16_t code, float lineLength);

// sRGB transfer function (IEC 61966-2-1) on one linear channel in [0,1], and its inverse.
float srgbEncode(float linear);
float srgbDecode(float encoded);
// Linear RGB in [0,1] to RGBA8 (R in the low byte), sRGB-encoded, alpha 255.
uint32_t encodeColorSrgb8(glm::vec3 linear);
// RGBA8 back to linear RGB and alpha in [0,1].
glm::vec4 decodeColorSrgb8(uint32_t rgba);

// The sampler's first-layer color words (SampledMaps: sRGB8 color, the face point status and its
// rule in alpha) as `rep` keeps them (representation.h): the status bits, the rules' counts in
// rep.stats, and the colors, none when every texel with a crossing has the same one (then
// rep.uniform_color; white with no crossing at all). rep's layer_count, texture_size and distance
// must be set; `words` has one word per first-layer texel.
void storeFirstLayer(Representation& rep, std::span<const uint32_t> words);

}  // namespace cr
