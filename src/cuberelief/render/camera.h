// SPDX-License-Identifier: MIT
// Pinhole camera and the standard views.
//
// Image convention: pixel (x, y) with x to the right and y down, row-major, rays through pixel
// centers (x + 0.5, y + 0.5). The camera looks from `eye` at `target`; `up` need not be
// orthogonal to the view direction. fov_y_deg is the full vertical field of view.
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json_fwd.hpp>

#include <cuberelief/render/ray.h>
#include <cuberelief/util/bounds.h>

namespace cr {

struct Camera {
  glm::vec3 eye{0.0f, 0.0f, 3.0f};
  glm::vec3 target{0.0f};
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  float fov_y_deg = 40.0f;
  int width = 512;
  int height = 512;

  // The unit-direction ray through the center of pixel (x, y), covering (0, inf).
  Ray generateRay(int x, int y) const;
  // All width*height primary rays, row-major.
  std::vector<Ray> generateRays() const;
};

// The documented set of standard views (README "Standard views"): 0..5 look along the axes
// (from +x, -x, +y, -y, +z, -z), 6..13 along the eight cube diagonals (from (+-1, +-1, +-1) in
// binary order with x the slowest). Each frames the bounding sphere of `bounds` so the sphere
// fills the narrower field of view with a 5% margin.
inline constexpr int kStandardViewCount = 14;
Camera standardView(int index, const Bounds3& bounds, int width, int height);
std::string standardViewName(int index);

nlohmann::json cameraToJson(const Camera& c);
// Throws cr::Error(BadInput) naming the file and the missing or invalid field.
Camera cameraFromJsonFile(const std::string& path);
void writeCameraJson(const Camera& c, const std::string& path);

// Parses "WxH" (e.g. "512x512"); throws cr::Error(Usage) on anything else or sizes outside
// [1, kMaxImageSide].
inline constexpr int kMaxImageSide = 16384;
void parseImageSize(const std::string& text, int& width, int& height);

// Standard views: "0,6,13", "all" (0..13) or "0-3,6"; throws cr::Error(Usage) naming --views.
std::vector<int> parseViewList(const std::string& s);

}  // namespace cr
