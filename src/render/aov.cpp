// SPDX-License-Identifier: MIT
#include <cuberelief/render/aov.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>

#include <cuberelief/render/camera.h>
#include <cuberelief/render/shading.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/image_io.h>

namespace cr {

namespace {

const std::vector<std::string> kChannels = {"hit", "t",   "O.X",  "O.Y",  "O.Z",  "D.X",
                                            "D.Y", "D.Z", "P.X",  "P.Y",  "P.Z",  "N.X",
                                            "N.Y", "N.Z", "Ng.X", "Ng.Y", "Ng.Z", "prim"};

}  // namespace

void writeRayPassExr(const RayPass& pass, int width, int height, const std::string& path,
                     bool with_samples, const std::string& software_note) {
  std::vector<std::string> names = kChannels;
  if (with_samples) names.push_back("samples");
  const size_t n = size_t(width) * size_t(height);
  // Scenes name the object of each hit; single-model renders have none and keep their layout.
  const bool with_object = std::any_of(pass.hits.begin(), pass.hits.begin() + std::ptrdiff_t(n),
                                       [](const Hit& h) { return h.hit && h.object != kNoPrim; });
  const size_t objectChannel = names.size();
  if (with_object) names.push_back("object");
  const size_t nc = names.size();
  std::vector<float> px(n * nc, 0.0f);
  for (size_t i = 0; i < n; ++i) {
    const Ray& r = pass.rays[i];
    const Hit& h = pass.hits[i];
    float* c = &px[i * nc];
    const bool exists = r.tmax > r.tmin;
    c[0] = h.hit ? 1.0f : 0.0f;
    c[1] = h.hit ? h.t : 0.0f;
    for (int k = 0; k < 3; ++k) {
      c[2 + k] = exists ? r.o[k] : 0.0f;
      c[5 + k] = exists ? r.d[k] : 0.0f;
      c[8 + k] = h.hit ? h.p[k] : 0.0f;
      c[11 + k] = h.hit ? h.n[k] : 0.0f;
      c[14 + k] = h.hit ? h.ng[k] : 0.0f;
    }
    c[17] = (h.hit && h.prim != kNoPrim) ? float(h.prim) : -1.0f;
    if (with_samples) c[18] = h.samples;
    if (with_object) c[objectChannel] = (h.hit && h.object != kNoPrim) ? float(h.object) : -1.0f;
  }
  ImageDesc desc;
  desc.width = width;
  desc.height = height;
  desc.channels = names;
  desc.compression = "zip";
  desc.software = software_note;
  writeImage(path, desc, px.data());
}

RayPass readRayPassExr(const std::string& path, int& width, int& height) {
  const FloatImage image = readImage(path);
  width = image.width;
  height = image.height;
  std::vector<int> index(kChannels.size() + 1, -1);
  for (size_t k = 0; k < kChannels.size(); ++k) {
    index[k] = image.channelIndex(kChannels[k]);
    if (index[k] < 0)
      throw Error(ExitCode::BadInput, path + ": missing channel '" + kChannels[k] + "'");
  }
  index.back() = image.channelIndex("samples");
  const int objectIndex = image.channelIndex("object");  // scenes only
  const size_t nc = image.channels.size(), n = size_t(width) * size_t(height);
  const std::vector<float>& px = image.pixels;
  RayPass pass;
  pass.rays.resize(n);
  pass.hits.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const float* c = &px[i * nc];
    auto at = [&](int k) { return c[index[size_t(k)]]; };
    Ray& r = pass.rays[i];
    Hit& h = pass.hits[i];
    r.o = {at(2), at(3), at(4)};
    r.d = {at(5), at(6), at(7)};
    const bool exists = r.d != glm::vec3(0.0f);
    r.tmin = 0.0f;
    r.tmax = exists ? std::numeric_limits<float>::infinity() : 0.0f;
    pass.active += exists ? 1 : 0;
    h.hit = at(0) > 0.5f;
    h.t = at(1);
    h.p = {at(8), at(9), at(10)};
    h.n = {at(11), at(12), at(13)};
    h.ng = {at(14), at(15), at(16)};
    h.prim = (h.hit && at(17) >= 0.0f) ? uint32_t(at(17)) : kNoPrim;
    h.samples = index.back() >= 0 ? c[index.back()] : 0.0f;
    h.object =
        (h.hit && objectIndex >= 0 && c[objectIndex] >= 0.0f) ? uint32_t(c[objectIndex]) : kNoPrim;
    pass.hit_count += h.hit ? 1 : 0;
  }
  return pass;
}

namespace {

// What a ray that leaves the scene sees: a soft vertical gradient, so reflections read as such.
glm::vec3 background(const glm::vec3& d) {
  const float t = 0.5f * (d.y + 1.0f);
  return glm::mix(glm::vec3(0.18f, 0.17f, 0.16f), glm::vec3(0.55f, 0.65f, 0.80f), t);
}

glm::vec3 headlightDiffuse(const Ray& r, const Hit& h) {
  const float lambert = std::abs(glm::dot(h.n, r.d));
  return h.color * (0.1f + 0.9f * lambert);
}

glm::vec3 seen(const RayPass& pass, size_t i) {
  const Ray& r = pass.rays[i];
  if (!(r.tmax > r.tmin)) return glm::vec3(0.0f);
  return pass.hits[i].hit ? headlightDiffuse(r, pass.hits[i]) : background(r.d);
}

}  // namespace

uint8_t toSrgb8(float linear) { return uint8_t(std::lround(srgbEncode(linear) * 255.0f)); }

Rgb8Image shadePixels(const Camera& camera, const std::function<glm::vec3(size_t pixel)>& color) {
  Rgb8Image img;
  img.width = camera.width;
  img.height = camera.height;
  const size_t n = size_t(img.width) * size_t(img.height);
  img.rgb.resize(n * 3);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const auto& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const glm::vec3 c = color(i);
      for (int k = 0; k < 3; ++k) img.rgb[i * 3 + size_t(k)] = toSrgb8(c[k]);
    }
  });
  return img;
}

Rgb8Image shadeImage(const RenderResult& result, float ior) {
  const RayPass& primary = result.pass(RayKind::Primary);
  const RayPass& reflected = result.pass(RayKind::Reflected);
  const RayPass& refracted = result.pass(RayKind::Refracted);
  return shadePixels(result.camera, [&](size_t i) {
    const Ray& r = primary.rays[i];
    const Hit& hit = primary.hits[i];
    glm::vec3 c = background(r.d);
    if (hit.hit) {
      // Schlick's approximation, boosted so the reflection is visible on a diffuse object.
      const float fresnel = schlickFresnel(std::abs(glm::dot(hit.n, r.d)), ior);
      const float kr = 0.15f + 0.5f * fresnel, kt = 0.35f;
      c = (1.0f - kr - kt) * headlightDiffuse(r, hit) + kr * seen(reflected, i) +
          kt * seen(refracted, i);
    }
    return c;
  });
}

void writeRgb8Image(const Rgb8Image& image, const std::string& path) {
  ImageDesc desc;
  desc.width = image.width;
  desc.height = image.height;
  desc.channels = {"R", "G", "B"};
  desc.type = PixelType::UInt8;
  writeImage(path, desc, image.rgb.data());
}

void writeShadedPng(const RenderResult& result, float ior, const std::string& path) {
  writeRgb8Image(shadeImage(result, ior), path);
}

void writeRenderPasses(const RenderResult& result, const std::string& dir, bool with_samples,
                       const std::string& software_note) {
  namespace fs = std::filesystem;
  ensureDirectory(dir);
  writeCameraJson(result.camera, (fs::path(dir) / "camera.json").string());
  for (RayKind k : {RayKind::Primary, RayKind::Reflected, RayKind::Refracted})
    writeRayPassExr(result.pass(k), result.camera.width, result.camera.height,
                    (fs::path(dir) / (std::string(rayKindName(k)) + ".exr")).string(), with_samples,
                    software_note);
}

std::string passTable(const RenderResult& result) {
  char line[128];
  std::snprintf(line, sizeof line, "%-18s %10s %10s %12s\n", "ray kind", "rays", "hits", "Mrays/s");
  std::string out = line;
  for (int k = 0; k < kRayKindCount; ++k) {
    const RayPass& p = result.passes[k];
    std::snprintf(line, sizeof line, "%-18s %10zu %10zu %12.2f\n", rayKindName(RayKind(k)),
                  p.active, p.hit_count, p.raysPerSecond() / 1e6);
    out += line;
  }
  return out;
}

nlohmann::json passStatsJson(const RenderResult& result) {
  nlohmann::json j = nlohmann::json::object();
  for (int k = 0; k < kRayKindCount; ++k) {
    const RayPass& p = result.passes[k];
    j[rayKindName(RayKind(k))] = {{"rays", p.active},
                                  {"hits", p.hit_count},
                                  {"seconds", p.seconds},
                                  {"rays_per_second", p.raysPerSecond()}};
  }
  return j;
}

}  // namespace cr
