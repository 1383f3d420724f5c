// SPDX-License-Identifier: MIT
// cuberelief extract: the triangle mesh a representation's maps describe (reconstruct.h), at a
// level of detail (distance_lod.h), written with OpenMesh; --measure compares it with the
// original mesh both ways (point_distance.h), --json writes those figures.
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include <cuberelief/lod/reconstruct.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/reference/point_distance.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/stopwatch.h>
#include "cli_util.h"
#include "commands.h"
#include "comparison.h"

namespace cr::cmd {

namespace {

struct ExtractArgs {
  std::string model;
  std::string out;
  int lod = 0;
  std::string measure;  // the original mesh
  std::string json;
  size_t samples = kDefaultDistanceSamples;
  bool all_levels = false;
  ReconstructOptions options;
  bool no_border_groups = false;
};

void printDistance(const char* what, const DistanceStats& s) {
  std::printf("  %-40s mean %.3e  p99 %.3e  max %.3e  (%zu points)\n", what, s.mean, s.p99, s.max,
              s.points);
}

void runExtract(const ExtractArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!a.out.empty() && !hasMeshExtension(a.out))
    throw Error(ExitCode::Usage, "-o " + a.out + ": expected a .ply, .obj or .off file");
  if (!a.json.empty() && a.measure.empty())
    throw Error(ExitCode::Usage,
                "--json needs --measure (the figures it writes are the distances)");
  if (a.out.empty() && a.measure.empty())
    throw Error(ExitCode::Usage, "nothing to do: give -o MESH, --measure MESH, or both");
  const Representation rep = loadRepresentation(a.model);
  const int levels = maxDistanceLevels(rep);
  checkDistanceLevel(rep, a.lod, a.model);
  std::unique_ptr<Comparison> original;
  if (!a.measure.empty()) {
    original = std::make_unique<Comparison>(a.measure, GlOptions{}, false);
    original->checkModelSource(rep, a.model);
  }
  EmbreeDevice ownDevice;
  EmbreeDevice& device = original ? original->device() : ownDevice;
  if (a.all_levels) {
    if (!original) throw Error(ExitCode::Usage, "--all-levels needs --measure");
    std::fprintf(stderr, "measuring %d levels of %s against %s\n", levels, a.model.c_str(),
                 a.measure.c_str());
    const nlohmann::json j =
        reconstructionJson(device, rep, original->mesh(), a.samples, kDefaultDistanceSeed, true);
    if (!a.json.empty())
      writeJsonFile(a.json, j);
    else
      std::printf("%s\n", j.dump(2).c_str());
    if (a.out.empty()) return;
  }
  std::fprintf(stderr, "reconstructing %s at level %d of %d\n", a.model.c_str(), a.lod, levels);
  ReconstructOptions options = a.options;
  options.border_groups = !a.no_border_groups;
  const ReconstructedMesh rec = reconstructMesh(rep, a.lod, options);
  const CrackStats cracks = measureCracks(device, rec);
  if (!a.out.empty()) saveMesh(rec.mesh, a.out);
  std::printf("%s: level %d (%d x %d texels per face)\n", a.model.c_str(), rec.level, rec.size,
              rec.size);
  std::printf(
      "  vertices %zu, faces %zu (%llu quads, %llu corner triangles; %llu groups cut at a jump, "
      "%llu isolated texels left out; %llu fold quads stitched)\n",
      rec.mesh.positions.size(), rec.mesh.triangles.size(),
      static_cast<unsigned long long>(rec.quads),
      static_cast<unsigned long long>(rec.corner_triangles),
      static_cast<unsigned long long>(rec.jump_groups),
      static_cast<unsigned long long>(rec.isolated_texels),
      static_cast<unsigned long long>(rec.fold_quads));
  std::printf(
      "  cracks %llu of %llu boundary edges farther than one texel (%.3g) from another patch; "
      "largest %.2f texels, p99 %.2f\n",
      static_cast<unsigned long long>(cracks.cracks),
      static_cast<unsigned long long>(cracks.boundary_edges), rec.texel_world, cracks.max_texels,
      cracks.p99_texels);
  std::optional<SurfaceDistance> distance;
  if (original) {
    const PointDistance bvh(device, original->mesh().positions, original->mesh().triangles);
    distance = measureSurfaceDistance(device, original->mesh(), bvh, rec.mesh, a.samples);
    std::printf("  distance as a fraction of the bounding-box diagonal (%g):\n",
                original->diagonal());
    printDistance("reconstruction vertices -> original", distance->to_original);
    printDistance("reconstruction surface samples -> original", distance->surface_to_original);
    printDistance("original samples -> reconstruction", distance->from_original);
    if (!a.json.empty() && !a.all_levels) {
      nlohmann::json j = reconstructionLevelJson(rec, cracks, distance);
      j["model"] = a.model;
      j["mesh"] = a.measure;
      j["bbox_diagonal"] = original->diagonal();
      writeJsonFile(a.json, j);
    }
  }
  if (!a.out.empty()) std::printf("  wrote %s\n", a.out.c_str());
  std::printf("  time %.3f s (reconstruction %.3f s)\n", secondsSince(t0), rec.seconds);
}

void describeExtract(CLI::App& sub, ExtractArgs& args) {
  sub.description(
      "Reconstruct the triangle mesh of a .ccr representation's maps (one vertex per stored "
      "crossing, two triangles per 2x2 texels), at a level of detail; optionally measure it "
      "against the original");
  addModelFile(sub, args.model);
  sub.add_option("-o,--output", args.out,
                 "Mesh to write (.ply, .obj or .off; vertex normals and colors)");
  sub.add_option("--lod", args.lod,
                 "Level of detail: 0 = the maps as stored, L = maps of T >> L texels (down to 2)")
      ->capture_default_str();
  sub.add_option(
      "--measure", args.measure,
      "The original mesh (the one the model was built from): print the distances between "
      "it and the reconstruction, both ways, as fractions of its bounding-box diagonal");
  sub.add_option("--json", args.json, "With --measure: write the figures as JSON to this file");
  sub.add_option("--samples", args.samples, "Points sampled on the original for --measure")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub.add_flag(
      "--all-levels", args.all_levels,
      "With --measure: measure every level (the accuracy report's table) instead of --lod alone");
  sub.add_flag(
      "--stitch-folds", args.options.stitch_folds,
      "Stitch the folds between crossing layers (closes some cracks, bridges some wrong places: "
      "results/reconstruction/README.md)");
  sub.add_flag(
      "--no-border-groups", args.no_border_groups,
      "Stop each patch at its last texel centers, half a texel inside its face, instead of "
      "going on to the face's border to meet the next patch (as render --mode mesh draws); for the "
      "--lod mesh, not for --all-levels' table");
}

}  // namespace

constinit const Command kExtract{"extract", defineCommand<runExtract, describeExtract>};

}  // namespace cr::cmd
