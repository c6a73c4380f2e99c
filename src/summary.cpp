// The estimate summary, shared by the CLI (text and --json) and the Python module.
#include "vbnoise/summary.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

namespace vbnoise {
namespace {

/// Mean and population variance of the finite values.
struct Moments {
  double mean = 0.0, variance = 0.0;
  std::size_t count = 0;
};

template <class Values>
Moments moments(const Values& values, double unit) {
  Moments m;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    ++m.count;
    m.mean += v / unit;
  }
  if (m.count == 0) return m;
  m.mean /= m.count;
  for (double v : values) {
    if (std::isfinite(v)) m.variance += (v / unit - m.mean) * (v / unit - m.mean);
  }
  m.variance /= m.count;
  return m;
}

/// The q-quantile of sorted values, linear between order statistics (numpy's default).
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double at = q * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(at));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (at - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

/// What both forms of the summary report, computed once.
struct Figures {
  Moments per_point, per_fit;
  std::size_t ok_fits = 0;
  std::map<std::string, int> status_counts;
  std::map<int, int> lattice_counts;
  double total_s = 0.0;
  std::vector<SourceSigma> sources;
};

Figures figures(const NoiseEstimate& e, const SummaryContext& c) {
  Figures f;
  const double d = e.mean_spacing;
  f.per_point = moments(e.sigma, d);
  std::vector<double> fit_sigma;
  for (const FitRecord& fit : e.fits) {
    ++f.status_counts[std::string(to_string(fit.status))];
    if (fit.status != FitStatus::ok) continue;
    fit_sigma.push_back(fit.sigma);
    if (fit.m > 0) ++f.lattice_counts[fit.m];  // vb only: diff fits have no lattice
  }
  f.ok_fits = fit_sigma.size();
  f.per_fit = moments(fit_sigma, d);
  const StageTimes& t = e.times;
  f.total_s = c.read_s + t.index + t.spacing + t.schedule + t.fits + t.merge + c.write_s;
  if (!c.point_source_id.empty()) f.sources = sigma_by_source(e.sigma, c.point_source_id);
  return f;
}

nlohmann::ordered_json sources_json(const std::vector<SourceSigma>& sources) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const SourceSigma& s : sources) {
    list.push_back({{"point_source_id", s.id},
                    {"points", s.points},
                    {"count", s.count},
                    {"mean", s.mean},
                    {"median", s.median},
                    {"p95", s.p95}});
  }
  return list;
}

}  // namespace

std::vector<SourceSigma> sigma_by_source(const std::vector<double>& sigma,
                                         const std::vector<double>& point_source_id) {
  std::map<long, std::vector<double>> finite;
  std::map<long, std::size_t> points;
  for (std::size_t i = 0; i < sigma.size() && i < point_source_id.size(); ++i) {
    const auto id = static_cast<long>(point_source_id[i]);
    ++points[id];
    std::vector<double>& values = finite[id];
    if (std::isfinite(sigma[i])) values.push_back(sigma[i]);
  }
  std::vector<SourceSigma> sources;
  for (auto& [id, values] : finite) {
    std::sort(values.begin(), values.end());
    SourceSigma s;
    s.id = id;
    s.points = points[id];
    s.count = values.size();
    s.mean = values.empty() ? std::numeric_limits<double>::quiet_NaN() : 0.0;
    for (double v : values) s.mean += v / values.size();
    s.median = quantile(values, 0.5);
    s.p95 = quantile(values, 0.95);
    sources.push_back(s);
  }
  return sources;
}

std::string summary_json(const NoiseEstimate& e, const SummaryContext& c) {
  const Figures f = figures(e, c);
  const StageTimes& t = e.times;
  nlohmann::ordered_json json = {
      {"input", c.input},
      {"method", c.method},
      {"output", c.output},
      {"points", c.points},
      {"points_selected", c.selected_points},
      {"normals", e.normals_given ? "given" : "pca"},
      {"k", c.k},
      {"mean_spacing_d", e.mean_spacing},
      {"fits", e.fits.size()},
      {"fit_status", f.status_counts},
      {"points_without_estimate", e.without_estimate},
      {"sigma_over_d",
       {{"points", {{"mean", f.per_point.mean}, {"variance", f.per_point.variance}}},
        {"fits", {{"mean", f.per_fit.mean}, {"variance", f.per_fit.variance}}}}},
      {"times_s",
       {{"read", c.read_s},
        {"index", t.index},
        {"spacing", t.spacing},
        {"schedule", t.schedule},
        {"fits", t.fits},
        {"merge", t.merge},
        {"write", c.write_s},
        {"total", f.total_s}}}};
  nlohmann::ordered_json lattice = nlohmann::ordered_json::object();
  for (const auto& [m, count] : f.lattice_counts) lattice[std::to_string(m)] = count;
  json["fit_lattice_m"] = lattice;
  if (!c.point_source_id.empty()) json["sigma_by_point_source"] = sources_json(f.sources);
  return json.dump(2);
}

std::string summary_text(const NoiseEstimate& e, const SummaryContext& c) {
  const Figures f = figures(e, c);
  const double d = e.mean_spacing;
  const StageTimes& t = e.times;
  std::string lattice_text;
  for (const auto& [m, count] : f.lattice_counts) {
    lattice_text += fmt::format(" m={}: {:.1f}%", m, 100.0 * count / f.ok_fits);
  }
  const bool vb = c.method == "vb";
  const bool scheduled = vb || c.method == "diff";
  std::string s =
      fmt::format("input:              {}\nmethod:             {}\npoints:             {}\n",
                  c.input, c.method, c.points);
  if (c.selected_points != c.points) {
    s += fmt::format("selected:           {} (the others get NaN)\n", c.selected_points);
  }
  s += fmt::format("normals:            {}\n",
                   e.normals_given ? "given" : "pca (k nearest neighbours)");
  s += fmt::format("d:                  {:.6g} (mean nearest-neighbour distance)\n", d);
  if (scheduled) s += fmt::format("fits:               {} ({} ok)\n", e.fits.size(), f.ok_fits);
  s += fmt::format("sigma per point:    mean {:.6g} (input units)\n", f.per_point.mean * d);
  s += fmt::format("sigma/d per point:  mean {:.4f}  variance {:.4f}\n", f.per_point.mean,
                   f.per_point.variance);
  if (scheduled) {
    s += fmt::format("sigma/d per fit:    mean {:.4f}  variance {:.4f}\n", f.per_fit.mean,
                     f.per_fit.variance);
  }
  if (vb) s += fmt::format("lattice per fit:   {}\n", lattice_text);
  for (const SourceSigma& src : f.sources) {
    s += fmt::format("source {:<12}sigma count {}  mean {:.6g}  median {:.6g}  p95 {:.6g}\n",
                     std::to_string(src.id) + ":", src.count, src.mean, src.median, src.p95);
  }
  s += fmt::format(
      "time (s):           read {:.3f}  index {:.3f}  spacing {:.3f}  schedule {:.3f}  "
      "fits {:.3f}  merge {:.3f}  write {:.3f}  total {:.3f}\n",
      c.read_s, t.index, t.spacing, t.schedule, t.fits, t.merge, c.write_s, f.total_s);
  if (e.without_estimate > 0) {
    s += fmt::format("warning:            {} points have no estimate (NaN)\n", e.without_estimate);
  }
  return s;
}

}  // namespace vbnoise
