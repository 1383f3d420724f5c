// SPDX-License-Identifier: MIT
// Models, ray batches and the GL context shared by the benchmarks, made lazily once per process.
//
// One model is resident at a time: asking for another releases the previous one (its mesh, Embree
// scene, batches, representation and GPU backend), so the 4.8M-face bunny never shares memory
// with the 1.2M-face one. The benchmarks are registered model by model (bench_main.cpp), so each
// model is loaded once per run.
#pragma once
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gpu/relief_gpu.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/reference/relief_geometry.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/render/integrator.h>
#include <cuberelief/representation/representation.h>

namespace cr::bench {

// Every batch comes from standard view 6 (the +x+y+z diagonal) of the model at an image size.
inline constexpr int kView = 6;
struct ImageSize {
  int width = 0;
  int height = 0;
  // "512" for a square image, "1920x1080" otherwise: the size field of the benchmark names.
  std::string name() const;
  bool operator==(const ImageSize&) const = default;
};
Camera benchCamera(const Mesh& mesh, ImageSize size);
// The hints the integrator gives each kind (primary batches are the camera's whole image).
BatchHints hintsFor(RayKind kind, ImageSize size);

// Primary rays of the view, and the secondary rays spawned from the reference's (Embree's) hits,
// compacted to the rays that exist, as tracePass hands them to a backend: every backend traces
// exactly the same rays, so the figures compare intersection speed alone.
// Keeps only the rays that exist, as tracePass hands them to a backend.
RayPass compacted(const std::vector<Ray>& rays);

struct Batches {
  RayPass passes[kRayKindCount];
  const RayPass& pass(RayKind k) const { return passes[int(k)]; }
};

class Model {
 public:
  Model(std::string name, Mesh mesh);
  const std::string& name() const { return name_; }
  const Mesh& mesh() const { return mesh_; }
  EmbreeBackend& embree();
  const Batches& batches(ImageSize size);
  // Built at the default BuildOptions (grid auto, CPU sampler) on embreeDevice(), once.
  const Representation& representation();
  // The representation on the GPU (glContext()) for that search, or null with `failure` saying
  // why.
  ReliefGpuBackend* reliefGpu(ReliefSearch search, std::string& failure);
  // The representation as an Embree user geometry (relief_geometry.h), its skip tables built
  // once: the relief-embree rows and the scene rows share it.
  const ReliefGeometry& reliefGeometry();
  // What a benchmark file keeps with the model (scene_bench.cpp's instanced scenes), released
  // with it before the geometry, representation and Embree scene it refers to.
  std::shared_ptr<void>& attachment() { return attachment_; }

 private:
  std::string name_;
  Mesh mesh_;
  std::unique_ptr<EmbreeBackend> embree_;
  std::unique_ptr<Representation> representation_;
  std::unique_ptr<ReliefGeometry> relief_geometry_;
  std::shared_ptr<void> attachment_;  // after what it refers to: destroyed before it
  std::vector<std::pair<ImageSize, Batches>> batches_;
  // Last: released first, while the context is current. Indexed by ReliefSearch.
  std::unique_ptr<ReliefGpuBackend> gpu_[2];
  std::string gpu_failure_;
};

EmbreeDevice& embreeDevice();
// The process's GL context, current on the main thread where the benchmarks run (none uses
// ->Threads()), made on first use; null with `failure` (when given) saying why there is none.
GlContext* glContext(std::string* failure = nullptr);
// "bunny00" from data/meshes; "<name>_subK" is <name> Loop-subdivided K times, made one level at
// a time from "<name>_sub(K-1)" and cached on disk (data/generated/, or $CUBERELIEF_DATA).
// Makes the model resident, releasing the previous one.
Model& model(const std::string& name);
// Releases the resident model (before the GL context goes away at exit).
void releaseModels();

// Counters every ray benchmark reports: rays_per_second (rays per second of benchmark real time,
// which for the relief GPU backend is wall time including upload and read-back), hit_fraction,
// rays, faces; with `samples`, the relief search's samples_per_ray, and per hit and per miss.
// With `cpu_seconds` (processCpuSeconds() spent in the timed loop, every thread of the process:
// TBB's workers and llvmpipe's included), also rays_per_cpu_second: what the backend does per
// second of CPU it gets, which other work on the machine slows far less than wall time.
void addRayCounters(benchmark::State& state, Model& m, const RayPass& pass,
                    const std::vector<Hit>& hits, bool samples, double cpu_seconds);
// CPU time of the whole process (CLOCK_PROCESS_CPUTIME_ID), seconds.
double processCpuSeconds();
// The timed loop: `backend` traces `pass` (of `kind`, from the size x size view) once per
// iteration into `hits` (sized here). Returns the processCpuSeconds() the loop took.
double timeTrace(benchmark::State& state, RayBackend& backend, const RayPass& pass, RayKind kind,
                 ImageSize size, std::vector<Hit>& hits);

// Marks the benchmark failed with the reason (SkipWithError) and counts it, so that the run ends
// with a non-zero exit (bench_main.cpp).
void fail(benchmark::State& state, const std::string& why);
int failureCount();

// A benchmark body that reports an exception (a missing mesh, a failed build or GL call) as the
// benchmark's failure, so the other benchmarks still run.
template <class Body>
auto guarded(Body body) {
  return [body](benchmark::State& state) {
    try {
      body(state);
    } catch (const std::exception& e) {
      fail(state, e.what());
    }
  };
}

// What bench_main.cpp registers: the ray matrix (models x sizes x kinds x backends) and the
// construction and memory figures for the models in `construction_models`.
struct Matrix {
  std::vector<std::string> models;
  std::vector<ImageSize> sizes;
  bool all_embree_calls = true;  // every call; else only the best one per kind (--quick)
  bool relief_cpu = true;        // the CPU relief search, at 512 x 512
  bool linear_rows = true;       // the linear search beside the skip search, at 512 x 512
  bool sample_rows = true;       // sample/: ns per sample per projection kind
  // relief/MODEL/KIND/embree-CALL/SIZE rows at these sizes (every call: which is best for the
  // relief geometry is what they measure)
  std::vector<ImageSize> relief_embree_sizes;
  std::vector<std::string> scene_models;  // scene/ rows of these models
  std::vector<std::string> construction_models;
  double min_time = 0.3;  // seconds per benchmark
};

// Registers `body` (guarded) as a row timed in wall-clock milliseconds for at least the matrix's
// min_time, as every row of the bench is.
template <class Body>
void registerTimed(const std::string& name, const Matrix& matrix, Body body) {
  benchmark::RegisterBenchmark(name.c_str(), guarded(body))
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->MinTime(matrix.min_time);
}

void registerEmbree(const Matrix& matrix, const std::string& model, ImageSize size);
void registerRelief(const Matrix& matrix, const std::string& model, ImageSize size);
// The relief geometry inside Embree (ReliefEmbreeBackend, all cores) with each call, on the same
// batches: relief/MODEL/KIND/embree-CALL/SIZE.
void registerReliefEmbree(const Matrix& matrix, const std::string& model, ImageSize size);
// kLatticeCount instances of `model` as relief user geometry against the same instances of its
// triangles (scene_bench.cpp): scene/MODELxCOUNT/{relief-embree,embree}/KIND/CALL/SIZE.
void registerScene(const Matrix& matrix, const std::string& model);
// ns per sample of the skip search's sample (skipSampleCell) in cells of each projection kind, on
// the CPU (one core) and the GPU.
void registerSample(const Matrix& matrix, const std::string& model);
void registerConstruction(const Matrix& matrix, const std::string& model);
void registerMemory(const Matrix& matrix, const std::string& model);

}  // namespace cr::bench
