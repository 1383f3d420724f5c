// SPDX-License-Identifier: MIT
// Relief backend throughput on the same batches as the Embree benchmarks (bench_models.h): the
// primary rays of standard view 6, and the reflected and refracted rays the integrator spawns from
// Embree's hits ("refracted" is the ray leaving the object after Embree's inside leg). The
// representation is built once per model at the default options (grid auto).
//
// Backends: the GPU one (ReliefGpuBackend), its compute path for every kind (the headline) and the
// paper's fragment path (rasterized cell boxes) for primary rays; the CPU relief search
// (ReliefCpuBackend, all cores through TBB) at 512 x 512. Each with the skip search (the default,
// shaders/relief_skip.glsl), and at 512 x 512 also with the linear search it replaced
// (`-linear` rows), so that one run holds the before and the after. The GPU benchmarks need a GL
// context (Mesa llvmpipe is enough) and are skipped with the reason when none can be made.
//
// GPU time, three ways (ReliefGpuTiming), per batch:
// - rays_per_second: benchmark real time, the whole trace() call: ray upload, search, hit
//   read-back and decode (the headline: what a caller of the backend gets);
// - device_rays_per_second: from the first dispatch or the draw until its fence signals;
// - gpu_timer_rays_per_second: GL_TIME_ELAPSED timer queries around the dispatches or the draw
//   (0 when the query reads about 0, as llvmpipe's does for compute dispatches: relief_gpu.h);
//   gpu_timer_ms is the query's reading either way.
//
// sample/MODEL/KIND/{cpu,gpu}: ns per sample of the skip search's sample (skipSampleCell: the
// projection of a point into its cell's maps, the bilinear lookups of its crossing layers, the
// face point's status), in the model's G cells of each projection kind.
#include <algorithm>
#include <array>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <cuberelief/search/relief_cpu.h>
#include <cuberelief/search/relief_cpu_env.h>
#include "bench_models.h"

namespace cr::bench {

namespace {

// The relief CPU search, and both searches' before/after rows, run at this size only: on llvmpipe
// the CPU search shares the cores with the GPU path and tracks it (results/bench/README.md), so
// one size shows the relation.
constexpr ImageSize kCpuSize{512, 512};

// The sample benchmark: probes per projection kind (spread over up to this many of its G cells),
// samples per probe along a segment a tenth of a cell long.
constexpr size_t kProbesPerKind = 16384;
constexpr int kSamplesPerProbe = 32;
constexpr float kProbeSegmentCells = 0.1f;

const char* searchSuffix(ReliefSearch s) { return s == ReliefSearch::Linear ? "-linear" : ""; }

void reliefCpuBench(benchmark::State& state, const std::string& model_name, RayKind kind,
                    ReliefSearch search, ImageSize size) {
  Model& m = model(model_name);
  const RayPass& pass = m.batches(size).pass(kind);
  ReliefSearchOptions options;
  options.search = search;
  ReliefCpuBackend backend(m.representation(), options);
  std::vector<Hit> hits;
  const double cpu = timeTrace(state, backend, pass, kind, size, hits);
  addRayCounters(state, m, pass, hits, true, cpu);
  state.counters["N"] = double(m.representation().grid_n);
}

double perSecond(double count, double seconds) { return seconds > 0.0 ? count / seconds : 0.0; }

void reliefGpuBench(benchmark::State& state, const std::string& model_name, RayKind kind,
                    PrimaryPath path, ReliefSearch search, ImageSize size) {
  Model& m = model(model_name);
  std::string failure;
  ReliefGpuBackend* backend = m.reliefGpu(search, failure);
  if (!backend) {
    fail(state, "no relief GPU backend: " + failure);
    return;
  }
  const RayPass& pass = m.batches(size).pass(kind);
  // The camera the primary rays were made with: the fragment path rasterizes it.
  backend->setCamera(benchCamera(m.mesh(), size));
  backend->setPrimaryPath(path);
  backend->warmUp(path == PrimaryPath::Fragment);
  backend->resetTimings();
  std::vector<Hit> hits;
  const double cpu = timeTrace(state, *backend, pass, kind, size, hits);
  if (backend->lastTiming().path != path) {
    fail(state, std::string("the batch took the ") + primaryPathName(backend->lastTiming().path) +
                    " path, not the " + primaryPathName(path) + " one");
    return;
  }
  addRayCounters(state, m, pass, hits, true, cpu);
  state.counters["N"] = double(m.representation().grid_n);
  const ReliefGpuTiming& t = backend->totalTiming();
  const double rays = double(t.rays), batches = double(std::max<size_t>(1, t.batches));
  state.counters["device_rays_per_second"] = perSecond(rays, t.device_seconds);
  // A query that reads under 1% of the fenced time does not time the search (llvmpipe's compute
  // queries read about 1 us): its rate would be meaningless, so none is given.
  const bool timer_times_work = t.gpu_seconds > 0.01 * t.device_seconds;
  state.counters["gpu_timer_rays_per_second"] =
      timer_times_work ? perSecond(rays, t.gpu_seconds) : 0.0;
  state.counters["trace_wall_ms"] = 1e3 * t.wall_seconds / batches;
  state.counters["device_ms"] = 1e3 * t.device_seconds / batches;
  state.counters["gpu_timer_ms"] = 1e3 * t.gpu_seconds / batches;
  state.counters["dispatches"] = double(t.dispatches) / batches;
}

// Probes in the G cells of projection `kind`, from a fixed seed: a point of the cell and a random
// direction, with a spacing that keeps the segment inside a tenth of a cell.
std::vector<ReliefGpuBackend::SampleProbe> probesOfKind(const Representation& rep, int kind) {
  std::vector<uint32_t> cells;
  for (uint32_t g = 0; g < rep.cells.size(); ++g)
    if (rep.cells[g].projection.kind == kind) cells.push_back(g);
  std::vector<ReliefGpuBackend::SampleProbe> probes;
  if (cells.empty()) return probes;
  std::mt19937 rng(1234u + uint32_t(kind));
  std::uniform_real_distribution<float> u(0.05f, 0.85f);
  std::normal_distribution<float> n;
  const int N = rep.grid_n;
  for (size_t i = 0; i < kProbesPerKind; ++i) {
    const uint32_t g = cells[i % cells.size()];
    const uint32_t c = rep.cells[g].cell;
    const glm::vec3 cell(float(c % uint32_t(N)), float(c / uint32_t(N) % uint32_t(N)),
                         float(c / uint32_t(N * N)));
    ReliefGpuBackend::SampleProbe p;
    p.point = rep.grid_lo + rep.cell_size * (cell + glm::vec3(u(rng), u(rng), u(rng)));
    p.g = int32_t(g);
    p.direction = glm::normalize(glm::vec3(n(rng), n(rng), n(rng)) + glm::vec3(1e-6f));
    p.spacing = kProbeSegmentCells * rep.cell_size / float(kSamplesPerProbe);
    probes.push_back(p);
  }
  return probes;
}

void sampleBench(benchmark::State& state, const std::string& model_name, int kind, bool gpu) {
  Model& m = model(model_name);
  const Representation& rep = m.representation();
  const std::vector<ReliefGpuBackend::SampleProbe> probes = probesOfKind(rep, kind);
  if (probes.empty()) {
    state.SkipWithError("no G cell of this projection kind in the model");
    return;
  }
  const double samples = double(probes.size()) * kSamplesPerProbe;
  if (gpu) {
    std::string failure;
    ReliefGpuBackend* backend = m.reliefGpu(ReliefSearch::Skip, failure);
    if (!backend) {
      fail(state, "no relief GPU backend: " + failure);
      return;
    }
    backend->timeSamples(probes, kSamplesPerProbe);  // first use: builds and compiles
    for (auto _ : state) state.SetIterationTime(backend->timeSamples(probes, kSamplesPerProbe));
  } else {
    // One core, the sample alone: ReliefCpuBackend's search compiled from the same GLSL.
    ReliefCpuBackend backend(rep);
    glsl::ReliefCpuEnv env = reliefCpuEnv(rep, nullptr, &backend.skipGrid());
    const auto params = reliefParams(rep, ReliefSearchOptions{}, backend.skipGrid().subcells);
    const int N = rep.grid_n;
    uint32_t sum = 0;
    for (auto _ : state) {
      for (const ReliefGpuBackend::SampleProbe& p : probes) {
        const uint32_t c = rep.cells[size_t(p.g)].cell;
        const glm::ivec3 cell(int(c % uint32_t(N)), int(c / uint32_t(N) % uint32_t(N)),
                              int(c / uint32_t(N * N)));
        const auto setup = env.skipCellSetup(params, p.g, cell);
        for (int k = 0; k < kSamplesPerProbe; ++k) {
          const auto s = env.skipSampleCell(
              params, setup, p.point + float(k) * p.spacing * p.direction, p.direction);
          sum += (s.inside ? 1u : 0u) + uint32_t(s.crossingLayer);
        }
      }
      benchmark::DoNotOptimize(sum);
    }
  }
  state.counters["ns_per_sample"] = benchmark::Counter(
      samples * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["samples"] = samples;
  state.counters["cells_of_kind"] =
      double(std::count_if(rep.cells.begin(), rep.cells.end(),
                           [kind](const GreyCellRecord& c) { return c.projection.kind == kind; }));
}

}  // namespace

void registerRelief(const Matrix& matrix, const std::string& name, ImageSize size) {
  const std::string size_name = size.name();
  std::vector<ReliefSearch> searches = {ReliefSearch::Skip};
  if (matrix.linear_rows && size == kCpuSize) searches.push_back(ReliefSearch::Linear);
  for (RayKind kind : {RayKind::Primary, RayKind::Reflected, RayKind::Refracted}) {
    const std::string prefix = "relief/" + name + "/" + rayKindName(kind) + "/";
    std::vector<PrimaryPath> paths = {PrimaryPath::Compute};
    if (kind == RayKind::Primary) paths.push_back(PrimaryPath::Fragment);
    for (ReliefSearch search : searches) {
      for (PrimaryPath path : paths)
        registerTimed(
            prefix + "gpu-" + primaryPathName(path) + searchSuffix(search) + "/" + size_name,
            matrix,
            [=](benchmark::State& s) { reliefGpuBench(s, name, kind, path, search, size); });
      if (matrix.relief_cpu && size == kCpuSize)
        registerTimed(prefix + "cpu" + searchSuffix(search) + "/" + size_name, matrix,
                      [=](benchmark::State& s) { reliefCpuBench(s, name, kind, search, size); });
    }
  }
}

void registerSample(const Matrix& matrix, const std::string& name) {
  static const std::array<const char*, 4> kKinds = {"perspective", "axial", "planar", "parallel"};
  for (int kind = 0; kind < int(kKinds.size()); ++kind)
    for (bool gpu : {false, true}) {
      auto* b = benchmark::RegisterBenchmark(
          ("sample/" + name + "/" + kKinds[size_t(kind)] + (gpu ? "/gpu" : "/cpu")).c_str(),
          guarded([=](benchmark::State& s) { sampleBench(s, name, kind, gpu); }));
      b->Unit(benchmark::kMillisecond)->MinTime(matrix.min_time);
      if (gpu) b->UseManualTime();
    }
}

}  // namespace cr::bench
