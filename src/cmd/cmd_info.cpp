// SPDX-License-Identifier: MIT
// cuberelief info: what a .ccr file holds, in the shape of the paper's Table 1 (faces, N, G cells,
// domain faces, texture size, total size), plus the overlap ratio, the cases histogram, the source
// mesh and the build options; --json for scripts, --cells for the G-cell table.
#include <array>
#include <bit>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/cells.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/format.h>
#include "cli_util.h"
#include "commands.h"

namespace cr::cmd {

namespace {

struct InfoArgs {
  std::string model;
  bool json = false;
  bool cells = false;
};

constexpr double kKilo = 1000.0;  // face counts, as the paper writes them ("16.5K", "1M")
constexpr int kFaceCount = 6;

const char* projectionKindName(int kind) {
  switch (kind) {
    case glsl::kProjectionPerspective: return "perspective";
    case glsl::kProjectionAxial: return "axial";
    case glsl::kProjectionPlanar: return "planar";
    case glsl::kProjectionParallel: return "parallel";
    default: return "unknown";  // unreachable: loading rejects other kinds
  }
}

std::string formatCount(uint64_t n) {
  char text[32];
  if (double(n) < kKilo)
    std::snprintf(text, sizeof text, "%llu", static_cast<unsigned long long>(n));
  else if (double(n) < kKilo * kKilo)
    std::snprintf(text, sizeof text, "%.1fK", double(n) / kKilo);
  else
    std::snprintf(text, sizeof text, "%.1fM", double(n) / (kKilo * kKilo));
  return text;
}

std::array<bool, kFaceCount> faceFlags(uint32_t mask) {
  std::array<bool, kFaceCount> flags{};
  for (int f = 0; f < kFaceCount; ++f) flags[size_t(f)] = ((mask >> f) & 1u) != 0;
  return flags;
}

nlohmann::json vecJson(const glm::vec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

nlohmann::json errorJson(const MeasuredError& e) {
  return {{"rays", e.rays},
          {"hit_rays", e.hit_rays},
          {"relief_only", e.relief_only},
          {"reference_only", e.reference_only},
          {"disagreement", e.disagreement()},
          {"p50", e.p50},
          {"p90", e.p90},
          {"p99", e.p99},
          {"max", e.max}};
}

nlohmann::json trialsJson(const Representation& rep) {
  nlohmann::json out = nlohmann::json::array();
  for (const GridTrialRecord& t : rep.grid_trials) {
    nlohmann::json j = {
        {"n", t.n},
        {"surface", surfaceRuleName(t.surface)},
        {"rules_tried", t.rules_tried},
        {"grey_cells", t.grey_cells},
        {"interior_grey_cells", t.interior_grey_cells},
        {"domain_faces", t.domain_faces},
        {"map_bytes", t.map_bytes},
        {"overlap_ratio", t.overlap_ratio},
        {"truncated_lines", t.truncated_lines},
        {"error", errorJson(t.error)},
        {"score", t.error.score(rep.options.error_p99, rep.options.error_disagreement)}};
    if (t.has_other_rule) j["other_rule_error"] = errorJson(t.other_rule_error);
    out.push_back(std::move(j));
  }
  return out;
}

// An sRGB8 color code (R in the low byte) as "#rrggbb".
std::string colorHex(uint32_t code) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", code & 0xffu, (code >> 8) & 0xffu,
                (code >> 16) & 0xffu);
  return buf;
}

struct Summary {
  uint64_t file_bytes = 0;
  ModelBytes model;               // what a backend holds (default search), the mesh, the file
  uint64_t distance_bytes = 0;    // the paper's "Total size": 2 bytes per distance texel
  uint64_t map_bytes = 0;         // distance, normal and color maps
  uint64_t cell_table_bytes = 0;  // the G-cell table as stored
  uint64_t white_cells = 0;       // neither G nor B: outside the solid
  glm::vec3 bbox_min{0.0f}, bbox_max{0.0f};
  std::array<uint64_t, kBaseCaseCount> cases{};
  std::array<uint64_t, kMaxCrossingLayers + 1> layer_histogram{};  // faces by crossing layers
  uint64_t single_layer_bytes = 0;         // the same faces' maps with one crossing per texel
  std::array<uint64_t, 4> status_rules{};  // texels by the rule that decided their face point
  uint64_t inside_texels = 0;              // texels whose face point is inside the solid
};

Summary summarize(const Representation& rep, const std::string& path) {
  Summary s;
  std::error_code ec;
  s.file_bytes = std::filesystem::file_size(path, ec);
  if (ec) throw Error(ExitCode::BadInput, path + ": cannot read its size (" + ec.message() + ")");
  s.model = modelBytes(rep, kDefaultSubcells, s.file_bytes);
  s.distance_bytes = rep.distanceBytes();
  s.map_bytes = rep.mapBytes();
  s.cell_table_bytes = uint64_t(rep.cells.size()) * kCcrCellRecordBytes;
  const uint64_t n = uint64_t(rep.grid_n);
  s.white_cells = n * n * n - rep.cells.size() - rep.black_cells.size();
  s.bbox_min = rep.grid_lo;
  s.bbox_max = rep.grid_lo + rep.cell_size * float(rep.grid_n);
  for (const GreyCellRecord& c : rep.cells) ++s.cases[c.base_case];
  for (uint32_t l = 0; l < rep.layer_count; ++l) ++s.layer_histogram[rep.crossingLayers(l)];
  s.single_layer_bytes = rep.singleLayerMapBytes();
  for (int r = 0; r < kStatusRuleCount; ++r) s.status_rules[size_t(r)] = rep.stats.status_rules[r];
  for (uint32_t w : rep.status) s.inside_texels += uint64_t(std::popcount(w));
  return s;
}

nlohmann::json infoJson(const Representation& rep, const Summary& s, const std::string& path,
                        bool with_cells) {
  nlohmann::json cases = nlohmann::json::object();
  for (int c = 0; c < kBaseCaseCount; ++c) cases[baseCaseName(BaseCase(c))] = s.cases[size_t(c)];
  // Faces by how many crossing layers they store: {"1": 400, "2": 120, ...}, non-zero entries only.
  nlohmann::json histogram = nlohmann::json::object();
  for (int k = 1; k <= kMaxCrossingLayers; ++k)
    if (s.layer_histogram[size_t(k)]) histogram[std::to_string(k)] = s.layer_histogram[size_t(k)];
  nlohmann::json j = {
      {"file", path},
      {"format_version", kCcrVersion},
      {"faces", rep.stats.source_faces},
      {"vertices", rep.stats.source_vertices},
      {"grid_n", rep.grid_n},
      {"texture_size", rep.texture_size},
      {"g_cells", rep.cells.size()},
      {"b_cells", rep.black_cells.size()},
      {"w_cells", s.white_cells},
      {"domain_faces", rep.layer_count},
      {"bytes", modelBytesJson(s.model)},
      {"distance_bytes", s.distance_bytes},
      {"map_bytes", s.map_bytes},
      {"cell_table_bytes", s.cell_table_bytes},
      {"single_layer_map_bytes", s.single_layer_bytes},
      {"extra_layers", rep.extra_layers},
      {"color_maps", rep.hasColorMaps()},
      {"uniform_color",
       rep.hasColorMaps() ? nlohmann::json(nullptr) : nlohmann::json(colorHex(rep.uniform_color))},
      {"layer_histogram", histogram},
      {"crossings_beyond_layers", rep.stats.crossings_beyond_layers},
      {"orientation_breaks", rep.stats.orientation_breaks},
      {"face_point_status",
       {{"inside_texels", s.inside_texels},
        {"external_face", s.status_rules[size_t(StatusRule::ExternalFace)]},
        {"first_crossing", s.status_rules[size_t(StatusRule::FirstCrossing)]},
        {"beyond_cell", s.status_rules[size_t(StatusRule::BeyondCell)]},
        {"no_surface", s.status_rules[size_t(StatusRule::NoSurface)]}}},
      {"overlap_ratio", rep.stats.overlapRatio()},
      {"crossings", rep.stats.crossings},
      {"hidden_crossings", rep.stats.hidden_crossings},
      {"bbox_min", vecJson(s.bbox_min)},
      {"bbox_max", vecJson(s.bbox_max)},
      {"cell_size", rep.cell_size},
      {"cases", cases},
      {"source",
       {{"name", rep.source_name},
        {"fnv1a64", hex64(rep.source_hash)},
        {"bounds_min", vecJson(rep.source_bounds.lo)},
        {"bounds_max", vecJson(rep.source_bounds.hi)}}},
      {"grid_choice", {{"reason", rep.grid_reason}, {"trials", trialsJson(rep)}}},
      {"surface_choice", {{"rule", surfaceRuleName(rep.surface)}, {"reason", rep.surface_reason}}},
      {"options",
       {{"grid", rep.options.grid},
        {"texture_size", rep.options.texture_size},
        {"max_grid", rep.options.max_grid},
        {"error_budget",
         {{"p99", rep.options.error_p99}, {"disagreement", rep.options.error_disagreement}}},
        {"max_layers", rep.options.max_layers},
        {"cop", rep.options.cop},
        {"surface", surfaceRuleName(rep.surface)}}},
  };
  if (with_cells) {
    Grid grid;
    grid.n = rep.grid_n;
    nlohmann::json cells = nlohmann::json::array();
    for (const GreyCellRecord& c : rep.cells) {
      const glm::ivec3 ijk = grid.coords(c.cell);
      cells.push_back({{"index", c.cell},
                       {"ijk", {ijk.x, ijk.y, ijk.z}},
                       {"case", baseCaseName(BaseCase(c.base_case))},
                       {"rotation", c.rotation},
                       {"external_faces", faceFlags(c.external_faces)},
                       {"domain_faces", faceFlags(c.projection.domainMask)},
                       {"projection",
                        {{"kind", projectionKindName(c.projection.kind)},
                         {"origin", vecJson(c.projection.origin)},
                         {"axis", vecJson(c.projection.axis)}}},
                       {"first_layer", c.first_layer},
                       {"crossings", c.crossings},
                       {"hidden_crossings", c.hidden_crossings},
                       {"overlap_ratio", c.overlapRatio()}});
    }
    j["cells"] = std::move(cells);
  }
  return j;
}

std::string faceList(uint32_t mask) {
  static const char* const kFaceNames[kFaceCount] = {"-x", "+x", "-y", "+y", "-z", "+z"};
  std::string out;
  for (int f = 0; f < kFaceCount; ++f)
    if ((mask >> f) & 1u) out += std::string(out.empty() ? "" : ",") + kFaceNames[f];
  return out.empty() ? "none" : out;
}

void printText(const Representation& rep, const Summary& s, const std::string& path,
               bool with_cells) {
  std::printf("%s: cuberelief representation, format %u, %llu bytes\n", path.c_str(), kCcrVersion,
              static_cast<unsigned long long>(s.file_bytes));
  const std::string texture =
      std::to_string(rep.texture_size) + "x" + std::to_string(rep.texture_size);
  std::printf("  %-8s %-5s %-9s %-8s %-9s %-6s\n", "# faces", "N", "# G", "# domain", "texture",
              "total");
  std::printf("  %-8s %-5s %-9s %-8s %-9s %-6s\n", "", "", "cells", "faces", "size", "size");
  std::printf("  %-8s %-5d %-9zu %-8u %-9s %-6s\n", formatCount(rep.stats.source_faces).c_str(),
              rep.grid_n, rep.cells.size(), rep.layer_count, texture.c_str(),
              formatBytes(s.distance_bytes).c_str());
  std::printf("  (total size as in the paper's Table 1: the distance maps at 2 bytes per texel)\n");
  std::printf("source mesh    %s (FNV-1a 64 %s, %llu faces, %llu vertices)\n",
              rep.source_name.c_str(), hex64(rep.source_hash).c_str(),
              static_cast<unsigned long long>(rep.stats.source_faces),
              static_cast<unsigned long long>(rep.stats.source_vertices));
  std::printf("grid           N = %d, cube (%g, %g, %g) to (%g, %g, %g), cell size %g\n",
              rep.grid_n, s.bbox_min.x, s.bbox_min.y, s.bbox_min.z, s.bbox_max.x, s.bbox_max.y,
              s.bbox_max.z, rep.cell_size);
  std::printf("cells          G %zu, B %zu, W %llu (of N^3 = %llu)\n", rep.cells.size(),
              rep.black_cells.size(), static_cast<unsigned long long>(s.white_cells),
              static_cast<unsigned long long>(uint64_t(rep.grid_n) * rep.grid_n * rep.grid_n));
  std::printf("overlap ratio  %.2f%% (%llu of %llu surface crossings hidden behind the closest)\n",
              100.0 * rep.stats.overlapRatio(),
              static_cast<unsigned long long>(rep.stats.hidden_crossings),
              static_cast<unsigned long long>(rep.stats.crossings));
  std::printf("cases         ");
  for (int c = 0; c < kBaseCaseCount; ++c)
    std::printf(" %s:%llu", baseCaseName(BaseCase(c)),
                static_cast<unsigned long long>(s.cases[size_t(c)]));
  std::printf("\n");
  const std::string colors =
      rep.hasColorMaps()
          ? "color " + formatBytes(double(rep.color.size()) * 4)
          : "no color maps: every crossing " + colorHex(rep.uniform_color) + " (sRGB)";
  std::printf(
      "stored bytes   maps %s (distance %s, normal %s, face point status %s, %s), G-cell table "
      "%s\n",
      formatBytes(s.map_bytes).c_str(), formatBytes(s.distance_bytes).c_str(),
      formatBytes(s.distance_bytes * 2).c_str(), formatBytes(double(rep.status.size()) * 4).c_str(),
      colors.c_str(), formatBytes(s.cell_table_bytes).c_str());
  std::printf("model bytes    %s\n", s.model.describe().c_str());
  std::printf("               (what a backend holds with the default skip search, B = %d)\n",
              kDefaultSubcells);
  std::printf("crossings      up to %d per texel line; faces by layers stored:",
              rep.options.max_layers);
  for (int k = 1; k <= kMaxCrossingLayers; ++k)
    if (s.layer_histogram[size_t(k)])
      std::printf(" %d:%llu", k, static_cast<unsigned long long>(s.layer_histogram[size_t(k)]));
  std::printf(
      "\n               %u extra layers; maps %.2fx the single-layer %s; %llu crossings beyond "
      "the stored ones; %llu lines that do not alternate front/back\n",
      rep.extra_layers,
      s.single_layer_bytes ? double(s.map_bytes) / double(s.single_layer_bytes) : 1.0,
      formatBytes(s.single_layer_bytes).c_str(),
      static_cast<unsigned long long>(rep.stats.crossings_beyond_layers),
      static_cast<unsigned long long>(rep.stats.orientation_breaks));
  std::printf(
      "face points    %llu texels inside the solid; decided by: external face %llu, first "
      "crossing %llu, first surface beyond the cell %llu, no surface %llu\n",
      static_cast<unsigned long long>(s.inside_texels),
      static_cast<unsigned long long>(s.status_rules[0]),
      static_cast<unsigned long long>(s.status_rules[1]),
      static_cast<unsigned long long>(s.status_rules[2]),
      static_cast<unsigned long long>(s.status_rules[3]));
  const std::string grid = rep.options.grid == 0 ? "auto" : std::to_string(rep.options.grid);
  std::printf(
      "options        --grid %s --tex %d --max-grid %d --error-budget %g,%g --max-layers %d "
      "--cop %s --surface %s\n",
      grid.c_str(), rep.options.texture_size, rep.options.max_grid, double(rep.options.error_p99),
      double(rep.options.error_disagreement), rep.options.max_layers, rep.options.cop.c_str(),
      surfaceRuleName(rep.surface));
  std::printf("grid choice    %s\n", rep.grid_reason.c_str());
  for (const GridTrialRecord& t : rep.grid_trials)
    std::printf(
        "               N = %-4d %-9s %7u G cells  %s%s\n", t.n, surfaceRuleName(t.surface),
        t.grey_cells, t.error.describe().c_str(),
        t.has_other_rule ? ("; the other rule " + t.other_rule_error.describe()).c_str() : "");
  std::printf("surface        %s: %s\n", surfaceRuleName(rep.surface), rep.surface_reason.c_str());
  std::printf(
      "build timings  not stored (they vary between runs; the file is byte-identical for the same "
      "input)\n");
  if (!with_cells) return;
  Grid g;
  g.n = rep.grid_n;
  std::printf("\n%8s %-14s %-4s %-3s %-11s %-18s %-18s %-6s %s\n", "cell", "ijk", "case", "rot",
              "projection", "external faces", "domain faces", "layer",
              "overlap (hidden / crossings)");
  for (const GreyCellRecord& c : rep.cells) {
    const glm::ivec3 ijk = g.coords(c.cell);
    const std::string at = "(" + std::to_string(ijk.x) + "," + std::to_string(ijk.y) + "," +
                           std::to_string(ijk.z) + ")";
    std::printf("%8u %-14s %-4s %-3u %-11s %-18s %-18s %-6u %.2f%% (%u / %u)\n", c.cell, at.c_str(),
                baseCaseName(BaseCase(c.base_case)), unsigned(c.rotation),
                projectionKindName(c.projection.kind), faceList(c.external_faces).c_str(),
                faceList(c.projection.domainMask).c_str(), c.first_layer, 100.0 * c.overlapRatio(),
                c.hidden_crossings, c.crossings);
  }
}

void runInfo(const InfoArgs& a) {
  const Representation rep = loadRepresentation(a.model);
  const Summary s = summarize(rep, a.model);
  if (a.json)
    std::printf("%s\n", infoJson(rep, s, a.model, a.cells).dump(2).c_str());
  else
    printText(rep, s, a.model, a.cells);
}

void describeInfo(CLI::App& sub, InfoArgs& args) {
  sub.description(
      "Summarize a .ccr representation (the paper's Table 1, overlap, cases, source, options)");
  addModelFile(sub, args.model);
  sub.add_flag("--json", args.json, "Print one JSON object instead of text");
  sub.add_flag("--cells", args.cells,
               "Add the G-cell table: ijk, case, external faces, projection, per-cell overlap");
}

}  // namespace

constinit const Command kInfo{"info", defineCommand<runInfo, describeInfo>};

}  // namespace cr::cmd
