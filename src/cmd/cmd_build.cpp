// SPDX-License-Identifier: MIT
// cuberelief build: mesh -> .ccr representation, with a summary in the shape of the paper's
// Table 1.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>

#include <unistd.h>

#include "ccr_format.h"
#include "commands.h"
#include "construction.h"
#include "embree_scene.h"
#include "error.h"
#include "mesh.h"

namespace cr::cmd {

namespace {

struct BuildArgs {
  std::string mesh;
  std::string out;
  std::string grid = "auto";
  BuildOptions options;
  std::string embree_config;
};

int parseGrid(const std::string& s) {
  if (s == "auto") return 0;
  try {
    size_t used = 0;
    const int n = std::stoi(s, &used);
    if (used == s.size() && n >= 1) return n;
  } catch (const std::exception&) {
  }
  throw Error(ExitCode::Usage, "--grid '" + s + "' must be auto or a grid size N >= 1.");
}

// A one-line progress bar on stderr, only when stderr is a terminal (logs get the per-grid lines
// on stdout and nothing else), and only once a stage has run for a second.
class ProgressBar {
 public:
  ProgressBar() : enabled_(::isatty(STDERR_FILENO) == 1) {}
  void start(const std::string& label) {
    std::lock_guard<std::mutex> lock(mutex_);
    label_ = label;
    t0_ = Clock::now();
    last_ = t0_;
    drawn_ = false;
  }
  void update(size_t done, size_t total) {
    if (!enabled_ || total == 0) return;
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;  // another worker is drawing; skipping a frame is fine
    const auto now = Clock::now();
    if (now - t0_ < std::chrono::seconds(1) || (now - last_ < kFrame && done < total)) return;
    last_ = now;
    const int width = 30;
    const int filled = int(double(done) / double(total) * width);
    std::fprintf(stderr, "\r%s [%s%s] %3d%% (%zu/%zu faces)", label_.c_str(),
                 std::string(size_t(filled), '#').c_str(),
                 std::string(size_t(width - filled), '.').c_str(), int(100.0 * done / total), done,
                 total);
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (enabled_ && drawn_) std::fprintf(stderr, "\r\033[K");
    drawn_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::milliseconds kFrame{100};
  bool enabled_;
  std::mutex mutex_;
  std::string label_;
  Clock::time_point t0_, last_;
  bool drawn_ = false;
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

void runBuild(BuildArgs& a) {
  a.options.grid = parseGrid(a.grid);
  checkBuildOptions(a.options);
  EmbreeDevice device(a.embree_config);
  ProgressBar bar;
  BuildHooks hooks;
  const bool autoGrid = a.options.grid == 0;
  hooks.onGridStart = [&](int n) { bar.start("sampling N = " + std::to_string(n)); };
  hooks.onSampling = [&](size_t done, size_t total) { bar.update(done, total); };
  hooks.onGridDone = [&](const GridTrial& t) {
    bar.finish();
    if (!autoGrid) return;
    std::printf(
        "  N = %-4d %7zu G cells %8zu domain faces  overlap %6.2f%%  (cells %.3f s, "
        "sampling %.3f s)\n",
        t.n, t.grey_cells, t.domain_faces, 100.0 * t.overlap_ratio, t.cells_seconds,
        t.sampling_seconds);
    std::fflush(stdout);
  };

  const Mesh mesh = loadMesh(a.mesh);
  std::printf("%s\n", formatLoadReport(mesh.report).c_str());
  BuildReport report;
  if (autoGrid)
    std::printf(
        "choosing the grid size: doubling N while the overlap ratio is above %.2f%% "
        "(up to N = %d)\n",
        100.0 * a.options.overlap_threshold, a.options.max_grid);
  std::fflush(stdout);
  Representation rep = buildRepresentation(mesh, a.options, device, hooks, &report);
  bar.finish();
  recordSourceFile(rep, a.mesh);
  saveRepresentation(rep, a.out);

  const GridTrial& t = report.trials.back();
  const std::string tex = std::to_string(rep.texture_size) + "x" + std::to_string(rep.texture_size);
  std::printf("\n%-22s %8s %5s %8s %8s %9s %10s %10s %9s %9s %8s\n", "model", "faces", "N",
              "G cells", "domain", "texture", "distance", "all maps", "cells", "sampling",
              "overlap");
  std::printf("%-22s %8s %5d %8zu %8u %9s %10s %10s %7.3f s %7.3f s %7.2f%%\n",
              rep.source_name.c_str(), faceCount(rep.stats.source_faces).c_str(), rep.grid_n,
              rep.cells.size(), rep.layer_count, tex.c_str(),
              formatBytes(rep.distanceBytes()).c_str(), formatBytes(rep.mapBytes()).c_str(),
              t.cells_seconds, t.sampling_seconds, 100.0 * rep.stats.overlapRatio());
  std::printf("\ngrid: %s (%zu of the G cells interior, case 6); projections: --cop %s\n",
              report.stop_reason.c_str(), t.interior_grey_cells, rep.options.cop.c_str());
  std::printf("Embree scene %.3f s (%s, %s); build total %.3f s (scene and every N tried)\n",
              report.scene_seconds, device.describe().c_str(), traceCallName(hooks.call),
              report.total_seconds);
  if (t.truncated_lines > 0)
    std::printf(
        "warning: %llu texel lines cross the surface more than %d times; only the "
        "first %d crossings were counted\n",
        static_cast<unsigned long long>(t.truncated_lines), kMaxCrossingsPerLine,
        kMaxCrossingsPerLine);
  if (mesh.report.boundary_edges > 0)
    std::printf(
        "warning: the mesh is open (%lld boundary edges); the representation models "
        "solids, so surfaces seen from their back side will be wrong\n",
        static_cast<long long>(mesh.report.boundary_edges));
  std::error_code ec;
  const auto size = std::filesystem::file_size(a.out, ec);
  std::printf("wrote %s (%s)\n", a.out.c_str(), ec ? "?" : formatBytes(size).c_str());
}

}  // namespace

void registerBuild(CLI::App& app) {
  auto args = std::make_shared<BuildArgs>();
  CLI::App* sub =
      app.add_subcommand("build", "Build the cubic-cell relief representation of a mesh (.ccr)");
  sub->add_option("mesh", args->mesh, "Mesh file (PLY, OFF, OBJ, STL)")->required();
  sub->add_option("-o,--output", args->out, "Output representation (.ccr)")->required();
  sub->add_option("--grid", args->grid,
                  "Grid size N, or auto: start at 1 and double while the overlap ratio is above "
                  "--overlap-threshold (paper section 3.3.3)")
      ->default_val("auto");
  sub->add_option("--tex", args->options.texture_size, "Texels per map side T")
      ->default_val(64)
      ->check(CLI::Range(kMinTextureSize, kMaxTextureSize));
  sub->add_option("--max-grid", args->options.max_grid,
                  "Largest N --grid auto may choose (it tries the powers of two up to it)")
      ->default_val(64)
      ->check(CLI::Range(1, kMaxGridSize));
  sub->add_option("--overlap-threshold", args->options.overlap_threshold,
                  "Overlap ratio (hidden / all surface crossings) under which auto stops")
      ->default_val(kDefaultOverlapThreshold)
      ->check(CLI::Range(0.0f, 1.0f));
  sub->add_option("--cop", args->options.cop,
                  "Projection parameters: center (the paper's: cell, face and edge middles) or "
                  "centroid (fitted to the cell's geometry)")
      ->default_val("center")
      ->check(CLI::IsMember({"center", "centroid"}));
  sub->add_option("--embree-config", args->embree_config,
                  "Embree device configuration, e.g. isa=avx2 to pin the ISA");
  sub->callback([args] { runBuild(*args); });
}

}  // namespace cr::cmd
