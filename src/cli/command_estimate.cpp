// vbnoise estimate: per-point noise of a point cloud file, written as PLY scalar fields.
#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "interrupt.hpp"
#include "progress_bar.hpp"
#include "vbnoise/estimate.hpp"
#include "vbnoise/io/point_io.hpp"

namespace vbnoise::cli {
namespace {

struct EstimateArgs {
  std::string input;                               // point cloud file
  std::string output;                              // PLY with scalar_sigma and scalar_lattice
  std::string method = "diff";                     // diff | vb | plane | jet2 | jet4
  int k = 100;                                     // neighbours per fit radius
  int threads = 0;                                 // 0 = all cores
  std::string normals = "auto";                    // auto | given | pca
  std::string selection = "first-increase";        // lattice selection rule
  int diff_neighbours = DiffOptions{}.neighbours;  // diff: members predicting each member
  int diff_degree = DiffOptions{}.degree;          // diff: 1 plane, 2 quadric
  std::string fits_csv;                            // optional per-fit table
  std::string json;                                // optional machine-readable summary
  bool quiet = false;                              // no progress, no summary
  bool progress = false;  // progress bar even when stderr is not a terminal
};

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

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

struct Summary {
  nlohmann::ordered_json json;
  std::string text;
};

Summary summarise(const EstimateArgs& args, const PointCloud& cloud, const NoiseEstimate& e,
                  double read_s, double write_s) {
  const double d = e.mean_spacing;
  const Moments per_point = moments(e.sigma, d);
  std::vector<double> fit_sigma;
  std::map<std::string, int> status_counts;
  std::map<int, int> lattice_counts;
  for (const FitRecord& fit : e.fits) {
    ++status_counts[std::string(to_string(fit.status))];
    if (fit.status != FitStatus::ok) continue;
    fit_sigma.push_back(fit.sigma);
    if (fit.m > 0) ++lattice_counts[fit.m];  // vb only: diff fits have no lattice
  }
  const Moments per_fit = moments(fit_sigma, d);
  const StageTimes& t = e.times;
  const double total = read_s + t.index + t.spacing + t.schedule + t.fits + t.merge + write_s;

  Summary s;
  s.json = {{"input", args.input},
            {"method", args.method},
            {"output", args.output},
            {"points", cloud.size()},
            {"normals", e.normals_given ? "given" : "pca"},
            {"k", args.k},
            {"mean_spacing_d", d},
            {"fits", e.fits.size()},
            {"fit_status", status_counts},
            {"points_without_estimate", e.without_estimate},
            {"sigma_over_d",
             {{"points", {{"mean", per_point.mean}, {"variance", per_point.variance}}},
              {"fits", {{"mean", per_fit.mean}, {"variance", per_fit.variance}}}}},
            {"times_s",
             {{"read", read_s},
              {"index", t.index},
              {"spacing", t.spacing},
              {"schedule", t.schedule},
              {"fits", t.fits},
              {"merge", t.merge},
              {"write", write_s},
              {"total", total}}}};
  nlohmann::ordered_json lattice;
  for (const auto& [m, count] : lattice_counts) lattice[std::to_string(m)] = count;
  s.json["fit_lattice_m"] = lattice;

  std::string lattice_text;
  for (const auto& [m, count] : lattice_counts) {
    lattice_text += fmt::format(" m={}: {:.1f}%", m, 100.0 * count / fit_sigma.size());
  }
  const bool vb = args.method == "vb";
  const bool scheduled = vb || args.method == "diff";
  s.text = fmt::format("input:              {}\nmethod:             {}\npoints:             {}\n",
                       args.input, args.method, cloud.size());
  s.text += fmt::format("normals:            {}\n",
                        e.normals_given ? "given" : "pca (k nearest neighbours)");
  s.text += fmt::format("d:                  {:.6g} (mean nearest-neighbour distance)\n", d);
  if (scheduled)
    s.text += fmt::format("fits:               {} ({} ok)\n", e.fits.size(), fit_sigma.size());
  s.text += fmt::format("sigma per point:    mean {:.6g} (input units)\n", per_point.mean * d);
  s.text += fmt::format("sigma/d per point:  mean {:.4f}  variance {:.4f}\n", per_point.mean,
                        per_point.variance);
  if (scheduled) {
    s.text += fmt::format("sigma/d per fit:    mean {:.4f}  variance {:.4f}\n", per_fit.mean,
                          per_fit.variance);
  }
  if (vb) s.text += fmt::format("lattice per fit:   {}\n", lattice_text);
  s.text += fmt::format(
      "time (s):           read {:.3f}  index {:.3f}  spacing {:.3f}  schedule {:.3f}  "
      "fits {:.3f}  merge {:.3f}  write {:.3f}  total {:.3f}\n",
      read_s, t.index, t.spacing, t.schedule, t.fits, t.merge, write_s, total);
  if (e.without_estimate > 0) {
    s.text +=
        fmt::format("warning:            {} points have no estimate (NaN)\n", e.without_estimate);
  }
  return s;
}

std::string fits_csv(const PointCloud& cloud, const NoiseEstimate& e) {
  std::string csv = "centre,x,y,z,r,points,sigma,m,c_kl,status\n";
  for (const FitRecord& fit : e.fits) {
    const Eigen::Vector3d& p = cloud.positions[fit.centre];
    csv += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.9g},{},{:.9g},{},{:.12g},{}\n", fit.centre,
                       p.x(), p.y(), p.z(), fit.radius, fit.point_count, fit.sigma, fit.m, fit.c_kl,
                       to_string(fit.status));
  }
  return csv;
}

PointCloud output_cloud(const PointCloud& input, const NoiseEstimate& e) {
  PointCloud out;
  out.positions = input.positions;
  out.normals = input.normals;
  out.scalars.push_back({"scalar_sigma", e.sigma});
  if (!e.lattice.empty()) out.scalars.push_back({"scalar_lattice", e.lattice});
  return out;
}

/// Distances between points farther apart than this overflow when squared (1e150^2 = 1e300 of
/// the double range's 1.8e308), and the k-d tree and the fits would see infinities.
constexpr double kMaxExtent = 1e150;

void check_extent(const std::string& input, const PointCloud& cloud) {
  Eigen::Vector3d lo = cloud.positions.front(), hi = lo;
  for (const Eigen::Vector3d& p : cloud.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double extent = (hi - lo).maxCoeff();  // inf when hi - lo overflows
  if (!(extent <= kMaxExtent)) {
    throw io::IoError(
        fmt::format("{}: the points span {:.3g} units, more than the {:.0e} whose "
                    "squared distances fit in a double",
                    input, extent, kMaxExtent));
  }
}

int usage_error(const std::string& message) {
  fmt::print(stderr, "vbnoise estimate: error: {}\n", message);
  return kExitUsage;
}

int run_estimate(const EstimateArgs& args) {
  EstimateOptions options;
  if (!parse_noise_method(args.method, options.method)) {
    return usage_error("unknown --method '" + args.method + "'");
  }
  options.k = args.k;
  options.threads = args.threads;
  options.diff.neighbours = args.diff_neighbours;
  options.diff.degree = args.diff_degree;
  if (!parse_normal_source(args.normals, options.normals)) {
    return usage_error("unknown --normals '" + args.normals + "'");
  }
  if (!parse_selection_rule(args.selection, options.fit.selection)) {
    return usage_error("unknown --selection '" + args.selection + "'");
  }
  if (std::filesystem::path(args.output).extension() != ".ply") {
    return usage_error("-o must name a .ply file, not '" + args.output + "'");
  }
  // Every output folder is checked before the input is read: a typo fails now, not after the fits.
  for (const std::string& output : {args.output, args.fits_csv, args.json}) {
    if (!output.empty()) io::check_writable(output);
  }
  install_interrupt_handlers();
  ProgressBar bar(!args.quiet && (args.progress || stderr_is_terminal()));
  options.progress = [&bar](std::string_view stage, double fraction) {
    bar.update(stage, fraction);
    return received_signal() == 0;  // false cancels the run at this report
  };

  auto start = Clock::now();
  const PointCloud cloud = io::read_point_cloud(args.input);
  const double read_s = seconds_since(start);
  throw_if_interrupted();
  check_extent(args.input, cloud);
  NoiseEstimate estimate;
  try {
    estimate = estimate_noise(cloud.positions, cloud.normals, options);
  } catch (const std::invalid_argument& error) {
    bar.finish();
    throw io::IoError(args.input + ": " + error.what());
  }
  bar.finish();
  throw_if_interrupted();

  start = Clock::now();
  io::write_ply(args.output, output_cloud(cloud, estimate));
  if (!args.fits_csv.empty()) io::write_file_atomically(args.fits_csv, {fits_csv(cloud, estimate)});
  const double write_s = seconds_since(start);

  const Summary summary = summarise(args, cloud, estimate, read_s, write_s);
  if (!args.json.empty()) io::write_file_atomically(args.json, {summary.json.dump(2), "\n"});
  if (!args.quiet) fmt::print("{}", summary.text);
  return kExitOk;
}

}  // namespace

Command add_estimate_command(CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* cmd = app.add_subcommand("estimate", "Estimate the noise sigma at every point");
  cmd->add_option(
         "INPUT", args->input,
         "Point cloud: .ply .xyz .txt .csv .pts .pwn .asc .off .las .pcd, or a .conf scan set")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "Output PLY: input x y z (normals) + "
                  "scalar_sigma (+ scalar_lattice for vb)")
      ->required();
  cmd->add_option("--method", args->method,
                  "diff (default: leave-one-out local plane differences, docs/method-notes.md) | "
                  "vb (the paper's VB B-spline fits) | a simple peer for comparison: plane "
                  "(residual deviation to a least-squares plane, like CloudCompare's Roughness), "
                  "jet2 | jet4 (to a degree-2 | degree-4 height field, like CGAL's jet "
                  "fitting), over the same k neighbours")
      ->check(CLI::IsMember({"diff", "vb", "plane", "jet2", "jet4"}));
  cmd->add_option("--k", args->k, "Neighbours that set each fit's radius (default 100)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--threads", args->threads,
                  "Worker threads, 0 = all cores (default 0); "
                  "the output does not depend on it")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--normals", args->normals, "Tangent planes: auto | given | pca (default auto)")
      ->check(CLI::IsMember({"auto", "given", "pca"}));
  cmd->add_option("--selection", args->selection,
                  "Lattice selection: first-increase | exhaustive (default first-increase)")
      ->check(CLI::IsMember({"first-increase", "exhaustive"}));
  cmd->add_option("--diff-neighbours", args->diff_neighbours,
                  "diff: tangentially nearest neighbours that predict each point (default 10)")
      ->check(CLI::Range(3, 1000));
  cmd->add_option("--diff-degree", args->diff_degree,
                  "diff: degree of the predicting polynomial, 1 plane | 2 quadric (default 1)")
      ->check(CLI::Range(1, 2));
  cmd->add_option("--fits", args->fits_csv, "Write one CSV row per local fit");
  cmd->add_option("--json", args->json, "Write the summary as JSON");
  cmd->add_flag("--quiet", args->quiet, "No progress bar and no summary");
  cmd->add_flag("--progress", args->progress, "Show the progress bar even off a terminal");
  return {cmd, [args] { return run_estimate(*args); }};
}

}  // namespace vbnoise::cli
