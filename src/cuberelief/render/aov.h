// SPDX-License-Identifier: MIT
// Per-ray outputs as images. The ray-kind EXR layout (README "Output channels") is shared by
// every backend, so two renders of the same camera compare channel by channel:
//   hit, t, O.X O.Y O.Z, D.X D.Y D.Z, P.X P.Y P.Z, N.X N.Y N.Z, Ng.X Ng.Y Ng.Z, prim
//   (+ samples for the relief backend, + object for scenes: the object index of the hit, -1 on a
//   miss), float32, one pixel per camera pixel.
// A pixel whose ray does not exist has hit = 0 and D = 0; prim is -1 on a miss (exact as a
// float up to 2^24 triangles).
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include <cuberelief/render/integrator.h>

namespace cr {

void writeRayPassExr(const RayPass& pass, int width, int height, const std::string& path,
                     bool with_samples, const std::string& software_note);
// Reads back a ray-kind EXR (for comparisons and tests); throws cr::Error(BadInput) naming the
// file and the missing channel.
RayPass readRayPassExr(const std::string& path, int& width, int& height);

// An 8-bit sRGB RGB image, row-major from the top row (the camera's pixel order).
struct Rgb8Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3
};

// The 8-bit sRGB code of a linear value (clamped to [0, 1]), as the shaded images store it.
uint8_t toSrgb8(float linear);
// The image of `camera`'s pixels, pixel i (row-major from the top row) the linear color `color(i)`,
// sRGB-encoded; the pixels are shaded in parallel, so `color` must be safe to call concurrently.
Rgb8Image shadePixels(const Camera& camera, const std::function<glm::vec3(size_t pixel)>& color);

// Headlight shading a person can look at: diffuse primary hits, with what the reflected and
// refracted rays see mixed in by a Schlick Fresnel weight.
Rgb8Image shadeImage(const RenderResult& result, float ior);
// PNG (or any format OpenImageIO knows from the extension), written atomically.
void writeRgb8Image(const Rgb8Image& image, const std::string& path);
// shadeImage written as a PNG.
void writeShadedPng(const RenderResult& result, float ior, const std::string& path);

// A render's camera.json and its primary, reflected and refracted ray-kind EXRs in `dir` (made
// if missing): the files trace-ref, render, trace-scene and compare write.
void writeRenderPasses(const RenderResult& result, const std::string& dir, bool with_samples,
                       const std::string& software_note);

// The table the commands print: per ray kind the rays traced, the hits and the Mrays/s.
std::string passTable(const RenderResult& result);

// {"rays", "hits", "seconds", "rays_per_second"} per ray kind.
nlohmann::json passStatsJson(const RenderResult& result);

}  // namespace cr
