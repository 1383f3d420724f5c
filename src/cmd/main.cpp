// SPDX-License-Identifier: MIT
#include <cstdio>
#include <exception>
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "cuberelief: relief mapping on cubic cell complexes (Apaza and Andujar, GRAPP 2010),\n"
      "checked ray by ray against Embree on the original mesh."};
  app.require_subcommand(1);
  app.set_version_flag("--version", versionText,
                       "Print the version and the image module's path, and exit");
  cr::cmd::registerTraceRef(app);
  cr::cmd::registerSubdivide(app);
  cr::cmd::registerInfo(app);
  cr::cmd::registerExportMaps(app);
  cr::cmd::registerBuild(app);
  cr::cmd::registerRender(app);
  cr::cmd::registerCompare(app);
  cr::cmd::registerSweep(app);
  cr::cmd::registerGate(app);
  cr::cmd::registerExtract(app);
  cr::cmd::registerTraceScene(app);
  cr::cmd::registerCompareScene(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return static_cast<int>(cr::ExitCode::Usage);
  } catch (const cr::Error& e) {
    std::fprintf(stderr, "cuberelief: error: %s\n", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cuberelief: internal error: %s\n", e.what());
    return static_cast<int>(cr::ExitCode::Failure);
  }
  return 0;
}
