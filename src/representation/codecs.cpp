// SPDX-License-Identifier: MIT
#include <cuberelief/representation/codecs.h>

#include <algorithm>
#include <cmath>

#include <cuberelief/representation/representation.h>

namespace cr {

uint16_t encodeDistance(float dist, float lineLength) {
  if (!(lineLength > 0.0f)) return 0;  // a zero-length line holds only its start point
  const double x = std::clamp(double(dist) / double(lineLength), 0.0, 1.0);
  return uint16_t(x * double(kDistanceMaxCode) + 0.5);  // x >= 0: round half up = round
}

float decodeDistance(uint16_t code, float lineLength) {
  return float(code) / float(kDistanceMaxCode) * lineLength;
}

float srgbEncode(float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

float srgbDecode(float encoded) {
  const float c = std::clamp(encoded, 0.0f, 1.0f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

namespace {

// The linear value where each 8-bit sRGB code starts: code c covers the linear values that
// round(srgbEncode(x) * 255) maps to c, i.e. those at or above kThreshold[c] = srgbDecode((c - 0.5)
// / 255) and below the next one. A binary search over them is exact (srgbEncode is monotonic) and
// costs a fraction of the three powf calls per texel it replaces.
struct SrgbThresholds {
  float start[256];
  SrgbThresholds() {
    start[0] = -1.0f;
    for (int c = 1; c < 256; ++c) start[c] = srgbDecode((float(c) - 0.5f) / 255.0f);
  }
};

uint32_t srgb8(float linear) {
  static const SrgbThresholds table;
  return uint32_t(std::upper_bound(table.start, table.start + 256, linear) - table.start - 1);
}

}  // namespace

uint32_t encodeColorSrgb8(glm::vec3 linear) {
  uint32_t out = 0xff000000u;
  for (int k = 0; k < 3; ++k) out |= srgb8(linear[k]) << (8 * k);
  return out;
}

glm::vec4 decodeColorSrgb8(uint32_t rgba) {
  glm::vec4 c;
  for (int k = 0; k < 3; ++k) c[k] = srgbDecode(float((rgba >> (8 * k)) & 0xffu) / 255.0f);
  c.w = float(rgba >> 24) / 255.0f;
  return c;
}

void storeFirstLayer(Representation& rep, std::span<const uint32_t> words) {
  const size_t texels = rep.firstLayerTexels();
  rep.status.assign(statusWordCount(texels), 0u);
  for (uint64_t& count : rep.stats.status_rules) count = 0;
  bool uniform = true, anyCrossing = false;
  uint32_t first = kWhiteColorCode;
  for (size_t t = 0; t < texels; ++t) {
    const uint32_t w = words[t];
    setStatusBit(rep.status.data(), t, facePointInside(w));
    ++rep.stats.status_rules[size_t(statusRule(w))];
    if (rep.distance[t] == kDistanceEmpty) continue;  // a color no search reads
    const uint32_t rgb = w & ~kColorAlphaMask;
    if (!anyCrossing) first = rgb, anyCrossing = true;
    uniform = uniform && rgb == first;
  }
  rep.uniform_color = first;
  rep.color.clear();
  if (!uniform) {
    rep.color.resize(texels);
    for (size_t t = 0; t < texels; ++t) rep.color[t] = words[t] & ~kColorAlphaMask;
  }
}

}  // namespace cr
