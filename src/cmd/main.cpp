// SPDX-License-Identifier: MIT
#include <string>

#include <cuberelief/util/error.h>
#include <cuberelief/util/image_io.h>
#include "commands.h"

namespace {

// The version, and where the image module was found (or why not), which tells an installed
// cuberelief from a build tree's.
std::string versionText() {
  std::string images;
  try {
    images = cr::imageModulePath();
  } catch (const cr::Error& e) {
    images = std::string("unavailable: ") + e.what();
  }
  return std::string("cuberelief ") + CUBERELIEF_VERSION + "\nimage module: " + images;
}

// Every subcommand, in the order --help lists them.
constexpr const cr::cmd::Command* kCommands[] = {
    &cr::cmd::kTraceRef,    &cr::cmd::kSubdivide, &cr::cmd::kInfo,    &cr::cmd::kExportMaps,
    &cr::cmd::kBuild,       &cr::cmd::kRender,    &cr::cmd::kCompare, &cr::cmd::kSweep,
    &cr::cmd::kGate,        &cr::cmd::kExtract,   &cr::cmd::kErrors,  &cr::cmd::kTraceScene,
    &cr::cmd::kCompareScene};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "cuberelief: relief mapping on cubic cell complexes (Apaza and Andujar, GRAPP 2010),\n"
      "checked ray by ray against Embree on the original mesh."};
  app.require_subcommand(1);
  app.set_version_flag("--version", versionText,
                       "Print the version and the image module's path, and exit");
  for (const cr::cmd::Command* c : kCommands) c->define(*app.add_subcommand(c->name));
  return cr::runReportingErrors("cuberelief", [&] {
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      // --help, --help-all and --version end here too, with exit code 0.
      const int rc = app.exit(e);
      return rc == 0 ? 0 : static_cast<int>(cr::ExitCode::Usage);
    }
    return 0;
  });
}
