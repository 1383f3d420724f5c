// SPDX-License-Identifier: MIT
#include "build_options.h"

#include <CLI/CLI.hpp>

#include "cells.h"
#include "construction.h"
#include "error.h"

namespace cr::cmd {

int parseGrid(const std::string& s) {
  if (s == "auto") return 0;
  try {
    size_t used = 0;
    const int n = std::stoi(s, &used);
    if (used == s.size() && n >= 1) return n;
  } catch (const std::exception&) {
  }
  throw Error(ExitCode::Usage, "--grid '" + s + "' must be auto or a grid size N >= 1.");
}

void addBuildCliOptions(CLI::App& sub, BuildCliOptions& o) {
  sub.add_option("--grid", o.grid,
                 "Grid size N, or auto: start at 1 and double while the overlap ratio is above "
                 "--overlap-threshold (paper section 3.3.3)")
      ->default_val("auto");
  sub.add_option("--tex", o.options.texture_size, "Texels per map side T")
      ->default_val(64)
      ->check(CLI::Range(kMinTextureSize, kMaxTextureSize));
  sub.add_option("--max-grid", o.options.max_grid,
                 "Largest N --grid auto may choose (it tries the powers of two up to it)")
      ->default_val(64)
      ->check(CLI::Range(1, kMaxGridSize));
  sub.add_option("--overlap-threshold", o.options.overlap_threshold,
                 "Overlap ratio (hidden / all surface crossings) under which auto stops")
      ->default_val(kDefaultOverlapThreshold)
      ->check(CLI::Range(0.0f, 1.0f));
  sub.add_option("--max-layers", o.options.max_layers,
                 "Crossings stored per texel line (1 = the paper's single layer); each face keeps "
                 "as many as its own lines need, up to this")
      ->default_val(BuildOptions{}.max_layers)
      ->check(CLI::Range(1, kMaxCrossingLayers));
  sub.add_option("--cop", o.options.cop,
                 "Projection parameters: center (the paper's: cell, face and edge middles) or "
                 "centroid (fitted to the cell's geometry)")
      ->default_val("center")
      ->check(CLI::IsMember({"center", "centroid"}));
  sub.add_option("--surface", o.surface,
                 "How the surface bounds space: solid (closed: inside and outside along the whole "
                 "ray), two-sided (open: sheets hit from either side), or auto (two-sided when "
                 "the mesh has boundary edges)")
      ->default_val("auto")
      ->check(CLI::IsMember({"auto", "solid", "two-sided"}));
}

BuildOptions resolveBuildOptions(const BuildCliOptions& o) {
  BuildOptions b = o.options;
  b.grid = parseGrid(o.grid);
  b.surface = o.surface == "solid"       ? SurfaceRule::Solid
              : o.surface == "two-sided" ? SurfaceRule::TwoSided
                                         : SurfaceRule::Auto;
  checkBuildOptions(b);
  return b;
}

}  // namespace cr::cmd
