// SPDX-License-Identifier: MIT
#include "build_options.h"

#include <CLI/CLI.hpp>

#include <cuberelief/cells/cells.h>
#include <cuberelief/construction/construction.h>
#include <cuberelief/util/error.h>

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

namespace {
float parseFraction(const std::string& whole, const std::string& s) {
  try {
    size_t used = 0;
    double v = std::stod(s, &used);
    if (used + 1 == s.size() && s.back() == '%') {
      v /= 100.0;
      ++used;
    }
    if (used == s.size() && v > 0.0 && v <= 1.0) return float(v);
  } catch (const std::exception&) {
  }
  throw Error(ExitCode::Usage, "--error-budget '" + whole +
                                   "': each figure must be a fraction in (0, 1] or a percentage "
                                   "(0.05%), as P99[,DISAGREE].");
}
}  // namespace

void parseErrorBudget(const std::string& s, BuildOptions& o) {
  const size_t comma = s.find(',');
  o.error_p99 = parseFraction(s, s.substr(0, comma));
  o.error_disagreement =
      comma == std::string::npos ? o.error_p99 : parseFraction(s, s.substr(comma + 1));
}

void addBuildCliOptions(CLI::App& sub, BuildCliOptions& o) {
  sub.add_option("--grid", o.grid,
                 "Grid size N, or auto: start at 1 and double until the stored surface meets "
                 "--error-budget on probe rays traced through it and through the mesh")
      ->default_val("auto");
  sub.add_option("--tex", o.options.texture_size, "Texels per map side T")
      ->default_val(64)
      ->check(CLI::Range(kMinTextureSize, kMaxTextureSize));
  sub.add_option("--max-grid", o.options.max_grid,
                 "Largest N --grid auto may choose (it tries the powers of two up to it)")
      ->default_val(kDefaultMaxGrid)
      ->check(CLI::Range(1, kMaxGridSize));
  sub.add_option("--max-map-mib", o.max_map_mib,
                 "Largest maps --grid auto builds, in MiB: it stops at the N before one that needs "
                 "more (a fixed --grid is limited only by 4 GiB)")
      ->default_val(kDefaultAutoMaxMapBytes >> 20)
      ->check(CLI::Range(uint64_t(1), kMaxMapBytes >> 20));
  sub.add_option(
         "--error-budget", o.error_budget,
         "What --grid auto stops at, P99[,DISAGREE]: the p99 position error as a fraction "
         "of the bounding-box diagonal, and the fraction of probe rays that hit only one of "
         "the mesh and the stored surface; fractions or percentages, one figure sets both")
      ->default_str("0.05%,0.05%");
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
  if (!o.error_budget.empty()) parseErrorBudget(o.error_budget, b);
  b.auto_max_map_bytes = o.max_map_mib << 20;
  b.surface = o.surface == "solid"       ? SurfaceRule::Solid
              : o.surface == "two-sided" ? SurfaceRule::TwoSided
                                         : SurfaceRule::Auto;
  checkBuildOptions(b);
  return b;
}

}  // namespace cr::cmd
