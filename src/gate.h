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
// A metric that is null (no rays hit in both backends, say) fails a max_ threshold only if the
// kind had rays: nothing to measure is not a regression, nothing measured where rays exist is.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace cr {

struct GateCheck {
  std::string model;
  std::string kind;
  std::string metric;     // the threshold's name, e.g. "max_position_p99"
  double value = 0.0;     // NaN when the metric was null
  double threshold = 0.0;
  bool pass = false;
  std::string describe() const;  // "bunny00 primary max_position_p99: 0.0061 > 0.005 FAIL"
};

// Checks every threshold of `thresholds` ({kind: {metric: value}}) against `summary`. Throws
// cr::Error(BadInput) naming `where` for an unknown kind or metric, or a non-numeric threshold.
std::vector<GateCheck> evaluateGate(const nlohmann::json& thresholds, const nlohmann::json& summary,
                                    const std::string& model, const std::string& where);

}  // namespace cr
