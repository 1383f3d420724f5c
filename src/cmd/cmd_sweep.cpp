// SPDX-License-Identifier: MIT
// cuberelief sweep: the error against texture size and grid size, with the storage beside it,
// so the report shows whether finer maps converge and at what cost.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include <cuberelief/construction/construction.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/image_io.h>
#include "build_options.h"
#include "cli_util.h"
#include "commands.h"
#include "comparison.h"

namespace cr::cmd {

namespace {

struct SweepArgs {
  std::string mesh;
  std::string out;
  std::string tex = "16,32,64,128,256";
  std::string grids = "auto";
  std::string layers = std::to_string(BuildOptions{}.max_layers);
  std::string views = "0,6";
  std::string size = "256x256";
  float ior = 1.5f;
  ReliefCliOptions relief;
  bool no_html = false;
};

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

nlohmann::json nullable(const nlohmann::json& j) { return j.is_null() ? nlohmann::json() : j; }

void runSweep(const SweepArgs& a) {
  requireImageModule();  // its outputs include images
  CompareSettings s;
  GlOptions gl;
  applyReliefCliOptions(a.relief, s, gl);
  s.views = parseViewList(a.views);
  parseImageSize(a.size, s.width, s.height);
  s.ior = a.ior;
  s.write_images = false;
  s.quiet = true;
  const std::vector<int> texSizes = parseIntList(a.tex, "--tex");
  const std::vector<int> layerCounts = parseIntList(a.layers, "--max-layers");
  std::vector<BuildOptions> runs;
  for (int k : layerCounts)
    for (const std::string& g : splitList(a.grids))
      for (int t : texSizes) {
        BuildCliOptions b;
        b.grid = g;
        b.options.texture_size = t;
        b.options.max_layers = k;
        runs.push_back(resolveBuildOptions(b));  // every option checked before the first build
      }

  Comparison cmp(a.mesh, gl, !s.relief_on_cpu);
  std::printf("%s\n%zu builds, views %s at %dx%d; GL: %s\n",
              formatLoadReport(cmp.mesh().report).c_str(), runs.size(), a.views.c_str(), s.width,
              s.height, cmp.glRenderer().c_str());
  std::printf("%3s %5s %5s %8s %10s %10s %10s %10s %10s %8s\n", "K", "N", "T", "G cells", "bytes",
              "prim agree", "pos p99", "nrm p90", "refl same", "build s");
  ensureDirectory(a.out);
  nlohmann::json out = nlohmann::json::array();
  for (const BuildOptions& o : runs) {
    const auto t0 = std::chrono::steady_clock::now();
    Representation rep = buildRepresentation(cmp.mesh(), o, cmp.device());
    const double buildSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    recordSourceFile(rep, a.mesh);
    nlohmann::json r = cmp.run(rep, "", s, "", true);
    nlohmann::json run = modelJson(rep, "");
    run.erase("path");
    run["grid_option"] = o.grid == 0 ? nlohmann::json("auto") : nlohmann::json(o.grid);
    run["build_seconds"] = buildSeconds;
    run["summary"] = r["summary"];
    const nlohmann::json& p = r["summary"]["primary"];
    auto pc = [](const nlohmann::json& v) {
      return v.is_null() ? std::string("-")
                         : std::to_string(100.0 * v.get<double>()).substr(0, 7) + "%";
    };
    std::printf(
        "%3d %5d %5d %8zu %10llu %10s %10s %10s %10s %8.2f\n", o.max_layers, rep.grid_n,
        rep.texture_size, rep.cells.size(), run["bytes"].get<unsigned long long>(),
        pc(p["hit_agreement"]).c_str(), pc(nullable(p["position_error"]["p99"])).c_str(),
        p["normal_error_deg"]["p90"].is_null()
            ? "-"
            : std::to_string(p["normal_error_deg"]["p90"].get<double>()).substr(0, 6).c_str(),
        pc(r["summary"]["reflected_same_rays"]["hit_agreement"]).c_str(), buildSeconds);
    std::fflush(stdout);
    out.push_back(std::move(run));
  }
  const nlohmann::json sweep = {{"tool", "cuberelief sweep"},
                                {"version", CUBERELIEF_VERSION},
                                {"mesh", meshJson(cmp)},
                                {"gl_renderer", cmp.glRenderer()},
                                {"gl_version", cmp.glVersion()},
                                {"views", s.views},
                                {"size", {s.width, s.height}},
                                {"ior", s.ior},
                                {"runs", out}};
  writeJsonFile(std::filesystem::path(a.out) / "sweep.json", sweep);
  finishReport(a.out, "sweep.json", a.no_html);
}

void describeSweep(CLI::App& sub, SweepArgs& args) {
  sub.description(
      "Accuracy against texture size and grid size, with storage: one build and comparison per "
      "pair; writes sweep.json and index.html");
  addSourceMesh(sub, args.mesh);
  addOutputFolder(sub, args.out);
  sub.add_option("--tex", args.tex, "Texture sizes T, comma-separated")
      ->default_val("16,32,64,128,256");
  sub.add_option("--grid", args.grids, "Grid sizes N (or auto), comma-separated")
      ->default_val("auto");
  sub.add_option("--max-layers", args.layers,
                 "Crossings stored per texel line (K), comma-separated: 1 is the paper's maps")
      ->default_val(args.layers);
  sub.add_option("--views", args.views, "Standard views: all, or a list like 0,6")
      ->default_val("0,6");
  sub.add_option("--size", args.size, "Image size WxH")->default_val("256x256");
  addIorOption(sub, args.ior);
  addReliefCliOptions(sub, args.relief);
  sub.add_flag("--no-html", args.no_html, "Write sweep.json only");
}

}  // namespace

constinit const Command kSweep{"sweep", defineCommand<runSweep, describeSweep>};

}  // namespace cr::cmd
