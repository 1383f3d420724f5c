// SPDX-License-Identifier: MIT
// The subcommands of `cuberelief`: each lives in its own cmd_*.cpp, which defines its Command;
// main.cpp lists them in the order --help shows them.
#pragma once
#include <memory>

#include <CLI/CLI.hpp>

namespace cr::cmd {

// One subcommand: its name, and what gives the subcommand (once main has created it) its
// description, its options and its run. Only a literal and a function address, so every Command
// is constant-initialised (constinit where it is defined) and main can read them whatever order
// the files' statics are initialised in.
struct Command {
  const char* name;
  void (*define)(CLI::App& sub);
};

// The Args a describe function void(CLI::App& sub, Args& args) fills.
template <class Describe>
struct DescribedArgs;
template <class Args>
struct DescribedArgs<void (*)(CLI::App&, Args&)> {
  using type = Args;
};

// Command::define for a command whose description and options are given by Describe(sub, args),
// the options filling one Args (default-constructed) that Run(args) is called with once the
// command line is parsed.
template <auto Run, auto Describe>
void defineCommand(CLI::App& sub) {
  auto args = std::make_shared<typename DescribedArgs<decltype(Describe)>::type>();
  Describe(sub, *args);
  sub.callback([args] { Run(*args); });
}

extern const Command kTraceRef, kSubdivide, kInfo, kExportMaps, kBuild, kRender, kCompare, kSweep,
    kGate, kExtract, kErrors, kTraceScene, kCompareScene;

}  // namespace cr::cmd
