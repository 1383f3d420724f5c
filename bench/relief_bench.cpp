// SPDX-License-Identifier: MIT
// Relief backend throughput on the same batches as the Embree benchmarks (bench_models.h): the
// primary rays of standard view 6, and the reflected and refracted rays the integrator spawns from
// Embree's hits ("refracted" is the ray leaving the object after Embree's inside leg). The
// representation is built once per model at the default options (grid auto).
//
// Backends: the GPU one (ReliefGpuBackend), its compute path for every kind (the headline) and the
// paper's fragment path (rasterized cell boxes) for primary rays; and the CPU relief search
// (ReliefCpuBackend, all cores through TBB) at 512 x 512. The GPU benchmarks need a GL context
// (Mesa llvmpipe is enough) and are skipped with the reason when none can be made.
//
// GPU time, three ways (ReliefGpuTiming), per batch:
// - rays_per_second: benchmark real time, the whole trace() call: ray upload, search, hit
//   read-back and decode (the headline: what a caller of the backend gets);
// - device_rays_per_second: from the first dispatch or the draw until its fence signals;
// - gpu_timer_rays_per_second: GL_TIME_ELAPSED timer queries around the dispatches or the draw
//   (0 when the query reads about 0, as llvmpipe's does for compute dispatches: relief_gpu.h);
//   gpu_timer_ms is the query's reading either way.
#include <algorithm>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_models.h"
#include "relief_cpu.h"

namespace cr::bench {

namespace {

// The relief CPU search runs at this size only: on llvmpipe it shares the cores with the GPU path
// and tracks it (results/bench/README.md), so one size shows the relation.
constexpr int kCpuSize = 512;

void reliefCpuBench(benchmark::State& state, const std::string& model_name, RayKind kind,
                    int size) {
  Model& m = model(model_name);
  const RayPass& pass = m.batches(size).pass(kind);
  ReliefCpuBackend backend(m.representation());
  std::vector<Hit> hits;
  const double cpu = timeTrace(state, backend, pass, kind, size, hits);
  addRayCounters(state, m, pass, hits, true, cpu);
  state.counters["N"] = double(m.representation().grid_n);
}

double perSecond(double count, double seconds) { return seconds > 0.0 ? count / seconds : 0.0; }

void reliefGpuBench(benchmark::State& state, const std::string& model_name, RayKind kind,
                    PrimaryPath path, int size) {
  Model& m = model(model_name);
  std::string failure;
  ReliefGpuBackend* backend = m.reliefGpu(failure);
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

}  // namespace

void registerRelief(const Matrix& matrix, const std::string& name, int size) {
  const std::string size_name = std::to_string(size);
  for (RayKind kind : {RayKind::Primary, RayKind::Reflected, RayKind::Refracted}) {
    const std::string prefix = "relief/" + name + "/" + rayKindName(kind) + "/";
    std::vector<PrimaryPath> paths = {PrimaryPath::Compute};
    if (kind == RayKind::Primary) paths.push_back(PrimaryPath::Fragment);
    for (PrimaryPath path : paths)
      benchmark::RegisterBenchmark(
          (prefix + "gpu-" + primaryPathName(path) + "/" + size_name).c_str(),
          guarded([=](benchmark::State& s) { reliefGpuBench(s, name, kind, path, size); }))
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->MinTime(matrix.min_time);
    if (matrix.relief_cpu && size == kCpuSize)
      benchmark::RegisterBenchmark((prefix + "cpu/" + size_name).c_str(),
                                   guarded([=](benchmark::State& s) {
                                     reliefCpuBench(s, name, kind, size);
                                   }))
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->MinTime(matrix.min_time);
  }
}

}  // namespace cr::bench
