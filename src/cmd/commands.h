// SPDX-License-Identifier: MIT
// Each subcommand of `cuberelief` lives in its own cmd_*.cpp and registers itself here.
#pragma once
#include <CLI/CLI.hpp>

namespace cr::cmd {

void registerTraceRef(CLI::App& app);
void registerSubdivide(CLI::App& app);
void registerInfo(CLI::App& app);
void registerExportMaps(CLI::App& app);
void registerBuild(CLI::App& app);
void registerRender(CLI::App& app);
void registerCompare(CLI::App& app);
void registerSweep(CLI::App& app);
void registerGate(CLI::App& app);
void registerExtract(CLI::App& app);
void registerTraceScene(CLI::App& app);
void registerCompareScene(CLI::App& app);

}  // namespace cr::cmd
