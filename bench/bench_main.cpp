// SPDX-License-Identifier: MIT
// cuberelief_bench: ray throughput of the backends on the same ray batches.
//
// Batches are made once per model, outside the timed region: the primary rays of a standard
// view, and the reflected and refracted rays the integrator spawns from the reference's hits.
// Every backend then traces exactly those rays. Models come from data/ (scripts/fetch-data.sh);
// the subdivided bunny is generated on first use and cached under data/generated/.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>
#include <tbb/info.h>

#include "bench_models.h"
#include "embree_backend.h"
#include "integrator.h"

namespace {

using namespace cr;
using bench::Model;

std::string cpuName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

void embreeBench(benchmark::State& state, const std::string& model_name, RayKind kind,
                 EmbreeCall call, int size) {
  Model& m = bench::model(model_name);
  const bench::Batches& b = m.batches(size);
  const RayPass& pass = b.pass(kind);
  EmbreeBackend& backend = m.embree();
  backend.setCall(call);
  const BatchHints hints = kind == RayKind::Primary ? BatchHints{true, size} : BatchHints{};
  std::vector<Hit> hits(pass.rays.size());
  size_t hit_count = 0;
  for (auto _ : state) {
    backend.trace(pass.rays, hits, hints);
    benchmark::DoNotOptimize(hits.data());
  }
  for (const Hit& h : hits) hit_count += h.hit;
  state.counters["rays_per_second"] =
      benchmark::Counter(double(pass.active), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit_fraction"] = double(hit_count) / double(std::max<size_t>(1, pass.active));
  state.counters["rays"] = double(pass.active);
  state.counters["faces"] = double(m.mesh().faceCount());
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const std::vector<std::string> models = {"bunny00", "bunny00_sub2"};
  const int size = 512;
  // Secondary batches are compacted (only the rays that exist), as the integrator traces them.
  for (const auto& name : models)
    for (RayKind kind : {RayKind::Primary, RayKind::Reflected, RayKind::Refracted})
      for (EmbreeCall call : {EmbreeCall::Single, EmbreeCall::Packet16, EmbreeCall::Stream}) {
        const std::string bench_name = "embree/" + name + "/" + rayKindName(kind) + "/" +
                                       embreeCallName(call) + "/" + std::to_string(size);
        benchmark::RegisterBenchmark(bench_name.c_str(), [=](benchmark::State& s) {
          embreeBench(s, name, kind, call, size);
        })->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.5);
      }
  benchmark::AddCustomContext("cpu", cpuName());
  benchmark::AddCustomContext("threads", std::to_string(tbb::info::default_concurrency()));
  benchmark::AddCustomContext("embree", bench::embreeDevice().describe());
  benchmark::AddCustomContext("view", "standard view 6 (+x+y+z diagonal)");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
