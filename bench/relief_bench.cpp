// SPDX-License-Identifier: MIT
// Relief backend throughput on the same batches as the Embree benchmarks (bench_main.cpp): the
// primary rays of standard view 6 at 512 x 512, and the reflected and refracted rays the integrator
// spawns from Embree's hits (bench_models.cpp; "refracted" is the ray leaving the object after
// Embree's inside leg, as in the Embree table). Spawning from Embree's hits rather than each
// backend's own gives every backend exactly the same rays, so the figures compare intersection
// speed alone. The representation is built once per model at the default options (grid auto).
//
// Backends: the CPU relief search (ReliefCpuBackend, all cores through TBB) and the GPU one
// (ReliefGpuBackend): its compute path for every kind, and the paper's fragment path (rasterized
// cell boxes) for primary rays. The GPU benchmarks need a GL context (Mesa llvmpipe is enough) and
// are skipped with the reason when none can be made; their label is GL_RENDERER.
#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_models.h"
#include "camera.h"
#include "error.h"
#include "gl_context.h"
#include "integrator.h"
#include "relief_cpu.h"
#include "relief_gpu.h"

namespace {

using namespace cr;

constexpr int kImageSide = 512;
constexpr int kView = 6;

// One context for the process, current on the main thread, where the benchmarks run (none uses
// ->Threads()), and the backends on it, made on first use. The backends are declared after the
// context, so they are destroyed first, while it is still current.
struct GpuState {
  std::unique_ptr<GlContext> context;
  std::string failure;  // why there is no context
  std::map<std::string, std::unique_ptr<ReliefGpuBackend>> backends;
};

GpuState& gpuState() {
  static GpuState state = [] {
    GpuState s;
    try {
      s.context = std::make_unique<GlContext>();
    } catch (const Error& e) {
      s.failure = e.what();
    }
    return s;
  }();
  return state;
}

// The model's backend, or null with `failure` saying why.
ReliefGpuBackend* gpuBackend(const std::string& model_name, std::string& failure) {
  GpuState& gpu = gpuState();
  failure = gpu.failure;
  if (!gpu.context) return nullptr;
  auto& slot = gpu.backends[model_name];
  if (!slot) {
    try {
      slot = std::make_unique<ReliefGpuBackend>(*gpu.context,
                                                bench::model(model_name).representation());
    } catch (const Error& e) {
      failure = e.what();
      gpu.backends.erase(model_name);
      return nullptr;
    }
  }
  return slot.get();
}

BatchHints hintsFor(RayKind kind) {
  return kind == RayKind::Primary ? BatchHints{true, kImageSide} : BatchHints{};
}

// The counters of bench_main.cpp's Embree benchmarks, plus the relief search's cost per ray.
void addCounters(benchmark::State& state, bench::Model& m, const RayPass& pass,
                 const std::vector<Hit>& hits) {
  size_t hit_count = 0;
  double samples = 0.0;
  for (const Hit& h : hits) {
    hit_count += h.hit;
    samples += h.samples;
  }
  const double rays = double(std::max<size_t>(1, pass.active));
  state.counters["rays_per_second"] =
      benchmark::Counter(double(pass.active), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit_fraction"] = double(hit_count) / rays;
  state.counters["samples_per_ray"] = samples / rays;
  state.counters["rays"] = double(pass.active);
  state.counters["faces"] = double(m.mesh().faceCount());
  state.counters["N"] = double(m.representation().grid_n);
}

void reliefCpuBench(benchmark::State& state, const std::string& model_name, RayKind kind) {
  bench::Model& m = bench::model(model_name);
  const RayPass& pass = m.batches(kImageSide).pass(kind);
  ReliefCpuBackend backend(m.representation());
  std::vector<Hit> hits(pass.rays.size());
  for (auto _ : state) {
    backend.trace(pass.rays, hits, hintsFor(kind));
    benchmark::DoNotOptimize(hits.data());
  }
  addCounters(state, m, pass, hits);
}

void reliefGpuBench(benchmark::State& state, const std::string& model_name, RayKind kind,
                    PrimaryPath path) {
  std::string failure;
  ReliefGpuBackend* backend = gpuBackend(model_name, failure);
  if (!backend) {
    state.SkipWithError(("no relief GPU backend: " + failure).c_str());
    return;
  }
  bench::Model& m = bench::model(model_name);
  const RayPass& pass = m.batches(kImageSide).pass(kind);
  // The camera bench_models.cpp made the primary rays with: the fragment path rasterizes it.
  backend->setCamera(standardView(kView, m.mesh().bounds, kImageSide, kImageSide));
  backend->setPrimaryPath(path);
  backend->warmUp(path == PrimaryPath::Fragment);
  backend->resetTimings();
  std::vector<Hit> hits(pass.rays.size());
  for (auto _ : state) {
    backend->trace(pass.rays, hits, hintsFor(kind));
    benchmark::DoNotOptimize(hits.data());
  }
  if (backend->lastTiming().path != path) {
    state.SkipWithError((std::string("the batch took the ") +
                         primaryPathName(backend->lastTiming().path) + " path, not the " +
                         primaryPathName(path) + " one")
                            .c_str());
    return;
  }
  addCounters(state, m, pass, hits);
  // Dispatch or draw until its fence: the search without uploading rays and reading hits back.
  const ReliefGpuTiming& total = backend->totalTiming();
  state.counters["device_rays_per_second"] =
      total.device_seconds > 0.0 ? double(total.rays) / total.device_seconds : 0.0;
  state.SetLabel(gpuState().context->renderer());
}

[[maybe_unused]] const bool registered = [] {
  for (const std::string name : {"bunny00"})
    for (RayKind kind : {RayKind::Primary, RayKind::Reflected, RayKind::Refracted}) {
      const std::string prefix = "relief/" + name + "/" + rayKindName(kind) + "/";
      const std::string size = std::to_string(kImageSide);
      benchmark::RegisterBenchmark((prefix + "cpu/" + size).c_str(),
                                   [=](benchmark::State& s) { reliefCpuBench(s, name, kind); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
      std::vector<PrimaryPath> paths = {PrimaryPath::Compute};
      if (kind == RayKind::Primary) paths.push_back(PrimaryPath::Fragment);
      for (PrimaryPath path : paths)
        benchmark::RegisterBenchmark(
            (prefix + "gpu-" + primaryPathName(path) + "/" + size).c_str(),
            [=](benchmark::State& s) { reliefGpuBench(s, name, kind, path); })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
  return true;
}();

}  // namespace
