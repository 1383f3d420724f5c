// SPDX-License-Identifier: MIT
#include <cuberelief/construction/probe_error.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/search/relief_cpu.h>

namespace cr {

namespace {

// splitmix64 of (seed, index, stream): a counter-based generator, so ray i is the same whatever
// the thread count and order.
uint64_t mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
double uniform(uint64_t seed, uint64_t index, uint64_t stream) {
  return double(mix(seed ^ mix(index * 4 + stream)) >> 11) * 0x1.0p-53;  // [0, 1)
}

float nearestRank(const std::vector<float>& sorted, double q) {
  if (sorted.empty()) return 0.0f;
  const size_t rank = size_t(std::ceil(q * double(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank > 0 ? rank - 1 : 0)];
}

}  // namespace

std::vector<Ray> probeRays(const Bounds3& bounds, size_t count, uint64_t seed) {
  const glm::dvec3 center = glm::dvec3(bounds.center());
  const double diagonal = std::max(double(bounds.diagonal()), 1e-30);
  // 1% past the bounding sphere, so a line tangent to the box is still sampled.
  const double radius = 0.505 * diagonal;
  std::vector<Ray> rays(count);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 4096), [&](const auto& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const double z = 1.0 - 2.0 * uniform(seed, i, 0);
      const double phi = 2.0 * M_PI * uniform(seed, i, 1);
      const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
      const glm::dvec3 d(s * std::cos(phi), s * std::sin(phi), z);
      // An orthonormal basis around d (Duff et al. 2017, "Building an orthonormal basis,
      // revisited").
      const double sign = std::copysign(1.0, d.z);
      const double a = -1.0 / (sign + d.z);
      const double b = d.x * d.y * a;
      const glm::dvec3 u(1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x);
      const glm::dvec3 v(b, sign + d.y * d.y * a, -d.y);
      const double r = radius * std::sqrt(uniform(seed, i, 2));
      const double psi = 2.0 * M_PI * uniform(seed, i, 3);
      const glm::dvec3 offset = r * (std::cos(psi) * u + std::sin(psi) * v);
      // The origin two diagonals back: outside any grid that covers the box (a cube of at most
      // one diagonal a side, so within sqrt(3)/2 diagonals of the center).
      Ray& ray = rays[i];
      ray.o = glm::vec3(center + offset - 2.0 * diagonal * d);
      ray.d = glm::vec3(d);
      ray.tmin = 0.0f;
      ray.tmax = float(4.0 * diagonal);
    }
  });
  return rays;
}

double MeasuredError::score(float p99Budget, float disagreementBudget) const {
  const double a =
      p99Budget > 0.0f ? double(p99) / double(p99Budget) : (p99 > 0.0f ? INFINITY : 0.0);
  const double dis = disagreement();
  const double b =
      disagreementBudget > 0.0f ? dis / double(disagreementBudget) : (dis > 0.0 ? INFINITY : 0.0);
  return std::max(a, b);
}

std::string MeasuredError::describe() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "p99 %.3f%%, %.3f%% of rays disagree", 100.0 * double(p99),
                100.0 * disagreement());
  return buf;
}

ProbeReference traceProbeReference(const EmbreeScene& scene, size_t count) {
  ProbeReference ref;
  ref.rays = probeRays(scene.mesh().bounds, count);
  ref.diagonal = std::max(scene.mesh().bounds.diagonal(), 1e-30f);
  ref.t.assign(count, -1.0f);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 1024), [&](const auto& range) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const Ray& r = ref.rays[i];
      RTCRayHit rh;
      setRtcRay(rh, r.o, r.d, r.tmin, r.tmax);
      rtcIntersect1(scene.get(), &ctx, &rh);
      if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) ref.t[i] = rh.ray.tfar;
    }
  });
  return ref;
}

MeasuredError measureError(const Representation& rep, const ProbeReference& reference) {
  // The linear search: it needs no skip tables, whose build costs more than the trace at
  // N >= 8 (1.1 s against 0.6 s at N = 16 on knot1), and it finds the skip search's hits (the two
  // agree on at least 99.99% of rays, ReliefSkip tests).
  ReliefSearchOptions search;
  search.search = ReliefSearch::Linear;
  ReliefCpuBackend relief(rep, search);
  std::vector<Hit> hits(reference.rays.size());
  relief.trace(reference.rays, hits, BatchHints{});
  MeasuredError e;
  e.rays = reference.rays.size();
  std::vector<float> errors;
  for (size_t i = 0; i < hits.size(); ++i) {
    const bool ref = reference.t[i] >= 0.0f;
    const bool rel = hits[i].hit;
    if (ref || rel) ++e.hit_rays;
    if (ref && rel)
      errors.push_back(std::abs(hits[i].t - reference.t[i]) / reference.diagonal);
    else if (rel)
      ++e.relief_only;
    else if (ref)
      ++e.reference_only;
  }
  std::sort(errors.begin(), errors.end());
  e.p50 = nearestRank(errors, 0.50);
  e.p90 = nearestRank(errors, 0.90);
  e.p99 = nearestRank(errors, 0.99);
  e.max = errors.empty() ? 0.0f : errors.back();
  return e;
}

}  // namespace cr
