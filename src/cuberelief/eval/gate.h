// SPDX-License-Identifier: MIT
// The regression gate's rule: thresholds per ray kind (results/gate.json) against the summary
// blocks of a comparison (compare.h, README "report.json"). Kept apart from the command so the
// rule is tested without rendering anything.
//
// Thresholds per kind, all optional:
//   min_hit_agreement       summary[kind].hit_agreement        >=
//   max_position_p99        summary[kind].position_error.p99   <=  (fraction of the diagonal)
//   max_normal_p90_deg      summary[kind].normal_error_deg.p90 <=
//   max_samples_per_ray     summary[kind].samples_per_ray.mean <=
// and for the model itself, under the kind "model" (kGateModelKind):
//   max_bytes_total         model.model_bytes.total             <=  (model_bytes.h)
// A metric that is null (no rays hit in both backends, say) fails a max_ threshold only if the
// kind had rays: nothing to measure is not a regression, nothing measured where rays exist is.
// A kind missing from the summary fails every threshold it has.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace cr {

struct GateCheck {
  std::string model;
  std::string kind;
  std::string metric;  // the threshold's name, e.g. "max_position_p99"
  double value = 0.0;  // NaN when the metric was null
  double threshold = 0.0;
  bool pass = false;
  std::string describe() const;  // "bunny00 primary max_position_p99: 0.0061 > 0.005 FAIL"
};

inline constexpr const char* kGateModelKind = "model";

// Checks every threshold of `thresholds` ({kind: {metric: value}}) against `summary`, the
// report's summary blocks with its model block added under kGateModelKind. Throws
// cr::Error(BadInput) naming `where` for an unknown kind or metric, or a non-numeric threshold.
std::vector<GateCheck> evaluateGate(const nlohmann::json& thresholds, const nlohmann::json& summary,
                                    const std::string& model, const std::string& where);

// One model of a gate file (results/gate.json): the mesh, how to build and compare it, and its
// thresholds. "views", "size" and "ior" may also stand at the top level, for every model.
struct GateModel {
  std::string name;
  std::string mesh;           // relative paths are taken from the gate file's folder
  std::string grid = "auto";  // "auto" or N
  int texture_size = 64;
  std::vector<int> views;
  int width = 128;
  int height = 128;
  float ior = 1.5f;
  nlohmann::json thresholds;  // checked: known ray kinds and metrics, numeric limits
  std::string where;          // "gate.json: models[2]", for messages
};

// Every model of a gate file, checked in full before anything runs (so a typo in the last model
// does not surface after the first has run for a minute). Throws cr::Error(BadInput) naming the
// file, the model and the field.
std::vector<GateModel> parseGateFile(std::string_view text, const std::string& path);
// The same from the file; cr::Error(BadInput) where it cannot be read.
std::vector<GateModel> readGateFile(const std::string& path);

}  // namespace cr
