// SPDX-License-Identifier: MIT
// cuberelief gate GATE.json: the regression gate. Runs the comparisons the file names and fails
// (exit 6) naming every metric past its threshold. The file's format is in README ("The gate").
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "build_options.h"
#include "commands.h"
#include "comparison.h"
#include "construction.h"
#include "error.h"
#include "fileutil.h"
#include "gate.h"

namespace cr::cmd {

namespace {

struct GateArgs {
  std::string gate;
  std::string out;
  int texture_size = 0;  // overrides, for a deliberately degraded run
  std::string grid;
  ReliefCliOptions relief;
};

nlohmann::json readJsonFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ExitCode::BadInput, path + ": cannot open the gate file");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {
    throw Error(ExitCode::BadInput, path + ": not valid JSON (" + e.what() + ")");
  }
}

template <typename T>
T field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw Error(ExitCode::BadInput, where + ": missing \"" + key + "\"");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(ExitCode::BadInput, where + ": \"" + key + "\" has the wrong type");
  }
}

void runGate(const GateArgs& a) {
  namespace fs = std::filesystem;
  const nlohmann::json gate = readJsonFile(a.gate);
  if (!gate.contains("models") || !gate["models"].is_array() || gate["models"].empty())
    throw Error(ExitCode::BadInput, a.gate + ": needs a non-empty \"models\" array");
  // Mesh paths are relative to the gate file, so the gate runs from any directory.
  const fs::path base = fs::absolute(a.gate).parent_path();

  std::vector<GateCheck> checks;
  for (size_t m = 0; m < gate["models"].size(); ++m) {
    const nlohmann::json& model = gate["models"][m];
    const std::string where = a.gate + ": models[" + std::to_string(m) + "]";
    const std::string name = field<std::string>(model, "name", where);
    const fs::path mesh = base / field<std::string>(model, "mesh", where);
    BuildCliOptions build;
    build.grid = model.value("grid", std::string("auto"));
    build.options.texture_size = model.value("tex", 64);
    if (a.texture_size > 0) build.options.texture_size = a.texture_size;
    if (!a.grid.empty()) build.grid = a.grid;
    CompareSettings s;
    GlOptions gl;
    applyReliefCliOptions(a.relief, s, gl);
    s.views = parseViewList(model.value("views", gate.value("views", std::string("all"))));
    parseImageSize(model.value("size", gate.value("size", std::string("128x128"))), s.width,
                   s.height);
    s.ior = model.value("ior", gate.value("ior", 1.5f));
    s.write_images = !a.out.empty();
    s.quiet = true;
    const BuildOptions options = resolveBuildOptions(build);
    if (!model.contains("thresholds"))
      throw Error(ExitCode::BadInput, where + ": missing \"thresholds\"");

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
    if (!dir.empty())
      writeFileAtomic((fs::path(dir) / "report.json").string(), report.dump(2) + "\n");
    for (GateCheck& c : evaluateGate(model["thresholds"], report["summary"], name, where)) {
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

}  // namespace

void registerGate(CLI::App& app) {
  auto args = std::make_shared<GateArgs>();
  CLI::App* sub = app.add_subcommand(
      "gate", "The accuracy regression gate: run the comparisons of a gate file (results/"
              "gate.json) and fail naming every metric past its threshold");
  sub->add_option("gate", args->gate, "Gate file (JSON)")->required();
  sub->add_option("-o,--output", args->out, "Also write each model's report and images here");
  sub->add_option("--tex", args->texture_size,
                  "Override every model's texture size (to check that a degraded build fails)")
      ->check(CLI::Range(kMinTextureSize, kMaxTextureSize));
  sub->add_option("--grid", args->grid, "Override every model's grid (auto or N)");
  addReliefCliOptions(*sub, args->relief);
  sub->callback([args] { runGate(*args); });
}

}  // namespace cr::cmd
