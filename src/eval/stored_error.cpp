// SPDX-License-Identifier: MIT
// Where the stored surface's error comes from (stored_error.h; paper sections 3.3.2 and 3.4): the
// texel lines traced again between the texel centers and compared, crossing rank by crossing rank,
// with what the relief search reads from the maps there.
#include <cuberelief/eval/stored_error.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/cells.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/construction/sampling.h>
#include <cuberelief/search/relief_cpu_env.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/stopwatch.h>

namespace cr {

void ErrorHistogram::add(float error) {
  int bin = 0;
  if (error >= 1e-10f) {
    const double b = (std::log10(double(error)) - kMinExponent) * kBinsPerDecade;
    bin = std::clamp(1 + int(std::floor(b)), 1, kBins - 1);
  }
  ++counts[size_t(bin)];
  ++total;
  max = std::max(max, error);
}

void ErrorHistogram::merge(const ErrorHistogram& other) {
  for (size_t b = 0; b < counts.size(); ++b) counts[b] += other.counts[b];
  total += other.total;
  max = std::max(max, other.max);
}

float ErrorHistogram::quantile(double q) const {
  if (total == 0) return 0.0f;
  const uint64_t rank = std::max<uint64_t>(1, uint64_t(std::ceil(q * double(total))));
  uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += counts[size_t(b)];
    if (seen < rank) continue;
    if (b == kBins - 1) return max;
    // Bin b >= 1 holds [10^(kMin + (b-1)/k), 10^(kMin + b/k)); bin 0 everything below 10^kMin.
    const float edge = float(std::pow(10.0, double(kMinExponent) + double(b) / kBinsPerDecade));
    return std::min(edge, max);
  }
  return max;
}

void StoredErrorClass::merge(const StoredErrorClass& other) {
  samples += other.samples;
  missing += other.missing;
  bad += other.bad;
  err.merge(other.err);
}

namespace {

enum Property {
  kCase,
  kProjection,
  kCos,
  kBorder,
  kLookup,
  kCrease,
  kSlope,
  kJump,
  kRank,
  kPropertyCount
};
constexpr const char* kPropertyNames[kPropertyCount] = {
    "case", "projection", "cos", "border_texels", "lookup", "crease", "slope", "jump", "rank"};
constexpr int kMaxClasses = kMaxCrossingLayers;
constexpr int kCosNone = 4;  // a missing crossing the mesh does not have: no normal to measure
constexpr int kMaxSamplesPerTexelSide = 64;

std::string className(int property, int c) {
  static const char* const kProjections[] = {"perspective", "axial", "planar", "parallel"};
  static const char* const kCosines[] = {"0.0-0.1", "0.1-0.3", "0.3-0.6", "0.6-1.0", "none"};
  static const char* const kBorders[] = {"0", "1", "2", "3+"};
  static const char* const kSlopes[] = {"00-01", "01-03", "03-10", "10-30", "30+"};
  switch (property) {
    case kCase: return baseCaseName(BaseCase(c));
    case kProjection: return kProjections[c];
    case kCos: return kCosines[c];
    case kBorder: return kBorders[c];
    case kLookup: return c == 0 ? "bilinear" : "nearest";
    case kCrease: return c == 0 ? "smooth" : "crease";
    case kSlope: return kSlopes[c];
    case kJump: return c == 0 ? "no" : "jump";
    default: return std::to_string(c);
  }
}

int cosClass(float cosine) { return cosine < 0.1f ? 0 : cosine < 0.3f ? 1 : cosine < 0.6f ? 2 : 3; }

// One thread's counts: per property and class, and all samples.
struct Tally {
  std::array<std::array<StoredErrorClass, kMaxClasses>, kPropertyCount> by{};
  StoredErrorClass all;
  uint64_t beyond_layers = 0;
  uint64_t tiles = 0, tiles_bad = 0, tiles_discontinuous = 0, tiles_bad_continuous = 0;

  void add(const std::array<int, kPropertyCount>& classes, bool missing, float error, bool bad) {
    auto count = [&](StoredErrorClass& c) {
      if (missing) {
        ++c.missing;
        return;
      }
      ++c.samples;
      c.bad += bad ? 1u : 0u;
      c.err.add(error);
    };
    count(all);
    for (int p = 0; p < kPropertyCount; ++p) count(by[size_t(p)][size_t(classes[size_t(p)])]);
  }
};

// A domain face as the maps hold it: the cell, the face, its map layer and its crossing layers.
struct FaceTask {
  glm::ivec3 cell{0};
  int face = 0;
  int layer = 0;
  int ranks = 1;       // crossing layers stored
  int extra_base = 0;  // crossing m >= 1 is in distance layer extra_base + m
  int base_case = 0;
  glsl::CellProjection projection{};
};

std::vector<FaceTask> faceTasks(const Representation& rep, const Grid& grid) {
  std::vector<FaceTask> tasks;
  tasks.reserve(rep.layer_count);
  for (const GreyCellRecord& g : rep.cells) {
    uint32_t layer = g.first_layer;
    for (int f = 0; f < 6; ++f) {
      if (((g.projection.domainMask >> f) & 1u) == 0) continue;
      FaceTask t;
      t.cell = grid.coords(g.cell);
      t.face = f;
      t.layer = int(layer);
      t.ranks = int(rep.crossingLayers(layer));
      t.extra_base = int(rep.layer_count + rep.extraFirst(layer)) - 1;
      t.base_case = g.base_case;
      t.projection = g.projection;
      tasks.push_back(t);
      ++layer;
    }
  }
  return tasks;
}

// What the four texels the lookup at uv reads (reliefStoredFraction's bilinear patch,
// shaders/relief_trace.glsl) say about the surface there, over the non-empty ones: whether two of
// their stored normals are further apart than acos(cosLimit), and the range of their codes.
struct Patch {
  bool crease = false;
  uint32_t code_range = 0;
};
Patch patchAt(glsl::ReliefCpuEnv& env, int layer, glm::vec2 uv, int mapSize, float cosLimit) {
  const glm::vec2 st = uv * float(mapSize) - glm::vec2(0.5f);
  const glm::ivec2 a =
      glm::clamp(glm::ivec2(glm::floor(st)), glm::ivec2(0), glm::ivec2(mapSize - 2));
  glm::vec3 n[4];
  uint32_t lo = kDistanceEmpty, hi = 0;
  int count = 0;
  for (int k = 0; k < 4; ++k) {
    const glm::ivec2 t = a + glm::ivec2(k % 2, k / 2);
    const uint32_t code = env.reliefDistanceCode(layer, t);
    if (code == kDistanceEmpty) continue;
    lo = std::min(lo, code);
    hi = std::max(hi, code);
    n[count++] = glsl::oct16Unpack(env.reliefNormalCode(layer, t));
  }
  Patch p;
  p.code_range = count ? hi - lo : 0u;
  for (int x = 0; x < count; ++x)
    for (int y = x + 1; y < count; ++y)
      if (glm::dot(n[x], n[y]) < cosLimit) p.crease = true;
  return p;
}

// The patch's slope: the range of its stored distances over a texel's width, both cell-local.
// Classes at 1, 3, 10, 30: the tangent of 45, 72, 84 and 88 degrees between line and surface.
int slopeClass(float slope) {
  return slope < 1.0f ? 0 : slope < 3.0f ? 1 : slope < 10.0f ? 2 : slope < 30.0f ? 3 : 4;
}

// A jump: the patch is much steeper than the mesh's surface at the sample, so its four texels hold
// crossings of different sheets (or of both sides of a fold), not one sheet's slope. A sheet at
// angle theta to the line rises tan(theta) per texel under a parallel projection; a perspective or
// axial line's turning adds about one more; the factor 4 and the 2 leave room for both and for
// the surface's own curvature over the patch. Without a mesh crossing (missing), slope 10 is the
// limit (|cos| 0.1).
bool isJump(float slope, bool hasMesh, float cosine) {
  if (!hasMesh) return slope >= 10.0f;
  const float c = std::max(cosine, 1e-3f);
  return slope > 4.0f * std::sqrt(std::max(0.0f, 1.0f - c * c)) / c + 2.0f;
}

// What one sample needs beyond its line: the maps, the tracer, the mesh and the units. The host's
// lookups are members that are not const (they only read): each task works on its own copy.
struct SampleContext {
  glsl::ReliefCpuEnv env;
  const LineTracer& tracer;
  const Mesh& mesh;
  int map_size;
  float cell_size;
  float diagonal;
  float bad_fraction;
  float crease_cos;
};

glm::vec3 geometricNormal(const Mesh& mesh, uint32_t prim) {
  const glm::uvec3 t = mesh.triangles[prim];
  const glm::vec3 c = glm::cross(mesh.positions[t.y] - mesh.positions[t.x],
                                 mesh.positions[t.z] - mesh.positions[t.x]);
  const float l = glm::length(c);
  return l > 0.0f ? c / l : glm::vec3(0.0f);
}

// Traces the line of face point uv (in texel (i, j)) and compares each stored crossing rank with
// the mesh's crossing of that rank.
// What a sample saw, for its tile (StoredErrorReport's tile counts).
constexpr uint32_t kSawBad = 1u, kSawDiscontinuity = 2u;

// Returns what it saw (kSaw* bits).
uint32_t measureSample(SampleContext& s, const FaceTask& f, glm::ivec2 texel, glm::vec2 uv,
                       Tally& tally) {
  const glsl::ProjectionLine line = glsl::projectionLine(f.projection, f.face, uv);
  Crossing crossings[kMaxCrossingsPerLine];
  const int found = s.tracer.traceLine(f.cell, line, crossings);
  const int T = s.map_size;
  std::array<int, kPropertyCount> classes{};
  classes[kCase] = f.base_case;
  classes[kProjection] = f.projection.kind;
  classes[kBorder] = std::min({texel.x, T - 1 - texel.x, texel.y, T - 1 - texel.y, 3});
  uint32_t saw = 0;
  for (int m = 0; m < f.ranks; ++m) {
    const int layer = m == 0 ? f.layer : f.extra_base + m;
    const float stored = s.env.reliefStoredFraction(layer, uv, T);
    const bool hasStored = stored >= 0.0f, hasMesh = m < found;
    if (!hasStored && !hasMesh) continue;
    classes[kLookup] = s.env.reliefBilinearAt(layer, uv, T) ? 0 : 1;
    const Patch patch = patchAt(s.env, layer, uv, T, s.crease_cos);
    classes[kCrease] = patch.crease ? 1 : 0;
    classes[kRank] = m;
    float cosine = 0.0f;
    if (hasMesh) {
      cosine = std::abs(glm::dot(geometricNormal(s.mesh, crossings[m].prim), line.dir));
    }
    classes[kCos] = hasMesh ? cosClass(cosine) : kCosNone;
    const float slope = float(patch.code_range) / float(kDistanceMaxCode) * line.length * float(T);
    classes[kSlope] = slopeClass(slope);
    classes[kJump] = isJump(slope, hasMesh, cosine) ? 1 : 0;
    if (classes[kJump] == 1 || classes[kCrease] == 1) saw |= kSawDiscontinuity;
    if (!hasStored || !hasMesh) {
      tally.add(classes, true, 0.0f, false);
      continue;
    }
    const float along = std::abs(stored * line.length - crossings[m].dist) * s.cell_size;
    const float error = along * cosine / s.diagonal;
    tally.add(classes, false, error, error > s.bad_fraction);
    if (error > s.bad_fraction) saw |= kSawBad;
  }
  tally.beyond_layers += uint64_t(std::max(0, found - f.ranks));
  return saw;
}

void measureFace(SampleContext& s, const FaceTask& f, int K, int tile, Tally& tally) {
  const int T = s.map_size;
  for (int tj = 0; tj < T; tj += tile)
    for (int ti = 0; ti < T; ti += tile) {
      uint32_t saw = 0;
      for (int j = tj; j < std::min(T, tj + tile); ++j)
        for (int i = ti; i < std::min(T, ti + tile); ++i)
          for (int b = 0; b < K; ++b)
            for (int a = 0; a < K; ++a) {
              const glm::vec2 uv((float(i) + (float(a) + 0.5f) / float(K)) / float(T),
                                 (float(j) + (float(b) + 0.5f) / float(K)) / float(T));
              saw |= measureSample(s, f, {i, j}, uv, tally);
            }
      ++tally.tiles;
      tally.tiles_bad += (saw & kSawBad) ? 1u : 0u;
      tally.tiles_discontinuous += (saw & kSawDiscontinuity) ? 1u : 0u;
      tally.tiles_bad_continuous += saw == kSawBad ? 1u : 0u;
    }
}

StoredErrorReport collect(tbb::enumerable_thread_specific<Tally>& tallies) {
  StoredErrorReport r;
  Tally sum;
  for (const Tally& t : tallies) {
    sum.all.merge(t.all);
    sum.beyond_layers += t.beyond_layers;
    sum.tiles += t.tiles;
    sum.tiles_bad += t.tiles_bad;
    sum.tiles_discontinuous += t.tiles_discontinuous;
    sum.tiles_bad_continuous += t.tiles_bad_continuous;
    for (size_t p = 0; p < size_t(kPropertyCount); ++p)
      for (size_t c = 0; c < size_t(kMaxClasses); ++c) sum.by[p][c].merge(t.by[p][c]);
  }
  r.all = sum.all;
  r.beyond_layers = sum.beyond_layers;
  r.tiles = sum.tiles;
  r.tiles_bad = sum.tiles_bad;
  r.tiles_discontinuous = sum.tiles_discontinuous;
  r.tiles_bad_continuous = sum.tiles_bad_continuous;
  for (int p = 0; p < kPropertyCount; ++p) {
    std::map<std::string, StoredErrorClass>& classes = r.by[kPropertyNames[p]];
    for (int c = 0; c < kMaxClasses; ++c) {
      const StoredErrorClass& k = sum.by[size_t(p)][size_t(c)];
      if (k.samples + k.missing > 0) classes[className(p, c)] = k;
    }
  }
  return r;
}

}  // namespace

StoredErrorReport measureStoredError(const Representation& rep, const Mesh& mesh,
                                     const StoredErrorOptions& options) {
  const int K = options.samples_per_texel_side;
  if (K < 1 || K > kMaxSamplesPerTexelSide)
    throw Error(ExitCode::BadInput, "samples per texel side " + std::to_string(K) +
                                        ": expected 1 to " +
                                        std::to_string(kMaxSamplesPerTexelSide));
  if (mesh.triangles.empty()) throw Error(ExitCode::BadInput, "the mesh has no triangles");
  const float diagonal = mesh.bounds.diagonal();
  if (!(diagonal > 0.0f)) throw Error(ExitCode::BadInput, "the mesh's bounding box has no extent");
  const auto t0 = std::chrono::steady_clock::now();
  EmbreeDevice device;
  const EmbreeScene scene(device, mesh);
  Grid grid;
  grid.lo = rep.grid_lo;
  grid.cellSize = rep.cell_size;
  grid.n = rep.grid_n;
  // Single rays: the packet path gives the same crossings, and each sample's line is its own.
  const LineTracer tracer(scene, grid, TraceCall::Single);
  const std::vector<FaceTask> tasks = faceTasks(rep, grid);
  const int tile = std::clamp(options.tile_texels, 1, rep.texture_size);
  const float creaseCos = std::cos(glm::radians(options.crease_degrees));
  const SampleContext context{reliefCpuEnv(rep, nullptr, nullptr),
                              tracer,
                              mesh,
                              rep.texture_size,
                              rep.cell_size,
                              diagonal,
                              options.bad_fraction,
                              creaseCos};
  tbb::enumerable_thread_specific<Tally> tallies;
  std::atomic<size_t> done{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tasks.size(), 1),
                    [&](const tbb::blocked_range<size_t>& range) {
                      Tally& tally = tallies.local();
                      SampleContext local = context;
                      for (size_t f = range.begin(); f < range.end(); ++f) {
                        measureFace(local, tasks[f], K, tile, tally);
                        const size_t d = ++done;
                        if (options.progress) options.progress(d, tasks.size());
                      }
                    });
  StoredErrorReport r = collect(tallies);
  r.grid_n = rep.grid_n;
  r.map_size = rep.texture_size;
  r.samples_per_texel_side = K;
  r.tile_texels = tile;
  r.diagonal = diagonal;
  r.bad_fraction = options.bad_fraction;
  r.faces = tasks.size();
  r.lines =
      uint64_t(tasks.size()) * uint64_t(rep.texture_size * K) * uint64_t(rep.texture_size * K);
  r.seconds = secondsSince(t0);
  return r;
}

namespace {

nlohmann::json classJson(const StoredErrorClass& c, const StoredErrorClass& all) {
  auto share = [](uint64_t part, uint64_t whole) {
    return whole ? double(part) / double(whole) : 0.0;
  };
  return {{"samples", c.samples},
          {"missing", c.missing},
          {"bad", c.bad},
          {"share_samples", share(c.samples, all.samples)},
          {"share_bad", share(c.bad, all.bad)},
          {"share_missing", share(c.missing, all.missing)},
          {"p50", c.err.quantile(0.5)},
          {"p90", c.err.quantile(0.9)},
          {"p99", c.err.quantile(0.99)},
          {"max", c.err.max}};
}

}  // namespace

nlohmann::json storedErrorJson(const StoredErrorReport& r) {
  nlohmann::json by = nlohmann::json::object();
  for (const auto& [property, classes] : r.by) {
    nlohmann::json p = nlohmann::json::object();
    for (const auto& [name, c] : classes) p[name] = classJson(c, r.all);
    by[property] = p;
  }
  nlohmann::json j = {{"grid_n", r.grid_n},
                      {"map_size", r.map_size},
                      {"samples_per_texel_side", r.samples_per_texel_side},
                      {"bbox_diagonal", r.diagonal},
                      {"bad_fraction", r.bad_fraction},
                      {"faces", r.faces},
                      {"lines", r.lines},
                      {"beyond_layers", r.beyond_layers},
                      {"tile_texels", r.tile_texels},
                      {"tiles", r.tiles},
                      {"tiles_bad", r.tiles_bad},
                      {"tiles_discontinuous", r.tiles_discontinuous},
                      {"tiles_bad_continuous", r.tiles_bad_continuous},
                      {"seconds", r.seconds},
                      {"all", classJson(r.all, r.all)},
                      {"by", by}};
  return j;
}

}  // namespace cr
