// SPDX-License-Identifier: MIT
// The representation's build options on the command line, shared by build, compare, sweep.
#pragma once
#include <string>

#include <cuberelief/representation/representation.h>

namespace CLI {
class App;
}

namespace cr::cmd {

struct BuildCliOptions {
  std::string grid = "auto";
  std::string surface = "auto";
  std::string error_budget;  // empty: the defaults
  uint64_t max_map_mib = kDefaultAutoMaxMapBytes >> 20;
  BuildOptions options;
};

// Adds --grid, --tex, --max-grid, --max-map-mib, --error-budget, --max-layers, --cop and --surface.
void addBuildCliOptions(CLI::App& sub, BuildCliOptions& o);
// "auto" -> 0, else N >= 1; throws cr::Error(Usage).
int parseGrid(const std::string& s);
// "P99[,DISAGREE]", each a fraction ("0.0005") or a percentage ("0.05%"); one figure sets both.
// Sets o's error_p99 and error_disagreement; throws cr::Error(Usage).
void parseErrorBudget(const std::string& s, BuildOptions& o);
// The options with --grid parsed and every range checked (checkBuildOptions).
BuildOptions resolveBuildOptions(const BuildCliOptions& o);

}  // namespace cr::cmd
