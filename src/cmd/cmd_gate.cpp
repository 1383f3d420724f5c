// SPDX-License-Identifier: MIT
// cuberelief gate GATE.json: the regression gate. Runs the comparisons the file names and fails
// (exit 6) naming every metric past its threshold. The file's format is in README ("The gate").
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include <cuberelief/construction/construction.h>
#include <cuberelief/eval/gate.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include "build_options.h"
#include "cli_util.h"
#include "commands.h"
#include "comparison.h"

namespace cr::cmd {

namespace {

struct GateArgs {
  std::string gate;
  std::string out;
  int texture_size = 0;  // overrides, for a deliberately degraded run
  std::string grid;
  ReliefCliOptions relief;
};

void runGate(const GateArgs& a) {
  namespace fs = std::filesystem;
  const std::vector<GateModel> models = readGateFile(a.gate);
  std::vector<GateCheck> checks;
  for (const GateModel& model : models) {
    const std::string& name = model.name;
    const fs::path mesh = model.mesh;
    BuildCliOptions build;
    build.grid = a.grid.empty() ? model.grid : a.grid;
    build.options.texture_size = a.texture_size > 0 ? a.texture_size : model.texture_size;
    CompareSettings s;
    GlOptions gl;
    applyReliefCliOptions(a.relief, s, gl);
    s.views = model.views;
    s.width = model.width;
    s.height = model.height;
    s.ior = model.ior;
    s.write_images = !a.out.empty();
    s.quiet = true;
    const BuildOptions options = resolveBuildOptions(build);

    std::printf("gate %s: %s, grid %s, T = %d, %zu views at %dx%d\n", name.c_str(),
                mesh.string().c_str(), build.grid.c_str(), options.texture_size, s.views.size(),
                s.width, s.height);
    std::fflush(stdout);
    Comparison cmp(mesh.string(), gl, !s.relief_on_cpu);
    Representation rep = buildRepresentation(cmp.mesh(), options, cmp.device());
    recordSourceFile(rep, mesh.string());
    const std::string dir = a.out.empty() ? "" : (fs::path(a.out) / name).string();
    if (!dir.empty()) ensureDirectory(dir);
    const nlohmann::json report = cmp.run(rep, "", s, dir, false);
    if (!dir.empty()) writeJsonFile(fs::path(dir) / "report.json", report);
    nlohmann::json blocks = report["summary"];
    blocks[kGateModelKind] = report["model"];
    for (GateCheck& c : evaluateGate(model.thresholds, blocks, name, model.where)) {
      std::printf("  %s\n", c.describe().c_str());
      checks.push_back(std::move(c));
    }
    std::fflush(stdout);
  }
  std::string failures;
  size_t failed = 0;
  for (const GateCheck& c : checks)
    if (!c.pass) {
      ++failed;
      failures += "\n  " + c.describe();
    }
  if (failed)
    throw Error(ExitCode::GateFailed, std::to_string(failed) + " of " +
                                          std::to_string(checks.size()) +
                                          " gate checks failed:" + failures);
  std::printf("gate passed: %zu checks\n", checks.size());
}

void describeGate(CLI::App& sub, GateArgs& args) {
  sub.description(
      "The accuracy regression gate: run the comparisons of a gate file (results/"
      "gate.json) and fail naming every metric past its threshold");
  sub.add_option("gate", args.gate, "Gate file (JSON)")->required();
  sub.add_option("-o,--output", args.out, "Also write each model's report and images here");
  sub.add_option("--tex", args.texture_size,
                 "Override every model's texture size (to check that a degraded build fails)")
      ->check(CLI::Range(kMinTextureSize, kMaxTextureSize));
  sub.add_option("--grid", args.grid, "Override every model's grid (auto or N)");
  addReliefCliOptions(sub, args.relief);
}

}  // namespace

constinit const Command kGate{"gate", defineCommand<runGate, describeGate>};

}  // namespace cr::cmd
