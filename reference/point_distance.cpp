// SPDX-License-Identifier: MIT
#include <cuberelief/reference/point_distance.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <utility>

#include <tbb/parallel_for.h>

#include <cuberelief/eval/compare.h>
#include <cuberelief/lod/distance_lod.h>
#include <cuberelief/util/stopwatch.h>

namespace cr {

namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// What one point query carries into the callback.
struct QueryState {
  const float* vertices;
  const uint32_t* indices;
  const uint32_t* patch;  // nullptr: no patches
  uint32_t skip;
};

}  // namespace

// Ericson, Real-Time Collision Detection, section 5.1.5: find the Voronoi region of the triangle
// that holds p (vertex, edge or face) from the signs of a few dot products, then project there.
glm::vec3 closestPointOnTriangle(glm::vec3 p, glm::vec3 a, glm::vec3 b, glm::vec3 c) {
  const glm::vec3 ab = b - a, ac = c - a, ap = p - a;
  const float d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0f && d2 <= 0.0f) return a;
  const glm::vec3 bp = p - b;
  const float d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0f && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) return a + (d1 / (d1 - d3)) * ab;
  const glm::vec3 cp = p - c;
  const float d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0f && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) return a + (d2 / (d2 - d6)) * ac;
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.0f && (d4 - d3) >= 0.0f && (d5 - d6) >= 0.0f)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const float denom = 1.0f / (va + vb + vc);
  if (!std::isfinite(denom)) return a;  // degenerate triangle: its vertex regions cover it
  return a + ab * (vb * denom) + ac * (vc * denom);
}

PointDistance::PointDistance(EmbreeDevice& device, const std::vector<glm::vec3>& positions,
                             const std::vector<glm::uvec3>& triangles, std::vector<uint32_t> patch)
    : triangle_count_(triangles.size()), patch_(std::move(patch)) {
  RTCDevice dev = device.get();
  scene_ = rtcNewScene(dev);
  if (triangles.empty()) {
    rtcCommitScene(scene_);
    return;
  }
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Embree's own (padded) buffers, which the callback then reads the triangles from.
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), positions.size()));
  auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), triangles.size()));
  device.throwIfError("cannot allocate the Embree buffers for point queries");
  std::memcpy(v, positions.data(), positions.size() * sizeof(glm::vec3));
  std::memcpy(idx, triangles.data(), triangles.size() * sizeof(glm::uvec3));
  vertices_ = v;
  indices_ = idx;
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene_, geom, 0);
  rtcReleaseGeometry(geom);  // the scene keeps it, and with it the buffers
  rtcCommitScene(scene_);
  device.throwIfError("cannot build the Embree scene for point queries");
}

PointDistance::~PointDistance() { rtcReleaseScene(scene_); }

bool PointDistance::query(RTCPointQueryFunctionArguments* args) {
  const auto* s = static_cast<const QueryState*>(args->userPtr);
  const uint32_t prim = args->primID;
  if (s->patch && s->patch[prim] == s->skip) return false;
  const uint32_t* t = s->indices + 3 * size_t(prim);
  auto vertex = [&](uint32_t k) {
    const float* f = s->vertices + 3 * size_t(k);
    return glm::vec3(f[0], f[1], f[2]);
  };
  const glm::vec3 p(args->query->x, args->query->y, args->query->z);
  const float d =
      glm::length(closestPointOnTriangle(p, vertex(t[0]), vertex(t[1]), vertex(t[2])) - p);
  if (!(d < args->query->radius)) return false;
  args->query->radius = d;  // shrinks the search: Embree culls what lies farther
  return true;
}

float PointDistance::distance(glm::vec3 p, float radius, uint32_t skip) const {
  if (triangle_count_ == 0) return kInfinity;
  RTCPointQuery q;
  q.x = p.x;
  q.y = p.y;
  q.z = p.z;
  q.time = 0.0f;
  q.radius = radius;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  QueryState state{vertices_, indices_, patch_.empty() ? nullptr : patch_.data(), skip};
  const bool found = rtcPointQuery(scene_, &q, &context, &PointDistance::query, &state);
  return found ? q.radius : kInfinity;
}

std::vector<float> PointDistance::distances(const std::vector<glm::vec3>& points) const {
  std::vector<float> out(points.size());
  tbb::parallel_for(size_t(0), points.size(), [&](size_t i) { out[i] = distance(points[i]); });
  return out;
}

std::vector<glm::vec3> samplePointsOnMesh(const Mesh& mesh, size_t count, uint64_t seed) {
  std::vector<glm::vec3> out;
  if (mesh.triangles.empty() || count == 0) return out;
  std::vector<double> cdf(mesh.triangles.size());
  double total = 0.0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const glm::uvec3 tri = mesh.triangles[t];
    const glm::dvec3 a(mesh.positions[tri.x]), b(mesh.positions[tri.y]), c(mesh.positions[tri.z]);
    total += 0.5 * glm::length(glm::cross(b - a, c - a));
    cdf[t] = total;
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  out.reserve(count);
  for (size_t k = 0; k < count; ++k) {
    const double r = uniform(rng) * total;
    const size_t t =
        std::min(size_t(std::upper_bound(cdf.begin(), cdf.end(), r) - cdf.begin()), cdf.size() - 1);
    // Uniform on the triangle: sqrt of one variable folds the unit square onto it without bias.
    const double s = std::sqrt(uniform(rng)), w = uniform(rng);
    const glm::uvec3 tri = mesh.triangles[t];
    const glm::dvec3 a(mesh.positions[tri.x]), b(mesh.positions[tri.y]), c(mesh.positions[tri.z]);
    out.push_back(glm::vec3((1.0 - s) * a + s * (1.0 - w) * b + s * w * c));
  }
  return out;
}

DistanceStats distanceStats(std::vector<float> distances, double scale) {
  DistanceStats s;
  s.points = distances.size();
  if (distances.empty()) return s;
  const Distribution d = summarize(distances);  // nearest-rank percentiles, as compare's
  s.mean = d.mean / scale;
  s.p99 = d.p99 / scale;
  s.max = d.max / scale;
  return s;
}

namespace {

nlohmann::json finiteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json distanceStatsJson(const DistanceStats& s) {
  return {{"points", s.points},
          {"mean", finiteOrNull(s.mean)},
          {"p99", finiteOrNull(s.p99)},
          {"max", finiteOrNull(s.max)}};
}

SurfaceDistance measureSurfaceDistance(EmbreeDevice& device, const Mesh& original,
                                       const PointDistance& original_bvh,
                                       const Mesh& reconstruction, size_t samples, uint64_t seed) {
  const auto t0 = std::chrono::steady_clock::now();
  const double diagonal = double(original.bounds.diagonal());
  SurfaceDistance out;
  out.to_original = distanceStats(original_bvh.distances(reconstruction.positions), diagonal);
  out.surface_to_original = distanceStats(
      original_bvh.distances(samplePointsOnMesh(reconstruction, samples, seed)), diagonal);
  const PointDistance rec(device, reconstruction.positions, reconstruction.triangles);
  out.from_original =
      distanceStats(rec.distances(samplePointsOnMesh(original, samples, seed)), diagonal);
  out.seconds = secondsSince(t0);
  return out;
}

CrackStats measureCracks(EmbreeDevice& device, const ReconstructedMesh& rec) {
  const Mesh& m = rec.mesh;
  const std::vector<BoundaryEdge> boundary = boundaryEdges(m, rec.triangle_layer);
  CrackStats s;
  s.boundary_edges = boundary.size();
  if (boundary.empty()) return s;
  const PointDistance others(device, m.positions, m.triangles, rec.triangle_layer);
  const float texel = rec.texel_world;
  const float radius = kCrackSearchTexels * texel;
  std::vector<float> gap(boundary.size());
  tbb::parallel_for(size_t(0), boundary.size(), [&](size_t k) {
    const glm::vec3 a = m.positions[boundary[k].a], b = m.positions[boundary[k].b];
    const uint32_t patch = boundary[k].layer;
    float g = 0.0f;
    for (const glm::vec3& p : {a, b, 0.5f * (a + b)})
      g = std::max(g, std::min(others.distance(p, radius, patch), radius));
    gap[k] = g / texel;
  });
  double crackSum = 0.0;
  for (float g : gap)
    if (g > 1.0f) {
      ++s.cracks;
      crackSum += g;
    }
  s.mean_crack_texels = s.cracks ? crackSum / double(s.cracks) : 0.0;
  const DistanceStats d = distanceStats(gap, 1.0);
  s.max_texels = d.max;
  s.p99_texels = d.p99;
  return s;
}

nlohmann::json crackStatsJson(const CrackStats& s) {
  return {{"boundary_edges", s.boundary_edges},
          {"cracks", s.cracks},
          {"max_texels", s.max_texels},
          {"p99_texels", s.p99_texels},
          {"mean_crack_texels", s.mean_crack_texels}};
}

nlohmann::json reconstructionLevelJson(const ReconstructedMesh& rec, const CrackStats& cracks,
                                       const std::optional<SurfaceDistance>& distance) {
  nlohmann::json j = {{"level", rec.level},
                      {"size", rec.size},
                      {"vertices", rec.mesh.positions.size()},
                      {"faces", rec.mesh.triangles.size()},
                      {"quads", rec.quads},
                      {"corner_triangles", rec.corner_triangles},
                      {"jump_groups", rec.jump_groups},
                      {"isolated_texels", rec.isolated_texels},
                      {"fold_quads", rec.fold_quads},
                      {"texel_world", rec.texel_world},
                      {"cracks", crackStatsJson(cracks)},
                      {"seconds", rec.seconds}};
  if (distance) {
    j["to_original"] = distanceStatsJson(distance->to_original);
    j["surface_to_original"] = distanceStatsJson(distance->surface_to_original);
    j["from_original"] = distanceStatsJson(distance->from_original);
    j["hausdorff"] = finiteOrNull(std::max(distance->to_original.max, distance->from_original.max));
    j["measure_seconds"] = distance->seconds;
  }
  return j;
}

nlohmann::json reconstructionJson(EmbreeDevice& device, const Representation& rep,
                                  const Mesh& original, size_t samples, uint64_t seed,
                                  bool progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const PointDistance originalBvh(device, original.positions, original.triangles);
  const std::vector<DistanceLevel> levels = buildDistanceLevels(rep, maxDistanceLevels(rep));
  const double levelSeconds = secondsSince(t0);
  nlohmann::json out = {{"bbox_diagonal", original.bounds.diagonal()},
                        {"samples", samples},
                        {"seed", seed},
                        {"texture_size", rep.texture_size},
                        {"grid_n", rep.grid_n},
                        {"levels_seconds", levelSeconds},
                        {"levels", nlohmann::json::array()}};
  for (size_t l = 0; l < levels.size(); ++l) {
    const ReconstructedMesh rec = reconstructMesh(rep, levels[l], int(l));
    const CrackStats cracks = measureCracks(device, rec);
    const SurfaceDistance d =
        measureSurfaceDistance(device, original, originalBvh, rec.mesh, samples, seed);
    out["levels"].push_back(reconstructionLevelJson(rec, cracks, d));
    if (progress)
      std::fprintf(stderr,
                   "  level %zu (%d x %d): %zu faces, %llu cracks, p99 to original %.2e (vertices) "
                   "%.2e (surface), "
                   "from original %.2e\n",
                   l, rec.size, rec.size, rec.mesh.triangles.size(),
                   static_cast<unsigned long long>(cracks.cracks), d.to_original.p99,
                   d.surface_to_original.p99, d.from_original.p99);
  }
  return out;
}

}  // namespace cr
