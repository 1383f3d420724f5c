// SPDX-License-Identifier: MIT
#include "relief_options.h"

#include <CLI/CLI.hpp>

#include "error.h"

namespace cr::cmd {

void addReliefCliOptions(CLI::App& sub, ReliefCliOptions& o) {
  sub.add_option("--backend", o.backend, "Relief backend: gpu (GL) or cpu (the CPU oracle, no GL "
                                         "needed)")
      ->default_val("gpu");
  sub.add_option("--primary", o.primary,
                 "Primary rays on the GPU: fragment (rasterize the G cells, the paper's), compute, "
                 "or auto (the faster here)")
      ->default_val("auto");
  sub.add_option("--linear-steps", o.search.linear_steps,
                 "Linear-search samples per cell length in G cells")
      ->default_val(ReliefSearchOptions{}.linear_steps)
      ->check(CLI::Range(1, 256));
  sub.add_option("--binary-steps", o.search.binary_steps,
                 "Bisections of the interval holding the first crossing")
      ->default_val(ReliefSearchOptions{}.binary_steps)
      ->check(CLI::Range(0, 24));
  sub.add_option("--gl-device", o.gl_device,
                 "EGL device: auto, surfaceless, or an index (cuberelief_gl_probe --list)")
      ->default_val("auto");
  sub.add_flag("--gl-debug", o.gl_debug,
               "Debug GL context; prints GL errors and high-severity messages");
}

ReliefChoice resolveReliefCliOptions(const ReliefCliOptions& o) {
  ReliefChoice c;
  if (o.backend != "gpu" && o.backend != "cpu")
    throw Error(ExitCode::Usage, "--backend '" + o.backend + "' must be gpu or cpu.");
  c.on_cpu = o.backend == "cpu";
  if (o.primary == "fragment")
    c.primary = PrimaryPath::Fragment;
  else if (o.primary == "compute")
    c.primary = PrimaryPath::Compute;
  else if (o.primary != "auto")
    throw Error(ExitCode::Usage,
                "--primary '" + o.primary + "' must be auto, fragment or compute.");
  c.search = o.search;
  c.gl.device = parseGlDeviceOption(o.gl_device);
  c.gl.debug = o.gl_debug;
  return c;
}

}  // namespace cr::cmd
