// SPDX-License-Identifier: MIT
// Ray-by-ray comparison of two traces of the same rays (or of the same camera): the relief
// backend against the reference. Everything `compare`, `sweep` and `gate` report comes from here.
//
// Conventions:
// - A slot "has a hit" when its ray exists (tmax > tmin) and hit. Slots where neither backend
//   has a ray are not counted; where only one has a ray (end-to-end secondary rays, spawned from
//   each backend's own primary hits), the other counts as a miss.
// - Position and t errors are fractions of the mesh's bounding-box diagonal, so one threshold
//   means the same on every mesh. Normal errors are the angle in degrees between the two shading
//   normals (a flipped normal counts 180).
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include <cuberelief/render/aov.h>
#include <cuberelief/render/integrator.h>

namespace cr {

// The five comparisons of a view, in report order. EndToEnd kinds compare what each backend
// spawns from its own hits; SameRays kinds trace the reference's rays with the relief backend.
// Refracted compares the transmitted leg inside the object (entry point to exit point), where
// the relief search must find the inside-to-outside crossing.
enum class CompareKind { Primary, Reflected, Refracted, ReflectedSameRays, RefractedSameRays };
inline constexpr int kCompareKindCount = 5;
const char* compareKindName(CompareKind k);

// How one slot compares.
enum class SlotOutcome : uint8_t { NoRay, BothMiss, BothHit, ReliefOnly, ReferenceOnly };

// Percentiles of a distribution; empty when there were no samples.
struct Distribution {
  size_t count = 0;
  double p50 = 0, p90 = 0, p99 = 0, max = 0, mean = 0;
  std::vector<double> cdf;  // kCdfPoints values at quantiles 0, 1/(kCdfPoints-1), ..., 1
  static constexpr int kCdfPoints = 101;
};
// Sorts `values` in place and summarises them (nearest-rank percentiles).
Distribution summarize(std::vector<float>& values, bool with_cdf = false);

// Where the disagreements are: each slot with a hit in either backend is put in the class of the
// cell holding its hit point (the reference's, or the relief's where only it hit), e.g. the
// cell's base case; a slot is "bad" when one backend alone hit or the position error is above
// kBadPositionError. The classifier returns a class name; null leaves the slot out.
using CellClassifier = std::function<const char*(const glm::vec3&)>;
inline constexpr double kBadPositionError = 1e-2;  // 1% of the diagonal: another surface
struct ClassCounts {
  size_t hits = 0, bad = 0;
};

// One ray kind's comparison, poolable over views.
struct KindComparison {
  size_t both_hit = 0, both_miss = 0, relief_only = 0, reference_only = 0;
  std::vector<float> position_error;  // per both-hit slot, / bbox diagonal
  std::vector<float> t_error;         // per both-hit slot, / bbox diagonal
  std::vector<float> normal_error_deg;
  std::vector<float> samples;  // relief samples per traced relief ray
  double relief_seconds = 0.0, reference_seconds = 0.0;
  size_t relief_rays = 0, reference_rays = 0;  // rays each backend traced
  std::map<std::string, ClassCounts> by_cell_class;

  size_t rays() const { return both_hit + both_miss + relief_only + reference_only; }
  double hitAgreement() const {
    return rays() ? double(both_hit + both_miss) / double(rays()) : 1.0;
  }
  void merge(const KindComparison& other);
  // The report.json block (keys in README "report.json"); sorts the sample vectors.
  nlohmann::json toJson();
};

// Compares two passes slot by slot. `outcome` and `error` (optional) receive each slot's outcome
// and position error (NaN unless both hit), for the heatmaps.
KindComparison compareKind(const RayPass& reference, const RayPass& relief, double diagonal,
                           std::vector<SlotOutcome>* outcome = nullptr,
                           std::vector<float>* error = nullptr,
                           const CellClassifier* classify = nullptr);

// The heatmap's fixed colour scale: log10 of the position error from kHeatmapMin to kHeatmapMax
// (fractions of the diagonal; below the minimum is the first colour, above the maximum the
// last), through kHeatmapStops; outcomes other than BothHit have their own colours.
inline constexpr double kHeatmapMin = 1e-5;  // well under the 16-bit quantisation of any map
inline constexpr double kHeatmapMax = 1e-1;  // a tenth of the model: a different surface
struct HeatmapColors {
  static const std::vector<std::array<uint8_t, 3>>& stops();
  static constexpr std::array<uint8_t, 3> kBothMiss{235, 235, 235};
  static constexpr std::array<uint8_t, 3> kNoRay{255, 255, 255};
  static constexpr std::array<uint8_t, 3> kReliefOnly{0, 200, 0};
  static constexpr std::array<uint8_t, 3> kReferenceOnly{0, 150, 255};
};
std::array<uint8_t, 3> heatmapColor(double error);
Rgb8Image errorHeatmap(const std::vector<SlotOutcome>& outcome, const std::vector<float>& error,
                       int width, int height);
// The "heatmap" block of report.json: the scale and colours above, so a legend can be drawn.
nlohmann::json heatmapJson();

// Images side by side, left to right; all must have the same height.
Rgb8Image sideBySide(const std::vector<const Rgb8Image*>& images);
// PSNR in dB of b against a over all channels (8-bit); infinity when identical.
double psnr(const Rgb8Image& a, const Rgb8Image& b);

}  // namespace cr
