// SPDX-License-Identifier: MIT
// The subcommands of `cuberelief`: each lives in its own cmd_*.cpp, which defines its Command;
// main.cpp lists them in the order --help shows them.
#pragma once
#include <memory>

#include <CLI/CLI.hpp>

namespace cr::cmd {

// One subcommand: its name, what adds its options and its run to the subcommand once main has
// created it, and its description as --help lists it. Only literals and function addresses, so
// every Command is constant-initialised (constinit where it is defined) and main can read them
// whatever order the files' statics are initialised in.
struct Command {
  const char* name;
  void (*define)(CLI::App& sub);
  const char* description;
};

// Command::define for a command whose options (added by AddOptions(sub, args)) fill one Args,
// default-constructed, that Run(args) is called with once the command line is parsed.
template <class Args, auto Run, auto AddOptions>
void defineCommand(CLI::App& sub) {
  auto args = std::make_shared<Args>();
  AddOptions(sub, *args);
  sub.callback([args] { Run(*args); });
}

extern const Command kTraceRef, kSubdivide, kInfo, kExportMaps, kBuild, kRender, kCompare, kSweep,
    kGate, kExtract, kTraceScene, kCompareScene;

}  // namespace cr::cmd
