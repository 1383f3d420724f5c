// SPDX-License-Identifier: MIT
// Construction times (the paper's Table 1 columns) and memory at the default settings, per model:
// - cells: classification and projections at the grid size auto selection picks;
// - sampling/cpu: the maps traced by Embree (the default build: K = 3 crossings per texel line),
//   on the model's Embree scene; sampling/gpu: drawn by the GPU sampler (gpu_sampler.h, one
//   crossing per line as the paper stores it), its set-up (programs, mesh upload) outside;
// - embree_scene: the Embree BVH of the mesh, which the CPU sampler traces;
// - total/cpu and total/gpu: the whole --grid auto build (every N tried) with either sampler,
//   what `cuberelief build` takes less loading and saving;
// - skip_tables: the skip search's tables (skip_grid.h), built when a relief backend loads a model;
// - memory: the model's bytes (model_bytes.h: maps, tables, skip tables, their total as a backend
//   holds it) against the mesh's vertices and indices, beside what the GPU backend allocated and
//   Embree's bytes (device memory monitor callback, EmbreeDevice::bytesInUse).
//
// The grid size of each model is that of the model's auto build (bench_models.h), found outside
// the timed regions.
#include <memory>
#include <optional>
#include <string>

#include <benchmark/benchmark.h>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/gpu/gpu_sampler.h>
#include <cuberelief/search/model_bytes.h>
#include <cuberelief/search/skip_grid.h>
#include <cuberelief/util/error.h>
#include "bench_models.h"

namespace cr::bench {

namespace {

// The classified grid of the resident model at its auto N (one model at a time, as
// bench_models.h keeps them).
struct Prepared {
  std::string name;
  int n = 0;
  ClassifiedGrid grid;
};

Prepared& prepared(const std::string& name) {
  static Prepared p;
  if (p.name != name) {
    Model& m = model(name);
    p.n = m.representation().grid_n;
    p.grid = classifyGrid(m.mesh(), p.n, ProjectionFit::Paper);
    p.name = name;
  }
  return p;
}

void addContext(benchmark::State& state, const std::string& name) {
  const Prepared& p = prepared(name);
  state.counters["faces"] = double(model(name).mesh().faceCount());
  state.counters["N"] = double(p.n);
  state.counters["G_cells"] = double(p.grid.cells.greyCount());
  state.counters["domain_faces"] = double(p.grid.faces.size());
}

// The GPU sampler of the resident model, or null after fail().
std::unique_ptr<GpuSampler> makeGpuSampler(benchmark::State& state, const Mesh& mesh) {
  std::string failure;
  GlContext* context = glContext(&failure);
  try {
    if (context) return std::make_unique<GpuSampler>(*context, mesh);
  } catch (const Error& e) {
    failure = e.what();
  }
  fail(state, "no GPU sampler: " + failure);
  return nullptr;
}

void cellsBench(benchmark::State& state, const std::string& name) {
  const int n = prepared(name).n;
  const Mesh& mesh = model(name).mesh();
  for (auto _ : state) {
    ClassifiedGrid g = classifyGrid(mesh, n, ProjectionFit::Paper);
    benchmark::DoNotOptimize(g.faces.data());
  }
  addContext(state, name);
}

void samplingCpuBench(benchmark::State& state, const std::string& name) {
  Prepared& p = prepared(name);
  const BuildOptions defaults;
  LineTracer tracer(model(name).embree().scene(), p.grid.cells.grid);
  double ratio = 0.0;
  for (auto _ : state) {
    SampledMaps maps = sampleMaps(tracer, p.grid.faces, p.grid.cells.greyCount(),
                                  defaults.texture_size, defaults.max_layers);
    ratio = maps.overlapRatio();
    benchmark::DoNotOptimize(maps.distance.data());
  }
  addContext(state, name);
  state.counters["overlap"] = ratio;
}

void samplingGpuBench(benchmark::State& state, const std::string& name) {
  Prepared& p = prepared(name);
  std::unique_ptr<GpuSampler> sampler = makeGpuSampler(state, model(name).mesh());
  if (!sampler) return;
  double ratio = 0.0;
  for (auto _ : state) {
    SampledMaps maps = sampler->sample(p.grid, BuildOptions{}.texture_size);
    ratio = maps.overlapRatio();
    benchmark::DoNotOptimize(maps.distance.data());
  }
  addContext(state, name);
  state.counters["overlap"] = ratio;
  state.counters["setup_seconds"] = sampler->setupSeconds();
}

void sceneBench(benchmark::State& state, const std::string& name) {
  const Mesh& mesh = model(name).mesh();
  for (auto _ : state) {
    EmbreeScene scene(embreeDevice(), mesh);
    benchmark::DoNotOptimize(scene.get());
  }
  addContext(state, name);
}

// The skip search's tables (skip_grid.h), which a relief backend builds when it loads the model.
void skipTablesBench(benchmark::State& state, const std::string& name) {
  const Representation& rep = model(name).representation();
  double occupied = 0.0;
  size_t bytes = 0;
  for (auto _ : state) {
    const SkipGrid grid = buildSkipGrid(rep);
    occupied = grid.occupiedFraction();
    bytes = grid.bytes();
    benchmark::DoNotOptimize(grid.codes.data());
  }
  addContext(state, name);
  state.counters["subcells"] = double(kDefaultSubcells);
  state.counters["occupied_fraction"] = occupied;
  state.counters["bytes"] = double(bytes);
}

void totalBench(benchmark::State& state, const std::string& name, bool gpu) {
  const Mesh& mesh = model(name).mesh();
  BuildOptions options;
  BuildHooks hooks;
  std::unique_ptr<GpuSampler> sampler;
  if (gpu) {
    sampler = makeGpuSampler(state, mesh);
    if (!sampler) return;
    // As `build --sampler gpu`: the GPU sampler keeps each line's first crossing only.
    options.max_layers = 1;
    hooks.sampler = [&](const ClassifiedGrid& grid, int mapSize, const ProgressCallback& progress) {
      return sampler->sample(grid, mapSize, progress);
    };
  }
  BuildReport report;
  for (auto _ : state) {
    Representation rep = buildRepresentation(mesh, options, embreeDevice(), hooks, &report);
    benchmark::DoNotOptimize(rep.distance.data());
  }
  addContext(state, name);
  state.counters["trials"] = double(report.trials.size());
  state.counters["scene_seconds"] = report.scene_seconds;
  state.counters["chosen_N"] = double(report.trials.empty() ? 0 : report.trials.back().n);
}

void memoryBench(benchmark::State& state, const std::string& name) {
  Model& m = model(name);
  const Representation& rep = m.representation();
  const EmbreeScene& scene = m.embree().scene();
  std::string failure;
  ReliefGpuBackend* gpu = m.reliefGpu(ReliefSearch::Skip, failure);
  for (auto _ : state) benchmark::DoNotOptimize(scene.bytes());
  const Mesh& mesh = m.mesh();
  // EmbreeScene copies the positions (float3 per vertex) and the indices into Embree buffers,
  // which the monitor counts with the BVH; the rest is the BVH. (Normals and colors stay in the
  // mesh since the reference interpolates them itself.)
  const double buffers = double(mesh.positions.size() * sizeof(glm::vec3) +
                                mesh.triangles.size() * sizeof(glm::uvec3));
  const double mesh_bytes = double(mesh.geometryBytes());
  state.counters["faces"] = double(mesh.faceCount());
  state.counters["N"] = double(rep.grid_n);
  state.counters["mesh_bytes"] = mesh_bytes;
  const ModelBytes bytes = modelBytes(rep);
  state.counters["bytes_maps"] = double(bytes.maps);
  state.counters["bytes_tables"] = double(bytes.tables);
  state.counters["bytes_skip"] = double(bytes.skip);
  state.counters["bytes_total"] = double(bytes.total);
  state.counters["total_over_mesh"] = bytes.totalOverMesh();
  state.counters["relief_gpu_bytes"] = gpu ? double(gpu->representationBytes()) : 0.0;
  state.counters["skip_table_bytes"] = gpu ? double(gpu->skipGridBytes()) : 0.0;
  state.counters["embree_bytes"] = double(scene.bytes());
  state.counters["embree_bvh_bytes"] = double(scene.bytes()) - buffers;
  state.counters["embree_bvh_over_mesh"] = (double(scene.bytes()) - buffers) / mesh_bytes;
}

}  // namespace

void registerConstruction(const Matrix& matrix, const std::string& name) {
  const auto add = [&](const std::string& bench_name, auto fn) {
    registerTimed("construction/" + bench_name, matrix, fn);
  };
  add("cells/" + name, [name](benchmark::State& s) { cellsBench(s, name); });
  add("sampling/" + name + "/cpu", [name](benchmark::State& s) { samplingCpuBench(s, name); });
  add("sampling/" + name + "/gpu", [name](benchmark::State& s) { samplingGpuBench(s, name); });
  add("embree_scene/" + name, [name](benchmark::State& s) { sceneBench(s, name); });
  add("skip_tables/" + name, [name](benchmark::State& s) { skipTablesBench(s, name); });
  add("total/" + name + "/cpu", [name](benchmark::State& s) { totalBench(s, name, false); });
  add("total/" + name + "/gpu", [name](benchmark::State& s) { totalBench(s, name, true); });
}

void registerMemory(const Matrix& /*matrix*/, const std::string& name) {
  benchmark::RegisterBenchmark(("memory/" + name).c_str(),
                               guarded([name](benchmark::State& s) { memoryBench(s, name); }))
      ->Iterations(1);
}

}  // namespace cr::bench
