// SPDX-License-Identifier: MIT
#include <cuberelief/eval/compare.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include <cuberelief/util/error.h>

namespace cr {

const char* compareKindName(CompareKind k) {
  switch (k) {
    case CompareKind::Primary: return "primary";
    case CompareKind::Reflected: return "reflected";
    case CompareKind::Refracted: return "refracted";
    case CompareKind::ReflectedSameRays: return "reflected_same_rays";
    case CompareKind::RefractedSameRays: return "refracted_same_rays";
  }
  return "?";
}

Distribution summarize(std::vector<float>& values, bool with_cdf) {
  Distribution d;
  d.count = values.size();
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  // Nearest rank: the smallest value with at least q of the samples at or below it.
  auto rank = [&](double q) {
    const double r = std::ceil(q * double(values.size()));
    const size_t i = size_t(std::clamp(r, 1.0, double(values.size()))) - 1;
    return double(values[i]);
  };
  d.p50 = rank(0.50);
  d.p90 = rank(0.90);
  d.p99 = rank(0.99);
  d.max = double(values.back());
  double sum = 0.0;
  for (float v : values) sum += double(v);
  d.mean = sum / double(values.size());
  if (with_cdf) {
    d.cdf.resize(Distribution::kCdfPoints);
    for (int i = 0; i < Distribution::kCdfPoints; ++i)
      d.cdf[size_t(i)] =
          i == 0 ? double(values.front()) : rank(double(i) / double(Distribution::kCdfPoints - 1));
  }
  return d;
}

void KindComparison::merge(const KindComparison& o) {
  both_hit += o.both_hit;
  both_miss += o.both_miss;
  relief_only += o.relief_only;
  reference_only += o.reference_only;
  position_error.insert(position_error.end(), o.position_error.begin(), o.position_error.end());
  t_error.insert(t_error.end(), o.t_error.begin(), o.t_error.end());
  normal_error_deg.insert(normal_error_deg.end(), o.normal_error_deg.begin(),
                          o.normal_error_deg.end());
  samples.insert(samples.end(), o.samples.begin(), o.samples.end());
  relief_seconds += o.relief_seconds;
  reference_seconds += o.reference_seconds;
  relief_rays += o.relief_rays;
  reference_rays += o.reference_rays;
  for (const auto& [name, c] : o.by_cell_class) {
    by_cell_class[name].hits += c.hits;
    by_cell_class[name].bad += c.bad;
  }
}

namespace {

nlohmann::json distributionJson(const Distribution& d) {
  if (d.count == 0)
    return {
        {"p50", nullptr}, {"p90", nullptr}, {"p99", nullptr}, {"max", nullptr}, {"mean", nullptr}};
  return {{"p50", d.p50}, {"p90", d.p90}, {"p99", d.p99}, {"max", d.max}, {"mean", d.mean}};
}

nlohmann::json rate(size_t rays, double seconds) {
  if (rays == 0 || seconds <= 0.0) return nullptr;
  return double(rays) / seconds;
}

bool slotHit(const RayPass& p, size_t i) {
  return p.rays[i].tmax > p.rays[i].tmin && p.hits[i].hit;
}

}  // namespace

nlohmann::json KindComparison::toJson() {
  const Distribution pos = summarize(position_error, true);
  const Distribution t = summarize(t_error);
  const Distribution nrm = summarize(normal_error_deg);
  const Distribution spr = summarize(samples);
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& [name, c] : by_cell_class)
    classes[name] = {{"hits", c.hits},
                     {"bad", c.bad},
                     {"bad_fraction", c.hits ? double(c.bad) / double(c.hits) : 0.0}};
  nlohmann::json cdf = nullptr;
  if (pos.count) {
    std::vector<double> q(Distribution::kCdfPoints);
    for (int i = 0; i < Distribution::kCdfPoints; ++i)
      q[size_t(i)] = double(i) / double(Distribution::kCdfPoints - 1);
    cdf = {{"quantiles", q}, {"values", pos.cdf}};
  }
  return {{"rays", rays()},
          {"both_hit", both_hit},
          {"both_miss", both_miss},
          {"relief_only", relief_only},
          {"reference_only", reference_only},
          {"hit_agreement", hitAgreement()},
          {"position_error", distributionJson(pos)},
          {"t_error", distributionJson(t)},
          {"normal_error_deg", distributionJson(nrm)},
          {"relief_rays_per_second", rate(relief_rays, relief_seconds)},
          {"reference_rays_per_second", rate(reference_rays, reference_seconds)},
          {"samples_per_ray", spr.count ? nlohmann::json{{"mean", spr.mean}, {"p99", spr.p99}}
                                        : nlohmann::json{{"mean", nullptr}, {"p99", nullptr}}},
          {"position_error_cdf", cdf},
          {"by_cell_class", classes}};
}

KindComparison compareKind(const RayPass& reference, const RayPass& relief, double diagonal,
                           std::vector<SlotOutcome>* outcome, std::vector<float>* error,
                           const CellClassifier* classify) {
  if (reference.rays.size() != relief.rays.size() ||
      reference.hits.size() != reference.rays.size() || relief.hits.size() != relief.rays.size())
    throw Error(ExitCode::Failure, "compareKind: the two passes have different sizes");
  const size_t n = reference.rays.size();
  if (outcome) outcome->assign(n, SlotOutcome::NoRay);
  if (error) error->assign(n, std::numeric_limits<float>::quiet_NaN());
  const double inv = diagonal > 0.0 ? 1.0 / diagonal : 1.0;

  KindComparison c;
  c.reference_rays = reference.active;
  c.relief_rays = relief.active;
  c.reference_seconds = reference.seconds;
  c.relief_seconds = relief.seconds;
  for (size_t i = 0; i < n; ++i) {
    const bool refRay = reference.rays[i].tmax > reference.rays[i].tmin;
    const bool relRay = relief.rays[i].tmax > relief.rays[i].tmin;
    if (relRay) c.samples.push_back(relief.hits[i].samples);
    if (!refRay && !relRay) continue;
    const bool a = slotHit(reference, i), b = slotHit(relief, i);
    if (classify && (a || b)) {
      if (const char* name = (*classify)(a ? reference.hits[i].p : relief.hits[i].p)) {
        ClassCounts& cc = c.by_cell_class[name];
        ++cc.hits;
        if (a != b ||
            double(glm::length(reference.hits[i].p - relief.hits[i].p)) * inv > kBadPositionError)
          ++cc.bad;
      }
    }
    SlotOutcome o;
    if (a && b) {
      o = SlotOutcome::BothHit;
      ++c.both_hit;
      const Hit& ha = reference.hits[i];
      const Hit& hb = relief.hits[i];
      const float pe = float(double(glm::length(ha.p - hb.p)) * inv);
      c.position_error.push_back(pe);
      c.t_error.push_back(float(std::abs(double(ha.t) - double(hb.t)) * inv));
      const glm::vec3 na = glm::normalize(ha.n), nb = glm::normalize(hb.n);
      const double cosine = std::clamp(double(glm::dot(na, nb)), -1.0, 1.0);
      c.normal_error_deg.push_back(float(std::acos(cosine) * 180.0 / M_PI));
      if (error) (*error)[i] = pe;
    } else if (a) {
      o = SlotOutcome::ReferenceOnly;
      ++c.reference_only;
    } else if (b) {
      o = SlotOutcome::ReliefOnly;
      ++c.relief_only;
    } else {
      o = SlotOutcome::BothMiss;
      ++c.both_miss;
    }
    if (outcome) (*outcome)[i] = o;
  }
  return c;
}

const std::vector<std::array<uint8_t, 3>>& HeatmapColors::stops() {
  // Matplotlib's "inferno" sampled at nine points: perceptually ordered, readable in grey, and
  // without the greens and blues kept for the relief-only and reference-only slots.
  static const std::vector<std::array<uint8_t, 3>> kStops = {
      {{0, 0, 4}},     {{31, 12, 72}},   {{85, 15, 109}},  {{136, 34, 106}}, {{186, 54, 85}},
      {{227, 89, 51}}, {{249, 140, 10}}, {{249, 201, 50}}, {{252, 255, 164}}};
  return kStops;
}

std::array<uint8_t, 3> heatmapColor(double e) {
  const auto& stops = HeatmapColors::stops();
  const double lo = std::log10(kHeatmapMin), hi = std::log10(kHeatmapMax);
  const double x = e > 0.0 ? (std::log10(e) - lo) / (hi - lo) : 0.0;
  const double s = std::clamp(x, 0.0, 1.0) * double(stops.size() - 1);
  const size_t i = std::min(size_t(s), stops.size() - 2);
  const double f = s - double(i);
  std::array<uint8_t, 3> c{};
  for (int k = 0; k < 3; ++k)
    c[size_t(k)] =
        uint8_t(std::lround((1.0 - f) * stops[i][size_t(k)] + f * stops[i + 1][size_t(k)]));
  return c;
}

Rgb8Image errorHeatmap(const std::vector<SlotOutcome>& outcome, const std::vector<float>& error,
                       int width, int height) {
  Rgb8Image img;
  img.width = width;
  img.height = height;
  const size_t n = size_t(width) * size_t(height);
  if (outcome.size() != n || error.size() != n)
    throw Error(ExitCode::Failure, "errorHeatmap: outcome/error size does not match the image");
  img.rgb.resize(n * 3);
  for (size_t i = 0; i < n; ++i) {
    std::array<uint8_t, 3> c{};
    switch (outcome[i]) {
      case SlotOutcome::NoRay: c = HeatmapColors::kNoRay; break;
      case SlotOutcome::BothMiss: c = HeatmapColors::kBothMiss; break;
      case SlotOutcome::ReliefOnly: c = HeatmapColors::kReliefOnly; break;
      case SlotOutcome::ReferenceOnly: c = HeatmapColors::kReferenceOnly; break;
      case SlotOutcome::BothHit: c = heatmapColor(double(error[i])); break;
    }
    for (int k = 0; k < 3; ++k) img.rgb[i * 3 + size_t(k)] = c[size_t(k)];
  }
  return img;
}

nlohmann::json heatmapJson() {
  auto rgb = [](const std::array<uint8_t, 3>& c) { return nlohmann::json{c[0], c[1], c[2]}; };
  nlohmann::json stops = nlohmann::json::array();
  for (const auto& c : HeatmapColors::stops()) stops.push_back(rgb(c));
  return {{"quantity", "position error / mesh bounding-box diagonal"},
          {"scale", "log10"},
          {"min", kHeatmapMin},
          {"max", kHeatmapMax},
          {"stops", stops},
          {"both_miss", rgb(HeatmapColors::kBothMiss)},
          {"relief_only", rgb(HeatmapColors::kReliefOnly)},
          {"reference_only", rgb(HeatmapColors::kReferenceOnly)},
          {"no_ray", rgb(HeatmapColors::kNoRay)}};
}

Rgb8Image sideBySide(const std::vector<const Rgb8Image*>& images) {
  Rgb8Image out;
  if (images.empty()) return out;
  out.height = images.front()->height;
  for (const Rgb8Image* im : images) {
    if (im->height != out.height)
      throw Error(ExitCode::Failure, "sideBySide: images of different heights");
    out.width += im->width;
  }
  out.rgb.resize(size_t(out.width) * size_t(out.height) * 3);
  int x0 = 0;
  for (const Rgb8Image* im : images) {
    for (int y = 0; y < out.height; ++y)
      std::copy_n(im->rgb.begin() + ptrdiff_t(size_t(y) * size_t(im->width) * 3),
                  size_t(im->width) * 3,
                  out.rgb.begin() + ptrdiff_t((size_t(y) * size_t(out.width) + size_t(x0)) * 3));
    x0 += im->width;
  }
  return out;
}

double psnr(const Rgb8Image& a, const Rgb8Image& b) {
  if (a.width != b.width || a.height != b.height || a.rgb.size() != b.rgb.size())
    throw Error(ExitCode::Failure, "psnr: images of different sizes");
  if (a.rgb.empty()) return std::numeric_limits<double>::infinity();
  double se = 0.0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    const double d = double(a.rgb[i]) - double(b.rgb[i]);
    se += d * d;
  }
  if (se == 0.0) return std::numeric_limits<double>::infinity();
  const double mse = se / double(a.rgb.size());
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace cr
