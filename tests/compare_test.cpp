// SPDX-License-Identifier: MIT
// The comparison metrics (src/cuberelief/eval/compare.h) and the gate's rule
// (src/cuberelief/eval/gate.h) on hand-made passes, where every count and error is known in
// advance.
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cuberelief/eval/compare.h>
#include <cuberelief/eval/gate.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/util/error.h>

namespace cr {
namespace {

Ray liveRay() {
  Ray r;
  r.d = glm::vec3(0.0f, 0.0f, -1.0f);
  r.tmax = 100.0f;
  return r;
}

Hit hitAt(glm::vec3 p, glm::vec3 n, float t) {
  Hit h;
  h.hit = true;
  h.p = p;
  h.n = n;
  h.t = t;
  return h;
}

// Six slots: no ray in either; both miss; relief only; reference only; two both-hit slots with
// known offsets (0.01 and 0.03 along x, diagonal 2) and normals 0 and 90 degrees apart.
struct Fixture {
  RayPass ref, rel;
  Fixture() {
    ref.rays.assign(6, liveRay());
    rel.rays = ref.rays;
    ref.rays[0] = rel.rays[0] = Ray{};  // inactive (tmax = tmin = 0)
    ref.hits.assign(6, Hit{});
    rel.hits.assign(6, Hit{});
    rel.hits[2] = hitAt({0, 0, 0}, {0, 0, 1}, 1.0f);
    ref.hits[3] = hitAt({0, 0, 0}, {0, 0, 1}, 1.0f);
    ref.hits[4] = hitAt({0, 0, 0}, {0, 0, 1}, 1.0f);
    rel.hits[4] = hitAt({0.01f, 0, 0}, {0, 0, 1}, 1.0f);
    ref.hits[5] = hitAt({0, 0, 0}, {0, 0, 1}, 1.0f);
    rel.hits[5] = hitAt({0.03f, 0, 0}, {1, 0, 0}, 1.05f);
    for (auto* p : {&ref, &rel}) {
      p->active = 5;
      for (size_t i = 0; i < 6; ++i) p->hits[i].samples = p == &rel ? float(i) : 0.0f;
    }
    ref.seconds = 0.5;
    rel.seconds = 2.0;
  }
};

TEST(Compare, CountsEveryOutcomeAndMeasuresErrorsAsFractionsOfTheDiagonal) {
  Fixture f;
  std::vector<SlotOutcome> outcome;
  std::vector<float> error;
  const KindComparison c = compareKind(f.ref, f.rel, 2.0, &outcome, &error);
  EXPECT_EQ(c.rays(), 5u);  // the slot with no ray in either backend is not counted
  EXPECT_EQ(c.both_miss, 1u);
  EXPECT_EQ(c.relief_only, 1u);
  EXPECT_EQ(c.reference_only, 1u);
  EXPECT_EQ(c.both_hit, 2u);
  EXPECT_DOUBLE_EQ(c.hitAgreement(), 3.0 / 5.0);
  ASSERT_EQ(c.position_error.size(), 2u);
  EXPECT_NEAR(c.position_error[0], 0.005f, 1e-7f);
  EXPECT_NEAR(c.position_error[1], 0.015f, 1e-7f);
  EXPECT_NEAR(c.t_error[1], 0.025f, 1e-6f);
  EXPECT_NEAR(c.normal_error_deg[0], 0.0f, 1e-3f);
  EXPECT_NEAR(c.normal_error_deg[1], 90.0f, 1e-3f);
  EXPECT_EQ(outcome[0], SlotOutcome::NoRay);
  EXPECT_EQ(outcome[1], SlotOutcome::BothMiss);
  EXPECT_EQ(outcome[2], SlotOutcome::ReliefOnly);
  EXPECT_EQ(outcome[3], SlotOutcome::ReferenceOnly);
  EXPECT_EQ(outcome[4], SlotOutcome::BothHit);
  EXPECT_TRUE(std::isnan(error[3]));
  EXPECT_NEAR(error[5], 0.015f, 1e-7f);
}

TEST(Compare, ReportBlockHasTheDocumentedKeysAndRates) {
  Fixture f;
  KindComparison c = compareKind(f.ref, f.rel, 2.0);
  const nlohmann::json j = c.toJson();
  for (const char* key :
       {"rays", "both_hit", "both_miss", "relief_only", "reference_only", "hit_agreement",
        "position_error", "t_error", "normal_error_deg", "relief_rays_per_second",
        "reference_rays_per_second", "samples_per_ray", "position_error_cdf"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_DOUBLE_EQ(j["reference_rays_per_second"].get<double>(), 5 / 0.5);
  EXPECT_DOUBLE_EQ(j["relief_rays_per_second"].get<double>(), 5 / 2.0);
  EXPECT_NEAR(j["position_error"]["max"].get<double>(), 0.015, 1e-7);
  // Samples of the five live relief rays: 1..5.
  EXPECT_DOUBLE_EQ(j["samples_per_ray"]["mean"].get<double>(), 3.0);
  EXPECT_EQ(j["position_error_cdf"]["values"].size(), size_t(Distribution::kCdfPoints));
}

TEST(Compare, PooledComparisonsAddUp) {
  Fixture f;
  KindComparison a = compareKind(f.ref, f.rel, 2.0);
  const KindComparison b = compareKind(f.ref, f.rel, 2.0);
  a.merge(b);
  EXPECT_EQ(a.rays(), 10u);
  EXPECT_EQ(a.position_error.size(), 4u);
  EXPECT_DOUBLE_EQ(a.relief_seconds, 4.0);
}

TEST(Compare, NearestRankPercentiles) {
  std::vector<float> v;
  for (int i = 100; i >= 1; --i) v.push_back(float(i));
  const Distribution d = summarize(v, true);
  EXPECT_EQ(d.p50, 50.0);
  EXPECT_EQ(d.p90, 90.0);
  EXPECT_EQ(d.p99, 99.0);
  EXPECT_EQ(d.max, 100.0);
  EXPECT_DOUBLE_EQ(d.mean, 50.5);
  EXPECT_EQ(d.cdf.front(), 1.0);
  EXPECT_EQ(d.cdf.back(), 100.0);
  std::vector<float> none;
  EXPECT_EQ(summarize(none).count, 0u);
}

TEST(Compare, EmptyDistributionsAreNullInTheReport) {
  RayPass a, b;
  a.rays.assign(2, liveRay());
  b.rays = a.rays;
  a.hits.assign(2, Hit{});
  b.hits.assign(2, Hit{});
  KindComparison c = compareKind(a, b, 1.0);
  const nlohmann::json j = c.toJson();
  EXPECT_EQ(j["hit_agreement"].get<double>(), 1.0);
  EXPECT_TRUE(j["position_error"]["p99"].is_null());
  EXPECT_TRUE(j["position_error_cdf"].is_null());
}

TEST(Compare, HeatmapScaleIsFixedAndOutcomesHaveTheirOwnColours) {
  const auto& stops = HeatmapColors::stops();
  EXPECT_EQ(heatmapColor(kHeatmapMin), stops.front());
  EXPECT_EQ(heatmapColor(kHeatmapMin / 10), stops.front());  // clamped below
  EXPECT_EQ(heatmapColor(kHeatmapMax), stops.back());
  EXPECT_EQ(heatmapColor(1.0), stops.back());  // clamped above
  // Brightness grows with the error, so the scale reads in grey too.
  double prev = -1.0;
  for (double e = kHeatmapMin; e <= kHeatmapMax * 1.0001; e *= 3.0) {
    const auto c = heatmapColor(e);
    const double y = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    EXPECT_GT(y, prev) << e;
    prev = y;
  }
  const std::vector<SlotOutcome> o = {SlotOutcome::NoRay, SlotOutcome::BothMiss,
                                      SlotOutcome::ReliefOnly, SlotOutcome::ReferenceOnly};
  const std::vector<float> e(4, std::numeric_limits<float>::quiet_NaN());
  const Rgb8Image img = errorHeatmap(o, e, 4, 1);
  auto px = [&](int i) {
    return std::array<uint8_t, 3>{img.rgb[size_t(i) * 3], img.rgb[size_t(i) * 3 + 1],
                                  img.rgb[size_t(i) * 3 + 2]};
  };
  EXPECT_EQ(px(0), HeatmapColors::kNoRay);
  EXPECT_EQ(px(1), HeatmapColors::kBothMiss);
  EXPECT_EQ(px(2), HeatmapColors::kReliefOnly);
  EXPECT_EQ(px(3), HeatmapColors::kReferenceOnly);
  EXPECT_THROW(errorHeatmap(o, e, 5, 1), Error);
}

TEST(Compare, PsnrAndSideBySide) {
  Rgb8Image a{2, 1, {0, 0, 0, 10, 10, 10}};
  Rgb8Image b = a;
  EXPECT_TRUE(std::isinf(psnr(a, b)));
  b.rgb[0] = 255;  // squared error 255^2 over 6 channels
  EXPECT_NEAR(psnr(a, b), 10.0 * std::log10(6.0), 1e-9);
  const Rgb8Image s = sideBySide({&a, &b});
  EXPECT_EQ(s.width, 4);
  EXPECT_EQ(s.height, 1);
  EXPECT_EQ(s.rgb[6], 255);  // b's first pixel starts after a's two
  Rgb8Image tall{1, 2, std::vector<uint8_t>(6)};
  EXPECT_THROW(sideBySide({&a, &tall}), Error);
}

nlohmann::json summaryBlock(double agreement, nlohmann::json p99, double rays = 100) {
  return {{"rays", rays},
          {"hit_agreement", agreement},
          {"position_error", {{"p99", p99}}},
          {"normal_error_deg", {{"p90", 2.0}}},
          {"samples_per_ray", {{"mean", 9.0}}}};
}

TEST(Gate, PassesAndFailsEachMetricAgainstItsThreshold) {
  const nlohmann::json summary = {{"primary", summaryBlock(0.999, 0.004)},
                                  {"reflected_same_rays", summaryBlock(0.95, 0.2)}};
  const nlohmann::json thresholds = {{"primary",
                                      {{"min_hit_agreement", 0.995},
                                       {"max_position_p99", 0.005},
                                       {"max_normal_p90_deg", 5},
                                       {"max_samples_per_ray", 8}}},
                                     {"reflected_same_rays", {{"min_hit_agreement", 0.99}}}};
  const std::vector<GateCheck> checks = evaluateGate(thresholds, summary, "m", "gate.json");
  ASSERT_EQ(checks.size(), 5u);
  std::map<std::string, bool> pass;
  for (const GateCheck& c : checks) pass[c.kind + "." + c.metric] = c.pass;
  EXPECT_TRUE(pass["primary.min_hit_agreement"]);
  EXPECT_TRUE(pass["primary.max_position_p99"]);
  EXPECT_TRUE(pass["primary.max_normal_p90_deg"]);
  EXPECT_FALSE(pass["primary.max_samples_per_ray"]);  // 9 > 8
  EXPECT_FALSE(pass["reflected_same_rays.min_hit_agreement"]);
  for (const GateCheck& c : checks) {
    if (!c.pass) {
      EXPECT_NE(c.describe().find("FAIL"), std::string::npos) << c.describe();
    }
  }
}

// The model's bytes (report.json model.model_bytes.total) against max_bytes_total, under the
// kind "model"; a ray kind's metric there, or the bytes metric under a ray kind, is unknown.
TEST(Gate, TheModelsBytesPassOrFailTheirThreshold) {
  const nlohmann::json thresholds = {{"model", {{"max_bytes_total", 1000}}}};
  const auto model = [](const nlohmann::json& total) {
    return nlohmann::json{{"model", {{"model_bytes", {{"total", total}}}}}};
  };
  const std::vector<GateCheck> ok = evaluateGate(thresholds, model(1000), "m", "g");
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_TRUE(ok[0].pass);
  EXPECT_EQ(ok[0].kind, "model");
  EXPECT_FALSE(evaluateGate(thresholds, model(1001), "m", "g")[0].pass);
  EXPECT_NE(evaluateGate(thresholds, model(1001), "m", "g")[0].describe().find("FAIL"),
            std::string::npos);
  // A report without the figure, or without a model block, is not measured: it fails.
  EXPECT_FALSE(evaluateGate(thresholds, model(nullptr), "m", "g")[0].pass);
  EXPECT_FALSE(evaluateGate(thresholds, nlohmann::json::object(), "m", "g")[0].pass);
  EXPECT_THROW(evaluateGate({{"model", {{"max_position_p99", 0.1}}}}, model(1), "m", "g"), Error);
  EXPECT_THROW(evaluateGate({{"primary", {{"max_bytes_total", 1}}}}, model(1), "m", "g"), Error);
}

TEST(Gate, AMissingMeasurementFailsOnlyWhereThereWereRays) {
  const nlohmann::json thresholds = {{"primary", {{"max_position_p99", 0.005}}}};
  EXPECT_FALSE(
      evaluateGate(thresholds, {{"primary", summaryBlock(1.0, nullptr)}}, "m", "g")[0].pass);
  EXPECT_TRUE(
      evaluateGate(thresholds, {{"primary", summaryBlock(1.0, nullptr, 0)}}, "m", "g")[0].pass);
}

TEST(Gate, AKindMissingFromTheSummaryFailsEveryThreshold) {
  const nlohmann::json thresholds = {
      {"refracted_same_rays", {{"max_position_p99", 0.005}, {"min_hit_agreement", 0.99}}}};
  const std::vector<GateCheck> checks =
      evaluateGate(thresholds, {{"primary", summaryBlock(1.0, 0.0)}}, "m", "g");
  ASSERT_EQ(checks.size(), 2u);
  for (const GateCheck& c : checks) EXPECT_FALSE(c.pass) << c.describe();
}

TEST(Gate, UnknownKindsMetricsAndValuesAreBadInput) {
  const nlohmann::json summary = {{"primary", summaryBlock(1.0, 0.0)}};
  auto code = [&](const nlohmann::json& t) {
    try {
      evaluateGate(t, summary, "m", "gate.json");
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("gate.json"), std::string::npos) << e.what();
      return e.code();
    }
    return ExitCode::Ok;
  };
  EXPECT_EQ(code({{"primry", {{"min_hit_agreement", 0.9}}}}), ExitCode::BadInput);
  EXPECT_EQ(code({{"primary", {{"min_agreement", 0.9}}}}), ExitCode::BadInput);
  EXPECT_EQ(code({{"primary", {{"min_hit_agreement", "high"}}}}), ExitCode::BadInput);
  EXPECT_EQ(code(nlohmann::json::array()), ExitCode::BadInput);
}

TEST(GateFile, ReadsEveryFieldWithTheFileWideDefaults) {
  const std::vector<GateModel> models = parseGateFile(R"({
    "views": "0,3", "size": "64x32", "ior": 1.33,
    "models": [
      {"name": "a", "mesh": "m/a.off", "thresholds": {"primary": {"min_hit_agreement": 0.99}}},
      {"name": "b", "mesh": "/abs/b.ply", "grid": "4", "tex": 32, "views": "all", "size": "16x16",
       "ior": 2, "thresholds": {}}]})",
                                                      "/gates/g.json");
  ASSERT_EQ(models.size(), 2u);
  EXPECT_EQ(models[0].name, "a");
  EXPECT_EQ(models[0].mesh, "/gates/m/a.off") << "relative to the gate file's folder";
  EXPECT_EQ(models[0].grid, "auto");
  EXPECT_EQ(models[0].texture_size, 64);
  EXPECT_EQ(models[0].views, (std::vector<int>{0, 3}));
  EXPECT_EQ(models[0].width, 64);
  EXPECT_EQ(models[0].height, 32);
  EXPECT_FLOAT_EQ(models[0].ior, 1.33f);
  EXPECT_EQ(models[1].mesh, "/abs/b.ply");
  EXPECT_EQ(models[1].grid, "4");
  EXPECT_EQ(models[1].texture_size, 32);
  EXPECT_EQ(models[1].views.size(), size_t(kStandardViewCount));
  EXPECT_EQ(models[1].width, 16);
  EXPECT_FLOAT_EQ(models[1].ior, 2.0f);
}

// Every field of every model is checked before any model runs; the message names the model.
TEST(GateFile, RefusesABadFieldInAnyModelNamingIt) {
  const std::string ok = R"({"name": "a", "mesh": "a.off", "thresholds": {}})";
  auto message = [&](const std::string& second) {
    try {
      parseGateFile("{\"models\": [" + ok + ", " + second + "]}", "g.json");
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::BadInput) << e.what();
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  const std::string base = R"("name": "b", "mesh": "b.off")";
  for (const std::string& bad :
       {"{" + base + "}",                                                  // no thresholds
        "{" + base + R"(, "thresholds": {"primry": {}}})",                 // unknown kind
        "{" + base + R"(, "thresholds": {"primary": {"max_p99": 1}}})",    // unknown metric
        "{" + base + R"(, "grid": 0, "thresholds": {}})",                  // grid out of range
        "{" + base + R"(, "grid": "8x", "thresholds": {}})",               // grid not a number
        "{" + base + R"(, "tex": 4, "thresholds": {}})",                   // tex out of range
        "{" + base + R"(, "views": "0-99", "thresholds": {}})",            // views out of range
        "{" + base + R"(, "size": "0x5", "thresholds": {}})",              // size out of range
        "{" + base + R"(, "ior": "glass", "thresholds": {}})",             // ior not a number
        std::string(R"({"name": 3, "mesh": "b.off", "thresholds": {}})"),  // name not a string
        std::string(R"("b")")}) {                                          // not an object
    const std::string m = message(bad);
    EXPECT_NE(m.find("g.json: models[1]"), std::string::npos) << bad << " -> " << m;
  }
  EXPECT_EQ(message("{" + base + ", \"thresholds\": {}}"), "(accepted)")
      << "the same model, well formed";
  for (const char* bad :
       {"", "[]", "{}", R"({"models": []})", R"({"models": 3})", "{\"models\": [{"}) {
    try {
      parseGateFile(bad, "g.json");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::BadInput);
      EXPECT_NE(std::string(e.what()).find("g.json"), std::string::npos) << e.what();
    }
  }
}

TEST(GateFile, TheProjectsGateParses) {
  const std::vector<GateModel> models =
      readGateFile(std::string(CUBERELIEF_SOURCE_DIR) + "/results/gate.json");
  EXPECT_GE(models.size(), 3u);
  for (const GateModel& m : models) EXPECT_FALSE(m.thresholds.empty()) << m.name;
}

}  // namespace
}  // namespace cr
