// SPDX-License-Identifier: MIT
// cuberelief compare: the relief representation against Embree on the original mesh, ray by ray,
// per ray kind, with heatmaps, report.json and index.html.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include <cuberelief/construction/construction.h>
#include <cuberelief/reference/point_distance.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/image_io.h>
#include "build_options.h"
#include "cli_util.h"
#include "commands.h"
#include "comparison.h"
#include "render_options.h"

namespace cr::cmd {

namespace {

struct CompareArgs {
  std::string mesh;
  std::string out;
  std::string model;
  BuildCliOptions build;
  std::string views = "all";
  std::string camera;
  std::string size = "512x512";
  float ior = 1.5f;
  ReliefCliOptions relief;
  bool no_html = false;
  bool reconstruction = false;
};

std::string num(const nlohmann::json& v, const char* fmt) {
  if (v.is_null()) return "-";
  char b[32];
  std::snprintf(b, sizeof b, fmt, v.get<double>());
  return b;
}

void runCompare(const CompareArgs& a) {
  requireImageModule();  // its outputs include images
  CompareSettings s;
  GlOptions gl;
  applyReliefCliOptions(a.relief, s, gl);
  s.camera_file = a.camera;
  if (a.camera.empty()) s.views = parseViewList(a.views);
  parseImageSize(a.size, s.width, s.height);
  s.ior = a.ior;
  // Options are checked before anything slow happens.
  const BuildOptions buildOptions = resolveBuildOptions(a.build);

  Comparison cmp(a.mesh, gl, !s.relief_on_cpu);
  std::printf("%s\n", formatLoadReport(cmp.mesh().report).c_str());
  Representation rep;
  if (!a.model.empty()) {
    rep = loadRepresentation(a.model);
    cmp.checkModelSource(rep, a.model);
    std::printf("model %s: N = %d, T = %d, %zu G cells\n", a.model.c_str(), rep.grid_n,
                rep.texture_size, rep.cells.size());
  } else {
    BuildReport report;
    rep = buildRepresentation(cmp.mesh(), buildOptions, cmp.device(), {}, &report);
    recordSourceFile(rep, a.mesh);
    std::printf("built N = %d, T = %d, %zu G cells, %u domain faces in %.2f s (%s)\n", rep.grid_n,
                rep.texture_size, rep.cells.size(), rep.layer_count, report.total_seconds,
                report.stop_reason.c_str());
  }
  std::printf("relief backend: %s; GL: %s, %s\n", s.relief_on_cpu ? "relief-cpu" : "relief-gpu",
              cmp.glRenderer().c_str(), cmp.glVersion().c_str());
  std::fflush(stdout);

  ensureDirectory(a.out);
  nlohmann::json report = cmp.run(rep, a.model, s, a.out, false);
  if (a.reconstruction) {
    // The maps as a triangle mesh per level of detail, against the mesh (extract --measure).
    std::printf("measuring the reconstruction at every level of detail\n");
    std::fflush(stdout);
    report["reconstruction"] = reconstructionJson(
        cmp.device(), rep, cmp.mesh(), kDefaultDistanceSamples, kDefaultDistanceSeed, true);
  }
  writeJsonFile(std::filesystem::path(a.out) / "report.json", report);

  std::printf("\n%-20s %9s %10s %9s %9s %9s %9s %8s %11s %11s %8s\n", "ray kind", "rays",
              "agreement", "rel-only", "ref-only", "pos p50", "pos p99", "nrm p90", "relief r/s",
              "embree r/s", "samples");
  for (const auto& kind : report["kinds"]) {
    const nlohmann::json& b = report["summary"][kind.get<std::string>()];
    std::printf(
        "%-20s %9llu %10s %9llu %9llu %9s %9s %8s %11s %11s %8s\n", kind.get<std::string>().c_str(),
        b["rays"].get<unsigned long long>(), percentOrDash(b["hit_agreement"]).c_str(),
        b["relief_only"].get<unsigned long long>(), b["reference_only"].get<unsigned long long>(),
        percentOrDash(b["position_error"]["p50"]).c_str(),
        percentOrDash(b["position_error"]["p99"]).c_str(),
        num(b["normal_error_deg"]["p90"], "%.2f").c_str(),
        num(b["relief_rays_per_second"], "%.3g").c_str(),
        num(b["reference_rays_per_second"], "%.3g").c_str(),
        num(b["samples_per_ray"]["mean"], "%.1f").c_str());
  }
  std::printf(
      "(position errors as a fraction of the bounding-box diagonal %.4g; normal errors in "
      "degrees; shaded PSNR %s dB)\n",
      cmp.diagonal(), num(report["summary"]["shaded_psnr_db"], "%.2f").c_str());
  finishReport(a.out, "report.json", a.no_html);
}

void describeCompare(CLI::App& sub, CompareArgs& args) {
  sub.description(
      "Compare the relief representation with Embree on the mesh, ray by ray: primary, "
      "reflected and refracted rays; writes report.json, heatmaps and index.html");
  addSourceMesh(sub, args.mesh);
  addOutputFolder(sub, args.out);
  sub.add_option("--model", args.model,
                 "A .ccr built from this mesh (without it, the model is built with the build "
                 "options below)");
  addBuildCliOptions(sub, args.build);
  auto* views =
      sub.add_option("--views", args.views, "Standard views: all, or a list like 0,6,13 or 0-5")
          ->default_val("all");
  sub.add_option("--camera", args.camera, "One JSON camera instead of the standard views")
      ->excludes(views);
  sub.add_option("--size", args.size, "Image size WxH for the standard views")
      ->default_val("512x512");
  addIorOption(sub, args.ior);
  addReliefCliOptions(sub, args.relief);
  addNoHtmlFlag(sub, args.no_html);
  sub.add_flag("--reconstruction", args.reconstruction,
               "Also measure the maps' triangle mesh at every level of detail against the mesh "
               "(as extract --measure --all-levels does): report.json \"reconstruction\"");
}

}  // namespace

constinit const Command kCompare{"compare", defineCommand<runCompare, describeCompare>};

}  // namespace cr::cmd
