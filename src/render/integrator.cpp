// SPDX-License-Identifier: MIT
#include <cuberelief/render/integrator.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cr {

const char* rayKindName(RayKind k) {
  switch (k) {
    case RayKind::Primary: return "primary";
    case RayKind::Reflected: return "reflected";
    case RayKind::RefractedInside: return "refracted_inside";
    case RayKind::Refracted: return "refracted";
  }
  return "?";
}

glm::vec3 reflectDirection(const glm::vec3& d, const glm::vec3& n) {
  return d - 2.0f * glm::dot(d, n) * n;
}

glm::vec3 validReflection(const glm::vec3& d, const glm::vec3& ng, const glm::vec3& ns) {
  const glm::vec3 r = glm::normalize(reflectDirection(d, ns));
  const float floor = std::min(0.9f * -glm::dot(d, ng), kMinReflectionCosine);
  const float c = glm::dot(r, ng);
  if (c >= floor) return r;
  // Into the tangent plane, then lifted to the floor's cosine: the reflection closest to the
  // mirror one that leaves the triangle it starts on.
  const glm::vec3 tangent = r - c * ng;
  const float len = glm::length(tangent);
  if (!(len > 1e-6f)) return ng;
  return glm::normalize(tangent / len * std::sqrt(std::max(0.0f, 1.0f - floor * floor)) +
                        floor * ng);
}

bool refractDirection(const glm::vec3& d, const glm::vec3& n, float eta, glm::vec3& out) {
  const float cos_i = -glm::dot(d, n);
  const float sin2_t = eta * eta * std::max(0.0f, 1.0f - cos_i * cos_i);
  if (sin2_t >= 1.0f) return false;
  const float cos_t = std::sqrt(1.0f - sin2_t);
  out = glm::normalize(eta * d + (eta * cos_i - cos_t) * n);
  return true;
}

glm::vec3 offsetRayOrigin(const glm::vec3& p, const glm::vec3& n) {
  // Constants from the chapter: below kOrigin the float spacing is too fine for an integer
  // offset to leave the surface's error band, so a fixed float offset is used there.
  constexpr float kOrigin = 1.0f / 32.0f;
  constexpr float kFloatScale = 1.0f / 65536.0f;
  constexpr float kIntScale = 256.0f;
  glm::vec3 out;
  for (int i = 0; i < 3; ++i) {
    const int32_t of = int32_t(kIntScale * n[i]);
    const int32_t bits = std::bit_cast<int32_t>(p[i]);
    // Adding to the bit pattern moves away from zero for positive floats and towards it for
    // negative ones, so the sign of p decides the sign of the integer step.
    const float pi = std::bit_cast<float>(bits + (p[i] < 0.0f ? -of : of));
    out[i] = std::abs(p[i]) < kOrigin ? p[i] + kFloatScale * n[i] : pi;
  }
  return out;
}

void tracePass(RayBackend& backend, RayPass& pass, const BatchHints& hints) {
  const size_t n = pass.rays.size();
  pass.hits.assign(n, Hit{});
  std::vector<uint32_t> live;
  live.reserve(n);
  for (size_t i = 0; i < n; ++i)
    if (pass.rays[i].tmax > pass.rays[i].tmin) live.push_back(uint32_t(i));
  pass.active = live.size();
  pass.hit_count = 0;
  pass.seconds = 0.0;
  if (live.empty()) return;

  const bool all_live = live.size() == n;
  std::vector<Ray> compact;
  std::vector<Hit> compact_hits;
  if (!all_live) {
    compact.reserve(live.size());
    for (uint32_t i : live) compact.push_back(pass.rays[i]);
    compact_hits.resize(live.size());
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (all_live) {
    backend.trace(pass.rays, pass.hits, hints);
  } else {
    // A compacted batch is no longer an image: packet tiles would straddle holes.
    backend.trace(compact, compact_hits, BatchHints{});
  }
  pass.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!all_live)
    for (size_t k = 0; k < live.size(); ++k) pass.hits[live[k]] = compact_hits[k];
  for (const Hit& h : pass.hits) pass.hit_count += h.hit ? 1 : 0;
}

namespace {

Ray inactiveRay() {
  Ray r;
  r.d = glm::vec3(0.0f);
  r.tmin = 0.0f;
  r.tmax = 0.0f;
  return r;
}

Ray spawn(const glm::vec3& p, const glm::vec3& offset_normal, const glm::vec3& dir) {
  Ray r;
  r.o = offsetRayOrigin(p, offset_normal);
  r.d = dir;
  r.tmin = 0.0f;
  r.tmax = std::numeric_limits<float>::infinity();
  return r;
}

// The geometric and shading normals turned to face the incoming direction d.
void facingNormals(const Hit& h, const glm::vec3& d, glm::vec3& ng, glm::vec3& ns) {
  ng = glm::dot(h.ng, d) < 0.0f ? h.ng : -h.ng;
  ns = glm::dot(h.n, ng) > 0.0f ? h.n : -h.n;
}

}  // namespace

std::vector<Ray> spawnReflected(const RayPass& from) {
  std::vector<Ray> out(from.rays.size(), inactiveRay());
  for (size_t i = 0; i < out.size(); ++i) {
    const Hit& h = from.hits[i];
    if (!h.hit) continue;
    glm::vec3 ng, ns;
    facingNormals(h, from.rays[i].d, ng, ns);
    out[i] = spawn(h.p, ng, validReflection(from.rays[i].d, ng, ns));
  }
  return out;
}

std::vector<Ray> spawnRefracted(const RayPass& from, float ior) {
  return spawnRefracted(from, [ior](const Hit&) { return ior; });
}

std::vector<Ray> spawnRefracted(const RayPass& from,
                                const std::function<float(const Hit&)>& ior_of) {
  std::vector<Ray> out(from.rays.size(), inactiveRay());
  for (size_t i = 0; i < out.size(); ++i) {
    const Hit& h = from.hits[i];
    if (!h.hit) continue;
    const float ior = ior_of(h);
    const glm::vec3 d = from.rays[i].d;
    glm::vec3 ng, ns;
    facingNormals(h, d, ng, ns);
    // A front-face hit enters the object; a back-face hit (seen from inside) leaves it.
    const bool entering = glm::dot(h.ng, d) < 0.0f;
    const float eta = entering ? 1.0f / ior : ior;
    glm::vec3 t;
    if (refractDirection(d, ns, eta, t))
      out[i] = spawn(h.p, -ng, t);  // transmitted: offset through the surface
    else
      out[i] = spawn(h.p, ng, validReflection(d, ng, ns));
  }
  return out;
}

RenderResult renderAll(RayBackend& backend, const Camera& camera,
                       const IntegratorOptions& options) {
  RenderResult r;
  r.camera = camera;
  RayPass& primary = r.pass(RayKind::Primary);
  primary.rays = camera.generateRays();
  tracePass(backend, primary, BatchHints{true, camera.width});

  RayPass& reflected = r.pass(RayKind::Reflected);
  reflected.rays = spawnReflected(primary);
  tracePass(backend, reflected, BatchHints{});

  RayPass& inside = r.pass(RayKind::RefractedInside);
  const auto ior_of =
      options.ior_of
          ? options.ior_of
          : std::function<float(const Hit&)>([ior = options.ior](const Hit&) { return ior; });
  inside.rays = spawnRefracted(primary, ior_of);
  tracePass(backend, inside, BatchHints{});

  RayPass& refracted = r.pass(RayKind::Refracted);
  refracted.rays = spawnRefracted(inside, ior_of);
  tracePass(backend, refracted, BatchHints{});
  return r;
}

}  // namespace cr
