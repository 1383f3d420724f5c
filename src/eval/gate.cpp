// SPDX-License-Identifier: MIT
#include <cuberelief/eval/gate.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include <cuberelief/cells/cells.h>
#include <cuberelief/construction/construction.h>
#include <cuberelief/eval/compare.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>

namespace cr {

namespace {

struct MetricRule {
  const char* name;
  const char* block;  // key in the summary block
  const char* field;  // sub-key, or nullptr
  bool at_least;      // true: value >= threshold passes; false: value <= threshold passes
  bool of_model;      // a metric of kGateModelKind's block, not of a ray kind's
};

constexpr MetricRule kRules[] = {
    {"min_hit_agreement", "hit_agreement", nullptr, true, false},
    {"max_position_p99", "position_error", "p99", false, false},
    {"max_normal_p90_deg", "normal_error_deg", "p90", false, false},
    {"max_samples_per_ray", "samples_per_ray", "mean", false, false},
    {"max_bytes_total", "model_bytes", "total", false, true},
};

bool knownKind(const std::string& k) {
  if (k == kGateModelKind) return true;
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
      const bool ofModel = kind == kGateModelKind;
      const MetricRule* rule = nullptr;
      for (const MetricRule& r : kRules)
        if (metric == r.name && r.of_model == ofModel) rule = &r;
      if (!rule)
        throw Error(ExitCode::BadInput,
                    where + ": unknown metric '" + metric + "' for '" + kind + "' (" +
                        (ofModel ? "max_bytes_total"
                                 : "min_hit_agreement, max_position_p99, max_normal_p90_deg, "
                                   "max_samples_per_ray") +
                        ")");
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
        // A kind the report lacks was not measured at all: a failure, not a pass; so is a model
        // block without the figure.
        const bool hadRays = block && block->value("rays", 0) > 0;
        c.pass = block && !hadRays && !rule->at_least && !ofModel;
      } else {
        c.pass = rule->at_least ? c.value >= c.threshold : c.value <= c.threshold;
      }
      out.push_back(c);
    }
  }
  return out;
}

namespace {

Error badGate(const std::string& where, const std::string& what) {
  return Error(ExitCode::BadInput, where + ": " + what);
}

std::string stringField(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw badGate(where, std::string("missing \"") + key + "\"");
  if (!j.at(key).is_string()) throw badGate(where, std::string("\"") + key + "\" must be a string");
  return j.at(key).get<std::string>();
}

// The model's value of key, else the file's, else `fallback`; a present value must be a string.
std::string inherited(const nlohmann::json& model, const nlohmann::json& top, const char* key,
                      const std::string& fallback, const std::string& where) {
  for (const nlohmann::json* j : {&model, &top})
    if (j->contains(key)) {
      if (!j->at(key).is_string())
        throw badGate(where, std::string("\"") + key + "\" must be a string");
      return j->at(key).get<std::string>();
    }
  return fallback;
}

// A command-line style parser's Usage error, restated as the gate file's bad input.
template <typename F>
void asGateInput(const std::string& where, const char* key, F&& parse) {
  try {
    parse();
  } catch (const Error& e) {
    throw badGate(where, std::string("\"") + key + "\": " + e.what());
  }
}

}  // namespace

std::vector<GateModel> parseGateFile(std::string_view text, const std::string& path) {
  nlohmann::json gate;
  try {
    gate = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw badGate(path, std::string("not valid JSON (") + e.what() + ")");
  }
  if (!gate.is_object()) throw badGate(path, "must be a JSON object with a \"models\" array");
  if (!gate.contains("models") || !gate["models"].is_array() || gate["models"].empty())
    throw badGate(path, "needs a non-empty \"models\" array");
  const std::filesystem::path base = std::filesystem::absolute(path).parent_path();
  std::vector<GateModel> models;
  for (size_t m = 0; m < gate["models"].size(); ++m) {
    const nlohmann::json& j = gate["models"][m];
    GateModel g;
    g.where = path + ": models[" + std::to_string(m) + "]";
    if (!j.is_object()) throw badGate(g.where, "must be an object");
    g.name = stringField(j, "name", g.where);
    g.mesh = (base / stringField(j, "mesh", g.where)).string();
    if (j.contains("grid")) {  // "auto", N, or N as a string ("8"), as --grid takes it
      const nlohmann::json& grid = j["grid"];
      if (grid.is_string() && grid.get<std::string>() == "auto") {
        g.grid = "auto";
      } else {
        int64_t n = 0;
        if (grid.is_number_integer()) {
          n = grid.get<int64_t>();
        } else if (grid.is_string()) {
          const std::string t = grid.get<std::string>();
          const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), n);
          if (ec != std::errc() || end != t.data() + t.size()) n = 0;
        }
        if (n < 1 || n > kMaxGridSize)
          throw badGate(g.where, "\"grid\" must be \"auto\" or an integer in [1, " +
                                     std::to_string(kMaxGridSize) + "]");
        g.grid = std::to_string(n);
      }
    }
    if (j.contains("tex")) {
      const nlohmann::json& tex = j["tex"];
      if (!tex.is_number_integer() || tex.get<int64_t>() < kMinTextureSize ||
          tex.get<int64_t>() > kMaxTextureSize)
        throw badGate(g.where, "\"tex\" must be an integer in [" + std::to_string(kMinTextureSize) +
                                   ", " + std::to_string(kMaxTextureSize) + "]");
      g.texture_size = int(tex.get<int64_t>());
    }
    const std::string views = inherited(j, gate, "views", "all", g.where);
    asGateInput(g.where, "views", [&] { g.views = parseViewList(views); });
    const std::string size = inherited(j, gate, "size", "128x128", g.where);
    asGateInput(g.where, "size", [&] { parseImageSize(size, g.width, g.height); });
    for (const nlohmann::json* src : {static_cast<const nlohmann::json*>(&gate), &j})
      if (src->contains("ior")) {
        const nlohmann::json& ior = src->at("ior");
        if (!ior.is_number() || !(ior.get<double>() >= 1.0 && ior.get<double>() <= 4.0))
          throw badGate(g.where, "\"ior\" must be a number in [1, 4]");
        g.ior = ior.get<float>();
      }
    if (!j.contains("thresholds")) throw badGate(g.where, "missing \"thresholds\"");
    g.thresholds = j["thresholds"];
    // Checks every kind, metric and limit: evaluating against an empty summary throws where
    // evaluateGate would on the real one.
    evaluateGate(g.thresholds, nlohmann::json::object(), g.name, g.where);
    models.push_back(std::move(g));
  }
  return models;
}

std::vector<GateModel> readGateFile(const std::string& path) {
  return parseGateFile(readFileBytes(path), path);
}

}  // namespace cr
