// SPDX-License-Identifier: MIT
// cuberelief_bench: ray throughput of the relief and Embree backends on the same ray batches, with
// scaling in mesh size (bunny00 and its Loop subdivisions), image size and ray kind, and the
// construction time and memory per model (bench_models.h for the batches and models); the relief
// model inside Embree as a user geometry beside both (relief_embree_bench.cpp), and a scene of 64
// instances of one model either way (scene_bench.cpp).
//
// Registration is model by model, so each model is loaded once and only one is resident.
// `--quick` (taken out before Google Benchmark parses the rest) registers a subset that runs in
// a few minutes; every Google Benchmark flag (--benchmark_filter, --benchmark_format=json,
// --benchmark_out) works on either set.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/info.h>

#include "bench_models.h"

namespace {

using namespace cr;

std::string cpuInfoField(const std::string& field) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field, 0) == 0) return line.substr(line.find(':') + 2);
  return "";
}

// The widest vector extension the CPU reports, which Embree's ISA dispatch picks.
std::string cpuIsa() {
  std::istringstream flags(" " + cpuInfoField("flags") + " ");
  std::vector<std::string> have;
  for (std::string f; flags >> f;) have.push_back(f);
  const auto has = [&](const char* f) {
    for (const std::string& h : have)
      if (h == f) return true;
    return false;
  };
  for (const char* isa : {"avx512f", "avx2", "avx", "sse4_2", "sse2"})
    if (has(isa)) return isa;
  return "unknown";
}

void printUsage() {
  std::printf(
      "cuberelief_bench: ray throughput of the relief (GL) and Embree backends on the same rays\n"
      "(standard view 6; reflected and refracted rays spawned from Embree's hits), construction\n"
      "time and memory, on bunny00 and its Loop subdivisions (generated once into "
      "data/generated/,\n"
      "or $CUBERELIEF_DATA/generated/).\n\n"
      "  --quick   a subset that runs in a few minutes: bunny00, bunny00_sub2 and bunny00_sub3\n"
      "            at 512x512, Embree's best call per ray kind only (every call for the relief\n"
      "            geometry inside Embree), no CPU relief, linear-search or sample rows, no\n"
      "            construction rows of bunny00_sub3\n\n"
      "Names: embree/MODEL/KIND/CALL/SIZE, "
      "relief/MODEL/KIND/{gpu-compute,gpu-fragment,cpu}[-linear]/SIZE,\n"
      "relief/MODEL/KIND/embree-CALL/SIZE (the relief user geometry inside Embree, all cores),\n"
      "scene/MODELx64/{relief-embree,embree}/{primary,reflected}/CALL/512 (64 instances of one\n"
      "model, as relief user geometry and as triangles; rays/s and memory of each),\n"
      "(-linear: the search the skip search replaced, at 512 only; SIZE 256, 512, 1024, "
      "1920x1080),\n"
      "sample/MODEL/{perspective,axial,planar,parallel}/{cpu,gpu} (ns per sample),\n"
      "construction/{cells,sampling,embree_scene,skip_tables,total}/MODEL[/cpu|gpu], "
      "memory/MODEL.\n"
      "Example: --benchmark_filter=relief/bunny00/ --benchmark_format=json\n"
      "Figures and the report: results/bench/ (scripts/bench_report.py).\n\n"
      "Google Benchmark's options:\n");
}

bench::Matrix fullMatrix() {
  bench::Matrix m;
  m.models = {"bunny00", "bunny00_sub1", "bunny00_sub2", "bunny00_sub3"};
  m.sizes = {{256, 256}, {512, 512}, {1024, 1024}, {1920, 1080}};
  m.construction_models = m.models;
  m.relief_embree_sizes = m.sizes;
  m.scene_models = {"bunny00_sub3"};
  return m;
}

bench::Matrix quickMatrix() {
  bench::Matrix m;
  // bunny00_sub3 for the rows of relief inside Embree and the instanced scene; its
  // construction rows, the slowest, stay in the full set.
  m.models = {"bunny00", "bunny00_sub2", "bunny00_sub3"};
  m.sizes = {{512, 512}};
  m.relief_embree_sizes = m.sizes;
  m.scene_models = {"bunny00_sub3"};
  m.all_embree_calls = false;
  m.relief_cpu = false;
  m.linear_rows = false;
  m.sample_rows = false;
  m.construction_models = {"bunny00", "bunny00_sub2"};
  m.min_time = 0.2;
  return m;
}

void addContext() {
  benchmark::AddCustomContext("cpu", cpuInfoField("model name"));
  benchmark::AddCustomContext("cpu_isa", cpuIsa());
  benchmark::AddCustomContext("threads", std::to_string(tbb::info::default_concurrency()));
  benchmark::AddCustomContext("embree", bench::embreeDevice().describe());
  std::string failure;
  if (GlContext* gl = bench::glContext(&failure)) {
    benchmark::AddCustomContext("gl_renderer", gl->renderer());
    benchmark::AddCustomContext("gl_version", gl->version());
    benchmark::AddCustomContext("gl_device", gl->eglDescription());
  } else {
    benchmark::AddCustomContext("gl_renderer", "none: " + failure);
  }
  const char* lp = std::getenv("LP_NUM_THREADS");
  benchmark::AddCustomContext("llvmpipe_threads", lp ? lp : "default (one per core)");
  benchmark::AddCustomContext("view", "standard view " + std::to_string(bench::kView) +
                                          " (+x+y+z diagonal), size x size pixels");
  benchmark::AddCustomContext(
      "relief_time",
      "rays_per_second is wall time of trace(): ray upload, search, hit read-back;"
      " device_rays_per_second dispatch/draw to fence; gpu_timer_rays_per_second"
      " GL_TIME_ELAPSED queries");
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (i > 0 && std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
      continue;
    }
    if (i > 0 && (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0))
      printUsage();
    args.push_back(argv[i]);
  }
  int count = int(args.size());
  args.push_back(nullptr);  // argv[argc], as main's
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;

  const bench::Matrix matrix = quick ? quickMatrix() : fullMatrix();
  for (const std::string& name : matrix.models) {
    for (const std::string& c : matrix.construction_models)
      if (c == name) bench::registerConstruction(matrix, name);
    bench::registerMemory(matrix, name);
    if (matrix.sample_rows && name == matrix.models.front()) bench::registerSample(matrix, name);
    for (bench::ImageSize size : matrix.sizes) {
      bench::registerEmbree(matrix, name, size);
      bench::registerRelief(matrix, name, size);
      bench::registerReliefEmbree(matrix, name, size);
    }
    for (const std::string& s : matrix.scene_models)
      if (s == name) bench::registerScene(matrix, name);
  }
  addContext();
  benchmark::AddCustomContext("matrix", quick ? "quick" : "full");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  bench::releaseModels();
  if (bench::failureCount() > 0) {
    std::fprintf(stderr, "cuberelief_bench: %d benchmark(s) failed (ERROR OCCURRED above)\n",
                 bench::failureCount());
    return 1;
  }
  return 0;
}
