// SPDX-License-Identifier: MIT
#include "bench_models.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <time.h>

#include <cuberelief/construction/construction.h>
#include <cuberelief/util/error.h>

namespace cr::bench {

namespace fs = std::filesystem;

namespace {

fs::path dataDir() {
  if (const char* d = std::getenv("CUBERELIEF_DATA")) return d;
  return fs::path(CUBERELIEF_SOURCE_DIR) / "data";
}

Mesh loadModelMesh(const std::string& name) {
  const auto sub = name.rfind("_sub");
  if (sub == std::string::npos) return loadMesh((dataDir() / "meshes" / (name + ".off")).string());
  const std::string base = name.substr(0, sub);
  const int levels = std::atoi(name.c_str() + sub + 4);
  if (levels < 1) throw Error(ExitCode::Usage, "bench model '" + name + "': no subdivision level.");
  const fs::path cached = dataDir() / "generated" / (name + ".ply");
  if (fs::exists(cached)) return loadMesh(cached.string());
  const std::string coarser = levels == 1 ? base : base + "_sub" + std::to_string(levels - 1);
  const Mesh from = loadModelMesh(coarser);
  std::fprintf(stderr, "bench: generating %s (Loop subdivision of %s, %zu faces, 1 level)\n",
               cached.c_str(), coarser.c_str(), from.faceCount());
  Mesh mesh = subdivideLoop(from, 1);
  fs::create_directories(cached.parent_path());
  saveMesh(mesh, cached.string());
  return mesh;
}

int& failures() {
  static int count = 0;
  return count;
}

// The share of useful work when `lanes` consecutive rays run in lock step, each group as long as
// its longest search: sum of samples / (lanes x sum of each group's largest). llvmpipe runs a
// compute shader 8 invocations to a 256-bit vector, consecutive invocations (here consecutive
// rays, pixels along a row for primary rays) in one vector.
double laneEfficiency(const std::vector<Hit>& hits, size_t lanes) {
  double sum = 0.0, padded = 0.0;
  for (size_t base = 0; base < hits.size(); base += lanes) {
    float longest = 0.0f;
    for (size_t i = base; i < std::min(hits.size(), base + lanes); ++i) {
      sum += hits[i].samples;
      longest = std::max(longest, hits[i].samples);
    }
    padded += double(lanes) * longest;
  }
  return padded > 0.0 ? sum / padded : 0.0;
}

struct Resident {
  std::unique_ptr<Model> model;
};

Resident& resident() {
  static Resident r;
  return r;
}

}  // namespace

RayPass compacted(const std::vector<Ray>& rays) {
  RayPass p;
  for (const Ray& r : rays)
    if (r.tmax > r.tmin) p.rays.push_back(r);
  p.active = p.rays.size();
  return p;
}

std::string ImageSize::name() const {
  return width == height ? std::to_string(width)
                         : std::to_string(width) + "x" + std::to_string(height);
}

Camera benchCamera(const Mesh& mesh, ImageSize size) {
  return standardView(kView, mesh.bounds, size.width, size.height);
}

BatchHints hintsFor(RayKind kind, ImageSize size) {
  return kind == RayKind::Primary ? BatchHints{true, size.width} : BatchHints{};
}

EmbreeDevice& embreeDevice() {
  static EmbreeDevice device;
  return device;
}

GlContext* glContext(std::string* failure) {
  struct State {
    std::unique_ptr<GlContext> context;
    std::string failure;
  };
  static State state = [] {
    State s;
    try {
      s.context = std::make_unique<GlContext>();
    } catch (const Error& e) {
      s.failure = e.what();
    }
    return s;
  }();
  if (failure) *failure = state.failure;
  return state.context.get();
}

Model::Model(std::string name, Mesh mesh) : name_(std::move(name)), mesh_(std::move(mesh)) {}

EmbreeBackend& Model::embree() {
  if (!embree_) embree_ = std::make_unique<EmbreeBackend>(embreeDevice(), mesh_);
  return *embree_;
}

const Representation& Model::representation() {
  if (!representation_)
    representation_ = std::make_unique<Representation>(
        buildRepresentation(mesh_, BuildOptions{}, embreeDevice()));
  return *representation_;
}

ReliefGpuBackend* Model::reliefGpu(ReliefSearch search, std::string& failure) {
  std::unique_ptr<ReliefGpuBackend>& gpu = gpu_[int(search)];
  if (gpu) return gpu.get();
  GlContext* context = glContext(&failure);
  if (!context) return nullptr;
  if (!gpu_failure_.empty()) {
    failure = gpu_failure_;
    return nullptr;
  }
  try {
    ReliefSearchOptions options;
    options.search = search;
    gpu = std::make_unique<ReliefGpuBackend>(*context, representation(), options);
  } catch (const Error& e) {
    failure = gpu_failure_ = e.what();
  }
  return gpu.get();
}

const ReliefGeometry& Model::reliefGeometry() {
  if (!relief_geometry_) relief_geometry_ = std::make_unique<ReliefGeometry>(representation());
  return *relief_geometry_;
}

const Batches& Model::batches(ImageSize size) {
  for (const auto& [s, b] : batches_)
    if (s == size) return b;
  Batches b;
  const RenderResult ref = renderAll(embree(), benchCamera(mesh_, size), IntegratorOptions{});
  for (RayKind k :
       {RayKind::Primary, RayKind::Reflected, RayKind::RefractedInside, RayKind::Refracted})
    b.passes[int(k)] = compacted(ref.pass(k).rays);
  batches_.emplace_back(size, std::move(b));
  return batches_.back().second;
}

Model& model(const std::string& name) {
  Resident& r = resident();
  if (r.model && r.model->name() == name) return *r.model;
  r.model.reset();
  r.model = std::make_unique<Model>(name, loadModelMesh(name));
  return *r.model;
}

void releaseModels() { resident().model.reset(); }

void fail(benchmark::State& state, const std::string& why) {
  ++failures();
  state.SkipWithError(why.c_str());
}

int failureCount() { return failures(); }

double processCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double timeTrace(benchmark::State& state, RayBackend& backend, const RayPass& pass, RayKind kind,
                 ImageSize size, std::vector<Hit>& hits) {
  hits.assign(pass.rays.size(), Hit{});
  const double cpu0 = processCpuSeconds();
  for (auto _ : state) {
    backend.trace(pass.rays, hits, hintsFor(kind, size));
    benchmark::DoNotOptimize(hits.data());
  }
  return processCpuSeconds() - cpu0;
}

void addRayCounters(benchmark::State& state, Model& m, const RayPass& pass,
                    const std::vector<Hit>& hits, bool samples, double cpu_seconds) {
  size_t hit_count = 0;
  double sample_sum = 0.0, hit_samples = 0.0;
  for (const Hit& h : hits) {
    hit_count += h.hit;
    sample_sum += h.samples;
    if (h.hit) hit_samples += h.samples;
  }
  const double rays = double(std::max<size_t>(1, pass.active));
  state.counters["rays_per_second"] =
      benchmark::Counter(double(pass.active), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit_fraction"] = double(hit_count) / rays;
  state.counters["rays_per_cpu_second"] =
      cpu_seconds > 0.0 ? double(pass.active) * double(state.iterations()) / cpu_seconds : 0.0;
  if (samples) {
    state.counters["samples_per_ray"] = sample_sum / rays;
    // Where the search spends its samples: rays that hit against rays that leave the grid.
    const size_t misses = pass.active - std::min(hit_count, pass.active);
    state.counters["samples_per_hit"] = hit_count ? hit_samples / double(hit_count) : 0.0;
    state.counters["samples_per_miss"] = misses ? (sample_sum - hit_samples) / double(misses) : 0.0;
    state.counters["lane_efficiency_8"] = laneEfficiency(hits, 8);
  }
  state.counters["rays"] = double(pass.active);
  state.counters["faces"] = double(m.mesh().faceCount());
}

}  // namespace cr::bench
