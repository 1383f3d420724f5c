// SPDX-License-Identifier: MIT
// The representation's build options on the command line, shared by build, compare, sweep.
#pragma once
#include <string>

#include "representation.h"

namespace CLI {
class App;
}

namespace cr::cmd {

struct BuildCliOptions {
  std::string grid = "auto";
  std::string surface = "auto";
  BuildOptions options;
};

// Adds --grid, --tex, --max-grid, --overlap-threshold, --max-layers, --cop and --surface.
void addBuildCliOptions(CLI::App& sub, BuildCliOptions& o);
// "auto" -> 0, else N >= 1; throws cr::Error(Usage).
int parseGrid(const std::string& s);
// The options with --grid parsed and every range checked (checkBuildOptions).
BuildOptions resolveBuildOptions(const BuildCliOptions& o);

}  // namespace cr::cmd
