// SPDX-License-Identifier: MIT
// A small host renderer, as an application with its own Embree ray tracer would add a relief
// model to it: the host makes its own RTCDevice and RTCScene, puts its own triangles in it (a
// ground plane), and places the relief model's scene (ReliefGeometry::attach, one user geometry)
// twice with attachInstance, one copy translated, the other rotated and non-uniformly scaled.
// Primary rays from a camera with rtcIntersect1, diffuse shading by one directional light and a
// shadow ray per lit point with rtcOccluded1, and the image written as a PNG.
//
// The check: the same scene with the mesh's own triangles under the same two instances, traced by
// the same code, must show the same thing: per pixel the same object (plane, first or second
// instance, or nothing), the same point, the same shadow; and each object must cover a share of
// the image, so that a scene that shows one thing only cannot pass.
#include "host_scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/reference/relief_geometry.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/render/integrator.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/image_io.h>

namespace {

using namespace cr;

constexpr int kWidth = 192;
constexpr int kHeight = 128;
// The plane's pixels, and each instance's, as a share of the image at least: the camera below
// frames them so that the plane fills about half of it and each copy about a tenth (measured:
// 54.5%, 10.9% and 9.0%); a scene with one of them missing (a lost instance, a wrong transform)
// falls far under these.
constexpr double kMinPlaneShare = 0.2;
constexpr double kMinInstanceShare = 0.03;
// Shadowed plane pixels, as a share of the plane's: the light casts both copies' shadows on it,
// 4.7% of the plane's pixels here; none would mean the shadow rays see no relief.
constexpr double kMinShadowShare = 0.02;

// Relief against triangles, per pixel. Relief's surface is within 0.0008 cells of the mesh's on
// this sphere (main.cpp's measurement, N = 4, T = 64): a pixel changes object only where its ray
// grazes a silhouette within that distance, and a shadow ray only where it grazes the
// terminator or a shadow's edge. Measured (192 x 128, the CPU of an llvmpipe machine,
// 2026-12-24): all 24,576 pixels the same object; all 4,904 instance pixels within the point
// bound, largest difference 0.00075 world units (0.0015 cells: 0.0008 cells of the object
// stretched 1.3 times by the second instance, and the offset of the viewing ray's t); 18,297 of
// 18,306 pixels the same shadow (0.99951: 9 pixels near the terminator, where the relief surface is
// lit on one side of it and the triangles on the other). Points as main.cpp bounds them
// (kPositionTolCells there: 2.5x its measured difference), scaled by the largest stretch of the
// instances' transforms, here 1.7x the measured largest. Bounds on the shares: 4 pixels of 24,576
// another object and 4 of 4,904 points beyond the bound where none are measured (room for
// another ISA's Embree to flip a silhouette pixel or two), and 27 pixels of another shadow, 3x the
// measured 9; a relief surface or shadow ray off by a texel would change hundreds.
constexpr double kMinSameObject = 0.9998;
constexpr float kPositionTolCells = 0.002f;
constexpr double kMinSamePosition = 0.999;
constexpr double kMinSameShadow = 0.9985;

// Per pixel: what the primary ray hit, where, and whether its point sees the light.
enum class Object { Miss, Plane, First, Second };
struct Pixel {
  Object object = Object::Miss;
  glm::vec3 p{0.0f};
  bool lit = false;
  glm::vec3 color{0.0f};
};

unsigned attachPlane(RTCDevice device, RTCScene scene, float half) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2));
  const float corners[4][3] = {
      {-half, 0, -half}, {half, 0, -half}, {half, 0, half}, {-half, 0, half}};
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = corners[i][k];
  const unsigned tris[6] = {0, 2, 1, 0, 3, 2};
  std::copy(tris, tris + 6, idx);
  rtcCommitGeometry(g);
  const unsigned id = rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  return id;
}

// The mesh as the host's own triangle geometry, the comparison's object scene.
RTCScene triangleScene(RTCDevice device, const Mesh& mesh) {
  RTCScene scene = rtcNewScene(device);
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<glm::vec3*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, sizeof(glm::vec3), mesh.positions.size()));
  std::copy(mesh.positions.begin(), mesh.positions.end(), v);
  auto* idx = static_cast<glm::uvec3*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, sizeof(glm::uvec3), mesh.triangles.size()));
  std::copy(mesh.triangles.begin(), mesh.triangles.end(), idx);
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(scene);
  return scene;
}

struct Placement {
  glm::mat4 to_world[2];
  glm::mat4 to_object[2];
  glm::mat3 normal_to_world[2];
  float largest_stretch = 1.0f;
};

// The first copy resting on the plane; the second beside it, squashed, stretched and turned, so
// that the instance transform's inverse transpose is what makes its normals right.
Placement placement(const Mesh& mesh) {
  Placement p;
  const glm::vec3 c = mesh.bounds.center();
  const float r = 0.5f * mesh.bounds.extent().y;
  const glm::vec3 stretch(1.3f, 0.75f, 1.0f);
  p.to_world[0] = glm::translate(glm::mat4(1.0f), glm::vec3(-1.3f * r, 1.05f * r, 0.0f)) *
                  glm::translate(glm::mat4(1.0f), -c);
  p.to_world[1] = glm::translate(glm::mat4(1.0f), glm::vec3(1.5f * r, 0.8f * r, -0.4f * r)) *
                  glm::rotate(glm::mat4(1.0f), glm::radians(35.0f), glm::vec3(0.0f, 1.0f, 0.0f)) *
                  glm::rotate(glm::mat4(1.0f), glm::radians(20.0f), glm::vec3(1.0f, 0.0f, 0.0f)) *
                  glm::scale(glm::mat4(1.0f), stretch) * glm::translate(glm::mat4(1.0f), -c);
  for (int i = 0; i < 2; ++i) {
    p.to_object[i] = glm::inverse(p.to_world[i]);
    p.normal_to_world[i] = glm::transpose(glm::inverse(glm::mat3(p.to_world[i])));
  }
  p.largest_stretch = std::max({stretch.x, stretch.y, stretch.z});
  return p;
}

struct HostScene {
  RTCScene top = nullptr;
  unsigned plane = RTC_INVALID_GEOMETRY_ID;
  unsigned instance[2] = {RTC_INVALID_GEOMETRY_ID, RTC_INVALID_GEOMETRY_ID};
};

HostScene hostScene(RTCDevice device, RTCScene object, const Placement& place, float plane_half) {
  HostScene s;
  s.top = rtcNewScene(device);
  s.plane = attachPlane(device, s.top, plane_half);
  for (int i = 0; i < 2; ++i)
    s.instance[i] = attachInstance(device, s.top, object, place.to_world[i]);
  rtcCommitScene(s.top);
  return s;
}

// Traces and shades the image; `relief` gives the stored colors of relief hits, else the mesh's
// vertex colors are interpolated.
std::vector<Pixel> render(const HostScene& scene, const Placement& place, const Camera& camera,
                          const ReliefGeometry* relief, const Mesh& mesh) {
  const glm::vec3 to_light = glm::normalize(glm::vec3(0.3f, 1.0f, 0.8f));
  const glm::vec3 tint[2] = {glm::vec3(0.9f, 0.35f, 0.25f), glm::vec3(0.3f, 0.5f, 0.9f)};
  std::vector<Pixel> image(size_t(camera.width) * size_t(camera.height));
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      const Ray ray = camera.generateRay(x, y);
      Pixel& px = image[size_t(y) * size_t(camera.width) + size_t(x)];
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      RTCRayHit rh;
      setRtcRay(rh, ray.o, ray.d, ray.tmin, ray.tmax);
      rtcIntersect1(scene.top, &context, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
        px.color = glm::vec3(0.55f, 0.7f, 0.9f);
        continue;
      }
      px.p = ray.o + rh.ray.tfar * ray.d;
      glm::vec3 n, albedo;
      if (rh.hit.instID[0] == RTC_INVALID_GEOMETRY_ID) {
        px.object = Object::Plane;
        n = glm::vec3(0.0f, 1.0f, 0.0f);
        const bool odd = (int(std::floor(px.p.x)) + int(std::floor(px.p.z))) & 1;
        albedo = glm::vec3(odd ? 0.75f : 0.55f);
      } else {
        const int i = rh.hit.instID[0] == scene.instance[0] ? 0 : 1;
        px.object = i == 0 ? Object::First : Object::Second;
        // Ng is in the object's space (for relief: its stored normal); under the instance, the
        // inverse transpose of its transform takes it to the world.
        n = glm::normalize(place.normal_to_world[i] *
                           glm::vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
        glm::vec3 surface;
        if (relief) {
          const glm::vec3 po(place.to_object[i] * glm::vec4(px.p, 1.0f));
          const glm::vec3 dobj = glm::mat3(place.to_object[i]) * ray.d;
          surface = relief->surfaceAt(rh.hit.primID, po, dobj).color;
        } else {
          const glm::uvec3 t = mesh.triangles[rh.hit.primID];
          surface = (1.0f - rh.hit.u - rh.hit.v) * mesh.colors[t.x] + rh.hit.u * mesh.colors[t.y] +
                    rh.hit.v * mesh.colors[t.z];
        }
        albedo = tint[i] * surface;
      }
      if (glm::dot(n, ray.d) > 0.0f) n = -n;
      const float lambert = glm::dot(n, to_light);
      if (lambert > 0.0f) {
        RTCRay shadow;
        const glm::vec3 o = offsetRayOrigin(px.p, n);
        shadow.org_x = o.x;
        shadow.org_y = o.y;
        shadow.org_z = o.z;
        shadow.dir_x = to_light.x;
        shadow.dir_y = to_light.y;
        shadow.dir_z = to_light.z;
        shadow.tnear = 0.0f;
        shadow.tfar = std::numeric_limits<float>::infinity();
        shadow.time = 0.0f;
        shadow.mask = 0xffffffffu;
        shadow.id = 0;
        shadow.flags = 0;
        rtcInitIntersectContext(&context);
        rtcOccluded1(scene.top, &context, &shadow);
        px.lit = shadow.tfar >= 0.0f;  // an occluded ray comes back with tfar = -inf
      }
      px.color = albedo * (0.15f + 0.85f * (px.lit ? lambert : 0.0f));
    }
  return image;
}

// The PNG's expected content: per object, the mean sRGB color of its pixels in the file (0 to 1).
// Measured (192 x 128, 2026-12-24): the sky (0.769, 0.855, 0.953), the color it is given; the
// plane's lit pixels (0.745, 0.745, 0.745) and its shadowed ones (0.341, 0.341,
// 0.341), the checkers' mean; the first instance (0.779, 0.508, 0.434), red; the second (0.493,
// 0.622, 0.810), blue. Bound: 0.02 per channel (5 of 255 levels). What differs between machines
// (the few silhouette, terminator and shadow-edge pixels that Embree's rounding flips, 9 of
// 18,306 here) moves a mean by under 0.002; an image that lost an object, its tint, the stored
// colors, the shading or the shadows moves one by 0.1 or more.
struct ExpectedColor {
  const char* what;
  glm::dvec3 srgb;
};
constexpr ExpectedColor kSky{"sky", {0.769, 0.855, 0.953}};
constexpr ExpectedColor kLitPlane{"lit plane", {0.745, 0.745, 0.745}};
constexpr ExpectedColor kShadowedPlane{"shadowed plane", {0.341, 0.341, 0.341}};
constexpr ExpectedColor kFirst{"first instance", {0.779, 0.508, 0.434}};
constexpr ExpectedColor kSecond{"second instance", {0.493, 0.622, 0.810}};
constexpr double kColorTolerance = 0.02;

// Reads the PNG back and checks it: the size and every byte that was written (the image module's
// writer and reader round-trip 8-bit sRGB exactly), and that it shows the scene, not only has its
// size: each object's mean color as measured (ExpectedColor). Prints what it found.
bool checkPng(const std::string& path, const Rgb8Image& written, const std::vector<Pixel>& pixels) {
  const FloatImage back = readImage(path);
  const bool size_ok = back.width == written.width && back.height == written.height &&
                       back.channels.size() == 3 && back.pixels.size() == written.rgb.size();
  std::printf("host scene: wrote %s (%d x %d, read back %d x %d, %zu channels): %s\n", path.c_str(),
              written.width, written.height, back.width, back.height, back.channels.size(),
              size_ok ? "ok" : "FAILED");
  if (!size_ok) return false;
  int largest_byte_difference = 0;
  // Sums and counts by class: sky, lit plane, shadowed plane, first and second instance.
  glm::dvec3 sum[5] = {};
  size_t count[5] = {};
  for (size_t i = 0; i < pixels.size(); ++i) {
    glm::dvec3 rgb;
    for (size_t k = 0; k < 3; ++k) {
      const float v = back.pixels[3 * i + k];
      largest_byte_difference = std::max(
          largest_byte_difference, std::abs(int(std::lround(v * 255.0f)) - written.rgb[3 * i + k]));
      rgb[int(k)] = double(v);
    }
    const Pixel& px = pixels[i];
    const int c = px.object == Object::Miss    ? 0
                  : px.object == Object::Plane ? (px.lit ? 1 : 2)
                  : px.object == Object::First ? 3
                                               : 4;
    sum[c] += rgb;
    ++count[c];
  }
  const bool bytes_ok = largest_byte_difference == 0;
  std::printf("host scene: PNG bytes as written, largest difference %d: %s\n",
              largest_byte_difference, bytes_ok ? "ok" : "FAILED");
  bool colors_ok = true;
  const ExpectedColor* expected[5] = {&kSky, &kLitPlane, &kShadowedPlane, &kFirst, &kSecond};
  for (int c = 0; c < 5; ++c) {
    const glm::dvec3 mean = count[c] ? sum[c] / double(count[c]) : glm::dvec3(-1.0);
    const glm::dvec3 e = expected[c]->srgb;
    const double off =
        std::max({std::abs(mean.x - e.x), std::abs(mean.y - e.y), std::abs(mean.z - e.z)});
    const bool ok = off <= kColorTolerance;
    colors_ok &= ok;
    std::printf(
        "host scene: PNG %s, %zu pixels, mean sRGB (%.3f, %.3f, %.3f), need (%.3f, %.3f, %.3f)"
        " within %.2f: %s\n",
        expected[c]->what, count[c], mean.x, mean.y, mean.z, e.x, e.y, e.z, kColorTolerance,
        ok ? "ok" : "FAILED");
  }
  return bytes_ok && colors_ok;
}

}  // namespace

bool renderHostScene(const Mesh& mesh, const Representation& rep, const std::string& png_path) {
  // The host's own device: nothing of cuberelief's EmbreeDevice, as an application has it.
  RTCDevice device = rtcNewDevice(nullptr);
  if (!device) throw Error(ExitCode::Failure, "rtcNewDevice failed");
  const ReliefGeometry relief(rep);
  RTCScene relief_object = rtcNewScene(device);
  relief.attach(device, relief_object);
  rtcCommitScene(relief_object);
  RTCScene triangle_object = triangleScene(device, mesh);

  const Placement place = placement(mesh);
  const float r = 0.5f * mesh.bounds.extent().y;
  const HostScene relief_scene = hostScene(device, relief_object, place, 8.0f * r);
  const HostScene triangle_scene = hostScene(device, triangle_object, place, 8.0f * r);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE)
    throw Error(ExitCode::Failure, "Embree could not build the host's scenes");

  Camera camera;
  camera.eye = glm::vec3(0.0f, 2.6f * r, 6.0f * r);
  camera.target = glm::vec3(0.0f, 0.5f * r, 0.0f);
  camera.fov_y_deg = 40.0f;
  camera.width = kWidth;
  camera.height = kHeight;
  const std::vector<Pixel> with_relief = render(relief_scene, place, camera, &relief, mesh);
  const std::vector<Pixel> with_triangles = render(triangle_scene, place, camera, nullptr, mesh);

  Rgb8Image png;
  png.width = kWidth;
  png.height = kHeight;
  for (const Pixel& px : with_relief)
    for (int k = 0; k < 3; ++k) png.rgb.push_back(toSrgb8(px.color[k]));
  writeRgb8Image(png, png_path);
  const bool png_ok = checkPng(png_path, png, with_relief);

  size_t count[4] = {0, 0, 0, 0}, plane_shadowed = 0;
  size_t same_object = 0, both_on_instance = 0, close = 0, same_shadow = 0, both_hit = 0;
  float worst = 0.0f;
  const float tol = kPositionTolCells * rep.cell_size * place.largest_stretch;
  for (size_t i = 0; i < with_relief.size(); ++i) {
    const Pixel& a = with_relief[i];
    const Pixel& b = with_triangles[i];
    ++count[int(a.object)];
    plane_shadowed += a.object == Object::Plane && !a.lit;
    if (a.object != b.object) continue;
    ++same_object;
    if (a.object == Object::Miss) continue;
    ++both_hit;
    same_shadow += a.lit == b.lit;
    if (a.object == Object::Plane) continue;
    ++both_on_instance;
    const float d = glm::length(a.p - b.p);
    close += d <= tol;
    worst = std::max(worst, d);
  }
  const double pixels = double(with_relief.size());
  const double plane_share = double(count[int(Object::Plane)]) / pixels;
  const double first_share = double(count[int(Object::First)]) / pixels;
  const double second_share = double(count[int(Object::Second)]) / pixels;
  const double shadow_share =
      count[int(Object::Plane)] ? double(plane_shadowed) / double(count[int(Object::Plane)]) : 0.0;
  const bool coverage_ok = plane_share >= kMinPlaneShare && first_share >= kMinInstanceShare &&
                           second_share >= kMinInstanceShare && shadow_share >= kMinShadowShare;
  std::printf(
      "host scene: pixels on the plane %.3f (need %.2f), first instance %.3f, second %.3f"
      " (need %.2f each), shadowed plane pixels %.3f (need %.2f): %s\n",
      plane_share, kMinPlaneShare, first_share, second_share, kMinInstanceShare, shadow_share,
      kMinShadowShare, coverage_ok ? "ok" : "FAILED");

  const double object_agreement = double(same_object) / pixels;
  const double position_agreement =
      both_on_instance ? double(close) / double(both_on_instance) : 0.0;
  const double shadow_agreement = both_hit ? double(same_shadow) / double(both_hit) : 0.0;
  const bool agree_ok = object_agreement >= kMinSameObject &&
                        position_agreement >= kMinSamePosition &&
                        shadow_agreement >= kMinSameShadow;
  std::printf(
      "host scene, relief vs triangles: same object %.5f (need %.4f), instance points within"
      " %g of each other %.5f (need %.4f), largest difference %g (%.5f cells), same shadow"
      " %.5f (need %.4f): %s\n",
      object_agreement, kMinSameObject, double(tol), position_agreement, kMinSamePosition,
      double(worst), double(worst / rep.cell_size), shadow_agreement, kMinSameShadow,
      agree_ok ? "ok" : "FAILED");

  for (const HostScene* s : {&relief_scene, &triangle_scene}) rtcReleaseScene(s->top);
  rtcReleaseScene(triangle_object);
  rtcReleaseScene(relief_object);
  rtcReleaseDevice(device);
  return png_ok && coverage_ok && agree_ok;
}
