// SPDX-License-Identifier: MIT
#include "gate.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

#include "compare.h"
#include "error.h"

namespace cr {

namespace {

struct MetricRule {
  const char* name;
  const char* block;  // key in the summary block
  const char* field;  // sub-key, or nullptr
  bool at_least;      // true: value >= threshold passes; false: value <= threshold passes
};

constexpr MetricRule kRules[] = {
    {"min_hit_agreement", "hit_agreement", nullptr, true},
    {"max_position_p99", "position_error", "p99", false},
    {"max_normal_p90_deg", "normal_error_deg", "p90", false},
    {"max_samples_per_ray", "samples_per_ray", "mean", false},
};

bool knownKind(const std::string& k) {
  for (int i = 0; i < kCompareKindCount; ++i)
    if (k == compareKindName(CompareKind(i))) return true;
  return false;
}

}  // namespace

std::string GateCheck::describe() const {
  bool atLeast = false;
  for (const MetricRule& r : kRules)
    if (metric == r.name) atLeast = r.at_least;
  char buf[256];
  if (std::isnan(value))
    std::snprintf(buf, sizeof buf, "%s %s %s: no value (threshold %.6g) %s", model.c_str(),
                  kind.c_str(), metric.c_str(), threshold, pass ? "ok" : "FAIL");
  else
    std::snprintf(buf, sizeof buf, "%s %s %s: %.6g %s %.6g %s", model.c_str(), kind.c_str(),
                  metric.c_str(), value, pass ? (atLeast ? ">=" : "<=") : (atLeast ? "<" : ">"),
                  threshold, pass ? "ok" : "FAIL");
  return buf;
}

std::vector<GateCheck> evaluateGate(const nlohmann::json& thresholds, const nlohmann::json& summary,
                                    const std::string& model, const std::string& where) {
  if (!thresholds.is_object())
    throw Error(ExitCode::BadInput, where + ": \"thresholds\" must be an object of ray kinds");
  std::vector<GateCheck> out;
  for (const auto& [kind, metrics] : thresholds.items()) {
    if (!knownKind(kind))
      throw Error(ExitCode::BadInput, where + ": unknown ray kind '" + kind + "'");
    if (!metrics.is_object())
      throw Error(ExitCode::BadInput, where + ": thresholds of '" + kind + "' must be an object");
    const nlohmann::json* block = summary.contains(kind) ? &summary.at(kind) : nullptr;
    for (const auto& [metric, limit] : metrics.items()) {
      const MetricRule* rule = nullptr;
      for (const MetricRule& r : kRules)
        if (metric == r.name) rule = &r;
      if (!rule)
        throw Error(ExitCode::BadInput, where + ": unknown metric '" + metric + "' for '" + kind +
                                            "' (min_hit_agreement, max_position_p99, "
                                            "max_normal_p90_deg, max_samples_per_ray)");
      if (!limit.is_number())
        throw Error(ExitCode::BadInput, where + ": " + kind + "." + metric + " must be a number");
      GateCheck c;
      c.model = model;
      c.kind = kind;
      c.metric = metric;
      c.threshold = limit.get<double>();
      c.value = std::numeric_limits<double>::quiet_NaN();
      if (block) {
        const nlohmann::json* v = block->contains(rule->block) ? &block->at(rule->block) : nullptr;
        if (v && rule->field) v = v->contains(rule->field) ? &v->at(rule->field) : nullptr;
        if (v && v->is_number()) c.value = v->get<double>();
      }
      if (std::isnan(c.value)) {
        const bool hadRays = block && block->value("rays", 0) > 0;
        c.pass = !hadRays && !rule->at_least;
      } else {
        c.pass = rule->at_least ? c.value >= c.threshold : c.value <= c.threshold;
      }
      out.push_back(c);
    }
  }
  return out;
}

}  // namespace cr
