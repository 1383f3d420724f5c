// SPDX-License-Identifier: MIT
#include "relief_options.h"

#include <CLI/CLI.hpp>

#include <cuberelief/util/error.h>

namespace cr::cmd {

void addReliefCliOptions(CLI::App& sub, ReliefCliOptions& o) {
  sub.add_option("--backend", o.backend,
                 "Relief backend: gpu (GL) or cpu (the CPU oracle, no GL "
                 "needed)")
      ->default_val("gpu");
  sub.add_option("--primary", o.primary,
                 "Primary rays on the GPU: fragment (rasterize the G cells, the paper's), compute, "
                 "or auto (the faster here)")
      ->default_val("auto");
  sub.add_option("--search", o.search_kind,
                 "skip (the default: empty space crossed by the skip tables, regula falsi) or "
                 "linear (every lattice point sampled, bisection: the search it replaced)")
      ->default_val("skip");
  sub.add_option("--linear-steps", o.search.linear_steps,
                 "Linear-search samples per cell length in G cells")
      ->default_val(ReliefSearchOptions{}.linear_steps)
      ->check(CLI::Range(1, 256));
  sub.add_option("--binary-steps", o.search.binary_steps,
                 "--search linear: bisections of the interval holding the first crossing")
      ->default_val(ReliefSearchOptions{}.binary_steps)
      ->check(CLI::Range(0, 24));
  sub.add_option("--subcells", o.search.subcells,
                 "--search skip: sub-cells per G cell side of the skip tables (B)")
      ->default_val(ReliefSearchOptions{}.subcells)
      ->check(CLI::Range(1, kMaxSubcells));
  addGlCliOptions(sub, o.gl, "");
  sub.add_option("--mode", o.mode,
                 "raycast (the relief search) or mesh (rasterize the maps as geometry images on "
                 "the GPU, paper section 3.5.1: primary rays; reflected and refracted rays from "
                 "its hits by the compute search)")
      ->default_val("raycast");
  sub.add_option("--lod", o.lod,
                 "--mode mesh: level of detail of the distance maps, 0 (T x T) to the model's "
                 "last (2 x 2); each level halves the map side")
      ->default_val(0);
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
  if (o.search_kind == "skip")
    c.search.search = ReliefSearch::Skip;
  else if (o.search_kind == "linear")
    c.search.search = ReliefSearch::Linear;
  else
    throw Error(ExitCode::Usage, "--search '" + o.search_kind + "' must be skip or linear.");
  c.gl = resolveGlCliOptions(o.gl);
  if (o.mode != "raycast" && o.mode != "mesh")
    throw Error(ExitCode::Usage, "--mode '" + o.mode + "' must be raycast or mesh.");
  c.mesh = o.mode == "mesh";
  if (c.mesh && c.on_cpu)
    throw Error(ExitCode::Usage,
                "--mode mesh rasterizes on the GPU; it does not take --backend cpu.");
  if (!c.mesh && o.lod != 0) throw Error(ExitCode::Usage, "--lod applies to --mode mesh only.");
  if (o.lod < 0)
    throw Error(ExitCode::Usage, "--lod must be 0 or more, not " + std::to_string(o.lod) + ".");
  c.lod = o.lod;
  return c;
}

}  // namespace cr::cmd
