// SPDX-License-Identifier: MIT
// cuberelief build: mesh -> .ccr representation, with a summary in the shape of the paper's
// Table 1. The maps are sampled by Embree (--sampler cpu, sampling.h) or by the GPU's rasterizer
// as the paper does (--sampler gpu, gpu/cuberelief/gpu/gpu_sampler.h).
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gpu/gpu_sampler.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/search/model_bytes.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/format.h>
#include "build_options.h"
#include "cli_util.h"
#include "commands.h"

namespace cr::cmd {

namespace {

// Which sampler `build` uses unless told. Both give the same maps to a distance code on all but
// about 0.01% of the texels (results/sampler/README.md); on the project's machine (two cores, Mesa
// llvmpipe) the GPU sampler's whole build was slower than Embree's on all five default models in
// the last series, on three in an earlier one (shader compilation, fresh framebuffer memory, the
// small grids of --grid auto), though faster once warm: Embree stays the default.
constexpr const char* kDefaultSampler = "cpu";

struct BuildArgs {
  std::string mesh;
  std::string out;
  BuildCliOptions build;
  BuildOptions options;  // resolved from build
  std::string embree_config;
  std::string sampler = kDefaultSampler;
  GlCliOptions gl;
};

std::string faceCount(uint64_t n) {
  char buf[32];
  if (n >= 1000000)
    std::snprintf(buf, sizeof buf, "%.2fM", double(n) / 1e6);
  else if (n >= 1000)
    std::snprintf(buf, sizeof buf, "%.1fK", double(n) / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%llu", static_cast<unsigned long long>(n));
  return buf;
}

// Checks --sampler; the GPU sampler keeps each texel's closest fragment only (the paper's single
// layer), so with it the file says it holds one crossing per texel line. Returns whether the GPU
// samples.
bool resolveSampler(BuildArgs& a) {
  if (a.sampler != "cpu" && a.sampler != "gpu")
    throw Error(ExitCode::Usage, "--sampler '" + a.sampler + "' must be cpu or gpu.");
  const bool onGpu = a.sampler == "gpu";
  if (onGpu && a.options.max_layers > 1) {
    std::printf("--sampler gpu keeps one crossing per texel line: --max-layers %d becomes 1\n",
                a.options.max_layers);
    a.options.max_layers = 1;
  }
  return onGpu;
}

// The progress bar while a grid size samples, and a line per grid size tried.
void addProgressHooks(BuildHooks& hooks, ProgressBar& bar) {
  hooks.onGridStart = [&](int n) { bar.start("sampling N = " + std::to_string(n)); };
  hooks.onSampling = [&](size_t done, size_t total) { bar.update(done, total); };
  hooks.onGridDone = [&](const GridTrial& t) {
    bar.finish();
    std::printf(
        "  N = %-4d %-9s %7u G cells %8u domain faces  %-40s  overlap %6.2f%%  (cells %.3f s, "
        "sampling %.3f s, probes %.3f s)\n",
        t.n, surfaceRuleName(t.surface), t.grey_cells, t.domain_faces, t.error.describe().c_str(),
        100.0 * double(t.overlap_ratio), t.cells_seconds, t.sampling_seconds, t.probe_seconds);
    std::fflush(stdout);
  };
}

// The GPU sampler settles an empty line's face point by its cell's CoP, which only case 6's
// lines all reach: it has no two-sided rule for external faces (sampling.h sampleMaps).
void checkGpuSurfaceRule(const BuildOptions& options, const Mesh& mesh) {
  if (options.surface == SurfaceRule::TwoSided)
    throw Error(ExitCode::Usage,
                "--sampler gpu has no two-sided rule; use --sampler cpu for --surface two-sided.");
  if (options.surface == SurfaceRule::Auto && mesh.report.boundary_edges > 0)
    std::printf(
        "--sampler gpu has no two-sided rule: the open mesh is built solid "
        "(--sampler cpu tries both rules)\n");
}

void printGridSearch(const BuildOptions& options) {
  std::printf(
      "choosing the grid size: doubling N until the stored surface meets the error budget on "
      "%zu probe rays: p99 position error <= %.3f%% of the diagonal, <= %.3f%% of rays hitting "
      "only one surface (up to N = %d)\n",
      kProbeRayCount, 100.0 * double(options.error_p99), 100.0 * double(options.error_disagreement),
      options.max_grid);
}

// The model's row in the shape of the paper's Table 1, and how the grid was chosen.
void printModelTable(const Representation& rep, const GridTrial& t, const BuildReport& report) {
  const std::string tex = std::to_string(rep.texture_size) + "x" + std::to_string(rep.texture_size);
  std::printf("\n%-22s %8s %5s %8s %8s %9s %10s %10s %9s %9s %8s\n", "model", "faces", "N",
              "G cells", "domain", "texture", "distance", "all maps", "cells", "sampling",
              "overlap");
  std::printf("%-22s %8s %5d %8zu %8u %9s %10s %10s %7.3f s %7.3f s %7.2f%%\n",
              rep.source_name.c_str(), faceCount(rep.stats.source_faces).c_str(), rep.grid_n,
              rep.cells.size(), rep.layer_count, tex.c_str(),
              formatBytes(rep.distanceBytes()).c_str(), formatBytes(rep.mapBytes()).c_str(),
              t.cells_seconds, t.sampling_seconds, 100.0 * rep.stats.overlapRatio());
  std::printf("\ngrid: %s (%u of the G cells interior, case 6); projections: --cop %s\n",
              report.stop_reason.c_str(), t.interior_grey_cells, rep.options.cop.c_str());
  std::printf("model bytes: %s\n", modelBytes(rep).describe().c_str());
}

// The layers per face (README "The representation"): how many faces needed each count.
void printCrossings(const Representation& rep) {
  std::vector<uint64_t> faces(size_t(kMaxCrossingLayers) + 1, 0);
  for (uint32_t l = 0; l < rep.layer_count; ++l) ++faces[rep.crossingLayers(l)];
  std::string histogram;
  for (int k = 1; k <= kMaxCrossingLayers; ++k)
    if (faces[size_t(k)])
      histogram += " " + std::to_string(k) + ":" + std::to_string(faces[size_t(k)]);
  std::printf(
      "crossings: up to %d per texel line, faces by layers stored%s; maps %.2fx the single-layer "
      "%s; %llu crossings beyond the stored ones; %llu lines that do not alternate front/back\n",
      rep.options.max_layers, histogram.c_str(),
      rep.singleLayerMapBytes() ? double(rep.mapBytes()) / double(rep.singleLayerMapBytes()) : 1.0,
      formatBytes(rep.singleLayerMapBytes()).c_str(),
      static_cast<unsigned long long>(rep.stats.crossings_beyond_layers),
      static_cast<unsigned long long>(rep.stats.orientation_breaks));
}

void printGpuSamplerTimes(const GlContext& context, const GpuSampler& gpu, int gridN,
                          const BuildReport& report) {
  const GpuSamplerTiming& g = gpu.lastTiming();
  std::printf(
      "GPU sampler (%s): set-up %.3f s (programs, mesh upload, warm-up); at N = %d: %llu "
      "draws of %llu triangles, prepare %.3f s, draw %.3f s, read-back %.3f s, decode %.3f s; "
      "build total %.3f s (set-up and every N tried)\n",
      context.renderer().c_str(), gpu.setupSeconds(), gridN,
      static_cast<unsigned long long>(g.draws), static_cast<unsigned long long>(g.triangles),
      g.prepare_seconds, g.draw_seconds, g.read_back_seconds, g.decode_seconds,
      gpu.setupSeconds() + report.total_seconds);
  printSevereGlMessages(context);
}

// The probe rays' cost, the truncation warning, the surface rule and the file written.
void printBuildEnd(const Representation& rep, const GridTrial& t, const BuildReport& report,
                   const std::string& out) {
  std::printf(
      "probe rays through the mesh %.3f s (once), through the maps %.3f s (every N tried)\n",
      report.probe_seconds, [&] {
        double s = 0;
        for (const GridTrial& g : report.trials) s += g.probe_seconds;
        return s;
      }());
  if (t.truncated_lines > 0)
    std::printf(
        "warning: %llu texel lines cross the surface more than %d times; only the "
        "first %d crossings were counted\n",
        static_cast<unsigned long long>(t.truncated_lines), kMaxCrossingsPerLine,
        kMaxCrossingsPerLine);
  std::printf("surface %s: %s\n", surfaceRuleName(rep.surface), rep.surface_reason.c_str());
  std::error_code ec;
  const auto size = std::filesystem::file_size(out, ec);
  std::printf("wrote %s (%s)\n", out.c_str(), ec ? "?" : formatBytes(size).c_str());
}

void runBuild(BuildArgs& a) {
  a.options = resolveBuildOptions(a.build);
  const bool onGpu = resolveSampler(a);
  const GlOptions gl = resolveGlCliOptions(a.gl);
  EmbreeDevice device(a.embree_config);
  ProgressBar bar;
  BuildHooks hooks;
  addProgressHooks(hooks, bar);

  // FNV-1a is one serial chain of multiplies (0.1 s for a 74 MB file): it runs beside the load
  // and the build, which leave a core idle part of the time, instead of after them.
  std::future<uint64_t> sourceHash =
      std::async(std::launch::async, [&] { return fnv1a64File(a.mesh); });
  const Mesh mesh = loadMesh(a.mesh);
  std::printf("%s\n", formatLoadReport(mesh.report).c_str());
  if (onGpu) checkGpuSurfaceRule(a.options, mesh);
  std::optional<GlContext> context;
  std::optional<GpuSampler> gpu;
  if (onGpu) {
    openGlContext(context, gl, "--sampler cpu samples the maps with Embree, no GL");
    gpu.emplace(*context, mesh);
    hooks.sampler = [&](const ClassifiedGrid& grid, int mapSize, const ProgressCallback& progress) {
      return gpu->sample(grid, mapSize, progress);
    };
  }
  BuildReport report;
  if (a.options.grid == 0) printGridSearch(a.options);
  std::fflush(stdout);
  Representation rep = buildRepresentation(mesh, a.options, device, hooks, &report);
  bar.finish();
  recordSourceFile(rep, a.mesh, sourceHash.get());
  saveRepresentation(rep, a.out);

  const GridTrial& t = report.chosen;
  printModelTable(rep, t, report);
  printCrossings(rep);
  if (onGpu)
    printGpuSamplerTimes(*context, *gpu, rep.grid_n, report);
  else
    std::printf("Embree scene %.3f s (%s, %s); build total %.3f s (scene and every N tried)\n",
                report.scene_seconds, device.describe().c_str(), traceCallName(hooks.call),
                report.total_seconds);
  printBuildEnd(rep, t, report, a.out);
}

void describeBuild(CLI::App& sub, BuildArgs& args) {
  sub.description("Build the cubic-cell relief representation of a mesh (.ccr)");
  sub.add_option("mesh", args.mesh, "Mesh file (PLY, OFF, OBJ, STL)")->required();
  sub.add_option("-o,--output", args.out, "Output representation (.ccr)")->required();
  addBuildCliOptions(sub, args.build);
  sub.add_option("--embree-config", args.embree_config,
                 "Embree device configuration, e.g. isa=avx2 to pin the ISA");
  sub.add_option("--sampler", args.sampler,
                 "Who samples the maps: cpu (Embree traces each texel's projection line) or gpu "
                 "(the rasterizer draws each cell's triangles through its projection, the "
                 "paper's section 3.3.2)")
      ->default_val(kDefaultSampler);
  addGlCliOptions(sub, args.gl, " for --sampler gpu");
}

}  // namespace

constinit const Command kBuild{"build", defineCommand<runBuild, describeBuild>};

}  // namespace cr::cmd
