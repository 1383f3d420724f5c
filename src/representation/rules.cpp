// SPDX-License-Identifier: MIT
#include <cuberelief/representation/rules.h>

#include <bit>
#include <cmath>
#include <vector>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/cells.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>

namespace cr {

namespace {

constexpr int kProjectionKindCount = 4;  // kProjectionPerspective .. kProjectionParallel
constexpr uint32_t kRotationCount = 24;

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

std::string errorProblem(const MeasuredError& e) {
  if (e.hit_rays > e.rays || e.relief_only + e.reference_only > e.hit_rays)
    return "ray counts inconsistent (" + std::to_string(e.rays) + " rays, " +
           std::to_string(e.hit_rays) + " hitting, " + std::to_string(e.relief_only) + " + " +
           std::to_string(e.reference_only) + " disagreeing)";
  for (float v : {e.p50, e.p90, e.p99, e.max})
    if (!std::isfinite(v) || v < 0.0f) return "an error percentile is negative or not finite";
  if (!(e.p50 <= e.p90 && e.p90 <= e.p99 && e.p99 <= e.max))
    return "error percentiles out of order";
  return "";
}

// The grid, the maps' size, the surface rule, the strings and the source bounds.
std::string headerProblem(const Representation& rep) {
  if (rep.grid_n < 1 || rep.grid_n > kMaxGridSize)
    return "grid size N = " + std::to_string(rep.grid_n) + " outside 1.." +
           std::to_string(kMaxGridSize);
  if (rep.texture_size < 1 || uint32_t(rep.texture_size) > kCcrMaxTextureSize)
    return "texture size T = " + std::to_string(rep.texture_size) + " outside 1.." +
           std::to_string(kCcrMaxTextureSize);
  if (!finite(rep.grid_lo) || !std::isfinite(rep.cell_size) || !(rep.cell_size > 0.0f))
    return "grid corner or cell size is not finite and positive";
  if (rep.surface != SurfaceRule::Solid && rep.surface != SurfaceRule::TwoSided)
    return "surface rule " + std::to_string(int(rep.surface)) +
           " is neither solid (1) nor two-sided (2)";
  if (rep.source_name.size() > kCcrMaxStringBytes || rep.options.cop.size() > kCcrMaxStringBytes ||
      rep.grid_reason.size() > kCcrMaxStringBytes || rep.surface_reason.size() > kCcrMaxStringBytes)
    return "source name, cop option or a reason longer than " + std::to_string(kCcrMaxStringBytes) +
           " bytes";
  if (!rep.source_bounds.empty() &&
      (!finite(rep.source_bounds.lo) || !finite(rep.source_bounds.hi) ||
       glm::any(glm::greaterThan(rep.source_bounds.lo, rep.source_bounds.hi))))
    return "source bounds are neither empty nor a finite box";
  return "";
}

std::string trialsProblem(const Representation& rep) {
  if (rep.grid_trials.size() > kCcrMaxTrials)
    return std::to_string(rep.grid_trials.size()) + " grid trials (at most " +
           std::to_string(kCcrMaxTrials) + ")";
  for (size_t i = 0; i < rep.grid_trials.size(); ++i) {
    const GridTrialRecord& t = rep.grid_trials[i];
    const std::string at = "grid trial #" + std::to_string(i) + ": ";
    if (t.n < 1 || t.n > kMaxGridSize)
      return at + "grid size " + std::to_string(t.n) + " out of range";
    if (t.surface != SurfaceRule::Solid && t.surface != SurfaceRule::TwoSided)
      return at + "surface rule " + std::to_string(int(t.surface)) +
             " is neither solid nor two-sided";
    if (t.rules_tried < 1 || t.rules_tried > 2 || t.has_other_rule != (t.rules_tried == 2))
      return at + std::to_string(t.rules_tried) + " rules tried, " +
             (t.has_other_rule ? "with" : "without") + " the other rule's error";
    if (!std::isfinite(t.overlap_ratio) || t.overlap_ratio < 0.0f || t.overlap_ratio > 1.0f)
      return at + "overlap ratio outside [0, 1]";
    std::string e = errorProblem(t.error);
    if (e.empty() && t.has_other_rule) e = errorProblem(t.other_rule_error);
    if (!e.empty()) return at + e;
  }
  return "";
}

// The maps' sizes and each face's crossing layers: 1..kMaxCrossingLayers, the extra ones packed
// in face order.
std::string mapsProblem(const Representation& rep) {
  const uint64_t texels = uint64_t(rep.layer_count) * rep.texelsPerLayer();
  const uint64_t stored = uint64_t(rep.distanceLayerCount()) * rep.texelsPerLayer();
  if (rep.distance.size() != stored || rep.normal.size() != stored)
    return "map sizes (" + std::to_string(rep.distance.size()) + ", " +
           std::to_string(rep.normal.size()) +
           ") differ from (layer_count + extra_layers) * T^2 = " + std::to_string(stored);
  if (rep.status.size() != statusWordCount(texels))
    return std::to_string(rep.status.size()) +
           " face point status words for layer_count * T^2 = " + std::to_string(texels) +
           " texels (" + std::to_string(statusWordCount(texels)) + " words)";
  if (texels % 32 != 0 && rep.status.back() >> (texels % 32) != 0)
    return "face point status bits set past the last texel";
  if (!rep.color.empty() && rep.color.size() != texels)
    return std::to_string(rep.color.size()) +
           " colors for layer_count * T^2 = " + std::to_string(texels) +
           " texels (or none, with a uniform color)";
  if (rep.uniform_color >> 24 != 0) return "the uniform color's high byte is set";
  if (rep.face_layers.size() != rep.layer_count)
    return std::to_string(rep.face_layers.size()) + " face layer words for " +
           std::to_string(rep.layer_count) + " layers";
  uint64_t extra = 0;
  for (uint32_t l = 0; l < rep.layer_count; ++l) {
    const uint32_t k = rep.crossingLayers(l);
    if (k < 1 || k > uint32_t(kMaxCrossingLayers))
      return "layer " + std::to_string(l) + ": " + std::to_string(k) +
             " crossing layers (valid: 1.." + std::to_string(kMaxCrossingLayers) + ")";
    if (rep.extraFirst(l) != extra)
      return "layer " + std::to_string(l) + ": extra layers start at " +
             std::to_string(rep.extraFirst(l)) + ", not " + std::to_string(extra);
    extra += k - 1;
  }
  if (extra != rep.extra_layers)
    return "the faces hold " + std::to_string(extra) + " extra layers, the header says " +
           std::to_string(rep.extra_layers);
  return "";
}

// One G cell's record on its own: faces, case, rotation and projection.
std::string greyCellProblem(const GreyCellRecord& c) {
  if (c.external_faces > kAllFaces)
    return "external face mask " + std::to_string(c.external_faces) +
           " has bits beyond the 6 faces";
  if (c.base_case >= kBaseCaseCount)
    return "base case " + std::to_string(c.base_case) + " out of range (0.." +
           std::to_string(kBaseCaseCount - 1) + ")";
  // The base case is a function of the external faces (paper section 3.2); a mismatch means the
  // record was corrupted or written by a different case table.
  if (classifyFaces(c.external_faces).baseCase != BaseCase(c.base_case))
    return std::string("base case ") + baseCaseName(BaseCase(c.base_case)) +
           " does not match its external faces (case " +
           baseCaseName(classifyFaces(c.external_faces).baseCase) + ")";
  if (c.rotation >= kRotationCount)
    return "rotation " + std::to_string(c.rotation) + " out of range (0..23)";
  if (c.projection.kind < 0 || c.projection.kind >= kProjectionKindCount)
    return "projection kind " + std::to_string(c.projection.kind) + " out of range (0.." +
           std::to_string(kProjectionKindCount - 1) + ")";
  if (c.projection.domainMask == 0 || c.projection.domainMask > kAllFaces)
    return "domain face mask " + std::to_string(c.projection.domainMask) +
           " is not a non-empty set of the 6 faces";
  if (!finite(c.projection.origin) || !finite(c.projection.axis))
    return "projection parameters are NaN or infinite";
  return "";
}

// The G cells: each valid, ascending, and their layers a partition of the maps' layers (each
// belongs to exactly one cell's domain face, so a tile of the maps always knows its cell and
// projection).
std::string greyCellsProblem(const Representation& rep) {
  const uint64_t n = uint64_t(rep.grid_n);
  if (rep.cells.size() > n * n * n) return "more G cells than grid cells";
  if (rep.black_cells.size() > n * n * n - rep.cells.size())
    return "more G and B cells than grid cells";
  if (rep.stats.hidden_crossings > rep.stats.crossings)
    return "more hidden crossings (" + std::to_string(rep.stats.hidden_crossings) +
           ") than crossings (" + std::to_string(rep.stats.crossings) + ")";
  std::vector<bool> layer_used(rep.layer_count, false);
  uint64_t used = 0;
  for (size_t g = 0; g < rep.cells.size(); ++g) {
    const GreyCellRecord& c = rep.cells[g];
    const std::string at = "G cell #" + std::to_string(g) + ": ";
    if (c.cell >= n * n * n)
      return at + "cell index " + std::to_string(c.cell) + " >= N^3 = " + std::to_string(n * n * n);
    if (g > 0 && c.cell <= rep.cells[g - 1].cell)
      return at + "cell indices not increasing (" + std::to_string(c.cell) + " after " +
             std::to_string(rep.cells[g - 1].cell) + ")";
    if (const std::string p = greyCellProblem(c); !p.empty()) return at + p;
    const uint64_t faces = uint64_t(std::popcount(c.projection.domainMask));
    if (uint64_t(c.first_layer) + faces > rep.layer_count)
      return at + "layers " + std::to_string(c.first_layer) + ".." +
             std::to_string(c.first_layer + faces - 1) + " beyond the " +
             std::to_string(rep.layer_count) + " map layers";
    for (uint32_t l = c.first_layer; l < c.first_layer + faces; ++l) {
      if (layer_used[l])
        return at + "layer " + std::to_string(l) + " already belongs to another G cell";
      layer_used[l] = true;
    }
    used += faces;
    // Hidden crossings are the ones behind each line's first: a subset of the crossings.
    if (c.hidden_crossings > c.crossings)
      return at + "more hidden crossings (" + std::to_string(c.hidden_crossings) +
             ") than crossings (" + std::to_string(c.crossings) + ")";
  }
  if (used != rep.layer_count)
    return std::to_string(rep.layer_count - used) + " of the " + std::to_string(rep.layer_count) +
           " map layers belong to no G cell's domain face";
  return "";
}

// B cells: ascending, in the grid, and never G (a merge walk over the two ascending lists).
std::string blackCellsProblem(const Representation& rep) {
  const uint64_t n = uint64_t(rep.grid_n);
  size_t g = 0;
  for (size_t b = 0; b < rep.black_cells.size(); ++b) {
    const uint32_t cell = rep.black_cells[b];
    const std::string at = "B cell #" + std::to_string(b) + ": ";
    if (cell >= n * n * n)
      return at + "cell index " + std::to_string(cell) + " >= N^3 = " + std::to_string(n * n * n);
    if (b > 0 && cell <= rep.black_cells[b - 1])
      return at + "cell indices not increasing (" + std::to_string(cell) + " after " +
             std::to_string(rep.black_cells[b - 1]) + ")";
    while (g < rep.cells.size() && rep.cells[g].cell < cell) ++g;
    if (g < rep.cells.size() && rep.cells[g].cell == cell)
      return at + "cell " + std::to_string(cell) + " is also G cell #" + std::to_string(g);
  }
  return "";
}

}  // namespace

std::string findRepresentationProblem(const Representation& rep) {
  for (auto check :
       {headerProblem, trialsProblem, mapsProblem, greyCellsProblem, blackCellsProblem})
    if (std::string problem = check(rep); !problem.empty()) return problem;
  return "";
}

void checkRepresentation(const Representation& rep, const std::string& who) {
  const std::string problem = findRepresentationProblem(rep);
  if (!problem.empty())
    throw Error(ExitCode::Failure, who + " was given an inconsistent representation: " + problem);
}

}  // namespace cr
