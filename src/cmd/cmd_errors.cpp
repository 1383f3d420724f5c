// SPDX-License-Identifier: MIT
// cuberelief errors: where a representation's stored surface error comes from (paper sections
// 3.3.2 and 3.4; src/cuberelief/eval/stored_error.h): every texel line traced again through the
// mesh between the texel centers and compared with the maps, the samples classed by property, one
// table per property; --json writes every figure.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include <cuberelief/eval/stored_error.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>
#include "cli_util.h"
#include "commands.h"

namespace cr::cmd {

namespace {

struct ErrorsArgs {
  std::string model;
  std::string mesh;
  std::string json;
  int samples = StoredErrorOptions{}.samples_per_texel_side;
  float budget = kDefaultErrorP99;
  float crease = StoredErrorOptions{}.crease_degrees;
  int tile = StoredErrorOptions{}.tile_texels;
  bool any_mesh = false;
};

double share(uint64_t part, uint64_t whole) { return whole ? double(part) / double(whole) : 0.0; }

void printTables(const StoredErrorReport& r) {
  const StoredErrorClass& all = r.all;
  std::printf(
      "  %llu samples (%llu texel lines of %llu domain faces, %d x %d per texel), %llu missing "
      "crossings, %llu crossings past the stored layers (not compared)\n",
      static_cast<unsigned long long>(all.samples), static_cast<unsigned long long>(r.lines),
      static_cast<unsigned long long>(r.faces), r.samples_per_texel_side, r.samples_per_texel_side,
      static_cast<unsigned long long>(all.missing),
      static_cast<unsigned long long>(r.beyond_layers));
  std::printf(
      "  surface error (fraction of the diagonal %.4g): p50 %.2e  p90 %.2e  p99 %.2e  max %.2e; "
      "bad (> %.3g%%): %llu (%.3f%% of the samples)\n",
      r.diagonal, all.err.quantile(0.5), all.err.quantile(0.9), all.err.quantile(0.99), all.err.max,
      100.0 * r.bad_fraction, static_cast<unsigned long long>(all.bad),
      100.0 * share(all.bad, all.samples));
  std::printf(
      "  tiles of %d x %d texels: %llu; holding a bad sample %.2f%%, a jump or crease %.2f%%, "
      "a bad sample but no jump or crease %.2f%%\n",
      r.tile_texels, r.tile_texels, static_cast<unsigned long long>(r.tiles),
      100.0 * share(r.tiles_bad, r.tiles), 100.0 * share(r.tiles_discontinuous, r.tiles),
      100.0 * share(r.tiles_bad_continuous, r.tiles));
  for (const auto& [property, classes] : r.by) {
    std::printf("\n  %-14s %9s %9s %9s %10s %10s %10s\n", property.c_str(), "samples", "bad",
                "missing", "p50", "p99", "max");
    for (const auto& [name, c] : classes)
      std::printf("  %-14s %8.2f%% %8.2f%% %8.2f%% %10.2e %10.2e %10.2e\n", name.c_str(),
                  100.0 * share(c.samples, all.samples), 100.0 * share(c.bad, all.bad),
                  100.0 * share(c.missing, all.missing), c.err.quantile(0.5), c.err.quantile(0.99),
                  c.err.max);
  }
  std::printf(
      "\n  (samples, bad, missing: the class's share of all samples, bad samples and missing "
      "crossings; p50, p99, max: the class's own surface error)\n");
}

void runErrors(const ErrorsArgs& a) {
  const Representation rep = loadRepresentation(a.model);
  const Mesh mesh = loadMesh(a.mesh);
  if (!a.any_mesh && rep.source_hash != fnv1a64File(a.mesh))
    throw Error(ExitCode::BadInput, a.model + ": built from another mesh ('" + rep.source_name +
                                        "'), not from " + a.mesh +
                                        "; give that mesh, or --any-mesh to measure anyway");
  StoredErrorOptions options;
  options.samples_per_texel_side = a.samples;
  options.bad_fraction = a.budget;
  options.crease_degrees = a.crease;
  options.tile_texels = a.tile;
  ProgressBar bar;
  bar.start("measuring");
  options.progress = [&](size_t done, size_t total) { bar.update(done, total); };
  const StoredErrorReport report = measureStoredError(rep, mesh, options);
  bar.finish();
  std::printf("%s against %s: N = %d, T = %d (%.2f s)\n", a.model.c_str(), a.mesh.c_str(),
              report.grid_n, report.map_size, report.seconds);
  printTables(report);
  if (!a.json.empty()) {
    nlohmann::json j = storedErrorJson(report);
    j["model"] = a.model;
    j["mesh"] = a.mesh;
    writeJsonFile(a.json, j);
    std::printf("  wrote %s\n", a.json.c_str());
  }
}

void describeErrors(CLI::App& sub, ErrorsArgs& args) {
  sub.description(
      "Measure where a representation's stored surface error comes from: every domain face's "
      "texel lines are traced again through the mesh at K x K points per texel (between the "
      "texel centers, where the search reads the bilinear patch) and each stored crossing is "
      "compared with the mesh's crossing of the same rank. The surface error (the distance along "
      "the line times |cos| between line and mesh normal, a fraction of the bounding-box "
      "diagonal) is tabled per class of each property: base case, projection, |cos|, distance to "
      "the face's border in texels, bilinear or nearest-texel lookup, crease between the texels' "
      "normals, crossing rank");
  addModelFile(sub, args.model);
  sub.add_option("mesh", args.mesh, "The mesh the model was built from (PLY, OFF, OBJ, STL)")
      ->required();
  sub.add_option("--samples", args.samples,
                 "K: sample points per texel side (K x K per texel; 1 = the texel centers)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  sub.add_option("--budget", args.budget,
                 "A sample is bad past this surface error (fraction of the diagonal; the build's "
                 "default error_p99)")
      ->capture_default_str()
      ->check(CLI::Range(0.0f, 1.0f));
  sub.add_option("--crease", args.crease,
                 "Degrees between two of the four texels' stored normals that make a crease")
      ->capture_default_str()
      ->check(CLI::Range(0.0f, 180.0f));
  sub.add_option("--tile", args.tile,
                 "Texels per side of the tiles counted as holding bad samples or discontinuities")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  sub.add_option("--json", args.json, "Write every figure as JSON to this file");
  sub.add_flag("--any-mesh", args.any_mesh,
               "Measure against a mesh other than the model's source (its errors then say how "
               "far the two surfaces are apart)");
}

}  // namespace

constinit const Command kErrors{"errors", defineCommand<runErrors, describeErrors>};

}  // namespace cr::cmd
