// SPDX-License-Identifier: MIT
// Construction times (the paper's Table 1 columns) at the default settings: the cells
// (classification and projections) and the sampling of the maps at the grid size auto selection
// picks, the Embree scene they trace, the whole auto build, and the two ways of calling Embree.
//
// The grid size of each model is found once, outside the timed regions, by an auto build.
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

#include "bench_models.h"
#include "construction.h"
#include "embree_scene.h"

namespace {

using namespace cr;

struct Prepared {
  std::unique_ptr<EmbreeScene> scene;
  int n = 0;            // what auto chose at the defaults
  ClassifiedGrid grid;  // at n
};

Prepared& prepared(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[name];
  if (!slot) {
    const Mesh& mesh = bench::model(name).mesh();
    slot = std::make_unique<Prepared>();
    slot->scene = std::make_unique<EmbreeScene>(bench::embreeDevice(), mesh);
    slot->n = buildRepresentation(mesh, BuildOptions{}, bench::embreeDevice()).grid_n;
    slot->grid = classifyGrid(mesh, slot->n, ProjectionFit::Paper);
  }
  return *slot;
}

void addContext(benchmark::State& state, const std::string& name) {
  const Prepared& p = prepared(name);
  state.counters["faces"] = double(bench::model(name).mesh().faceCount());
  state.counters["N"] = double(p.n);
  state.counters["G_cells"] = double(p.grid.cells.greyCount());
  state.counters["domain_faces"] = double(p.grid.faces.size());
}

void cellsBench(benchmark::State& state, const std::string& name) {
  const Mesh& mesh = bench::model(name).mesh();
  const int n = prepared(name).n;
  for (auto _ : state) {
    ClassifiedGrid g = classifyGrid(mesh, n, ProjectionFit::Paper);
    benchmark::DoNotOptimize(g.faces.data());
  }
  addContext(state, name);
}

void samplingBench(benchmark::State& state, const std::string& name, TraceCall call) {
  Prepared& p = prepared(name);
  const int T = BuildOptions{}.texture_size;
  LineTracer tracer(*p.scene, p.grid.cells.grid, call);
  double ratio = 0.0;
  for (auto _ : state) {
    SingleLayerMaps maps = sampleSingleLayer(tracer, p.grid.faces, p.grid.cells.greyCount(), T);
    ratio = maps.overlapRatio();
    benchmark::DoNotOptimize(maps.distance.data());
  }
  addContext(state, name);
  state.counters["overlap"] = ratio;
  state.counters["texel_lines_per_second"] = benchmark::Counter(
      double(p.grid.faces.size()) * T * T, benchmark::Counter::kIsIterationInvariantRate);
}

void sceneBench(benchmark::State& state, const std::string& name) {
  const Mesh& mesh = bench::model(name).mesh();
  for (auto _ : state) {
    EmbreeScene scene(bench::embreeDevice(), mesh);
    benchmark::DoNotOptimize(scene.get());
  }
  addContext(state, name);
}

void autoBuildBench(benchmark::State& state, const std::string& name) {
  const Mesh& mesh = bench::model(name).mesh();
  for (auto _ : state) {
    Representation rep = buildRepresentation(mesh, BuildOptions{}, bench::embreeDevice());
    benchmark::DoNotOptimize(rep.distance.data());
  }
  addContext(state, name);
}

[[maybe_unused]] const bool registered = [] {
  for (const std::string name : {"bunny00", "armadillo", "refined_elephant", "bunny00_sub2"}) {
    const std::string prefix = "construction/";
    benchmark::RegisterBenchmark((prefix + "cells/" + name).c_str(),
                                 [name](benchmark::State& s) { cellsBench(s, name); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    for (TraceCall call : {TraceCall::Single, TraceCall::Packet16})
      benchmark::RegisterBenchmark(
          (prefix + "sampling/" + name + "/" + traceCallName(call)).c_str(),
          [name, call](benchmark::State& s) { samplingBench(s, name, call); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    benchmark::RegisterBenchmark((prefix + "embree_scene/" + name).c_str(),
                                 [name](benchmark::State& s) { sceneBench(s, name); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark((prefix + "auto_build/" + name).c_str(),
                                 [name](benchmark::State& s) { autoBuildBench(s, name); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  return true;
}();

}  // namespace
