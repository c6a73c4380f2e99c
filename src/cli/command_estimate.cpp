// vbnoise estimate: per-point noise of a point cloud file, written as PLY scalar fields or as
// LAS 1.4 extra bytes (by the output's extension); --classes estimates on LiDAR classes only.
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "interrupt.hpp"
#include "progress_bar.hpp"
#include "vbnoise/estimate.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/io/point_stream.hpp"
#include "vbnoise/point_selection.hpp"
#include "vbnoise/summary.hpp"

namespace vbnoise::cli {
namespace {

struct EstimateArgs {
  std::string input;                               // point cloud file
  std::string output;                              // .ply (scalar_sigma ...) or .las (extra bytes)
  std::string method = "diff";                     // diff | vb | plane | jet2 | jet4
  int k = 100;                                     // neighbours per fit radius
  int threads = 0;                                 // 0 = all cores
  std::string normals = "auto";                    // auto | given | pca
  std::string selection = "first-increase";        // lattice selection rule
  int diff_neighbours = DiffOptions{}.neighbours;  // diff: members predicting each member
  int diff_degree = DiffOptions{}.degree;          // diff: 1 plane, 2 quadric
  std::string fits_csv;                            // optional per-fit table
  std::string json;                                // optional machine-readable summary
  std::string classes;                             // "2,6": estimate on these classes only
  bool quality = false;                            // PLY: sigma also as the vertex `quality`
  bool quiet = false;                              // no progress, no summary
  bool progress = false;  // progress bar even when stderr is not a terminal
};

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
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

bool is_las(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension == ".las";
}

/// The points --classes keeps, or an empty vector when it is not given.
std::vector<bool> class_selection(const EstimateArgs& args, const PointCloud& cloud) {
  if (args.classes.empty()) return {};
  std::vector<int> classes;
  parse_class_list(args.classes, classes);  // checked by run_estimate
  const ScalarField* classification = cloud.find_scalar("classification");
  if (classification == nullptr) {
    throw io::IoError(args.input + ": --classes needs a classification field (a LAS input)");
  }
  return select_classes(classification->values, classes);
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
  const std::string extension = std::filesystem::path(args.output).extension().string();
  if (extension != ".ply" && !is_las(args.output)) {
    return usage_error("-o must name a .ply or .las file, not '" + args.output + "'");
  }
  std::vector<int> classes;
  if (!args.classes.empty() && !parse_class_list(args.classes, classes)) {
    return usage_error("--classes takes class codes 0-255 separated by commas, not '" +
                       args.classes + "'");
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
  const std::vector<bool> keep = class_selection(args, cloud);
  NoiseEstimate estimate;
  try {
    estimate = keep.empty()
                   ? estimate_noise(cloud.positions, cloud.normals, options)
                   : estimate_noise_selected(cloud.positions, cloud.normals, keep, options);
  } catch (const std::invalid_argument& error) {
    bar.finish();
    throw io::IoError(args.input + ": " + error.what());
  }
  bar.finish();
  throw_if_interrupted();

  start = Clock::now();
  // PLY: the input's vertex properties + scalar_sigma (+ scalar_lattice, quality); LAS: the
  // input's records + the extra bytes sigma (+ lattice). io::write_stream_output writes the same.
  const PointCloud output =
      io::estimate_output(cloud, estimate.sigma, estimate.lattice, args.output, args.quality);
  if (is_las(args.output)) {
    io::write_las(args.output, output);
  } else {
    io::write_ply(args.output, output);
  }
  if (!args.fits_csv.empty()) io::write_file_atomically(args.fits_csv, {fits_csv(cloud, estimate)});
  const double write_s = seconds_since(start);

  SummaryContext context{args.input,   args.output, args.method, args.k, cloud.size(),
                         cloud.size(), read_s,      write_s,     {}};
  if (!keep.empty()) context.selected_points = std::count(keep.begin(), keep.end(), true);
  if (const ScalarField* source = cloud.find_scalar("point_source_id")) {
    context.point_source_id = source->values;
  }
  if (!args.json.empty()) {
    io::write_file_atomically(args.json, {summary_json(estimate, context), "\n"});
  }
  if (!args.quiet) fmt::print("{}", summary_text(estimate, context));
  return kExitOk;
}

}  // namespace

Command add_estimate_command(CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* cmd = app.add_subcommand("estimate", "Estimate the noise sigma at every point");
  cmd->add_option(
         "INPUT", args->input,
         "Point cloud: .ply .xyz .txt .csv .pts .pwn .asc .xyzn .xyzrgb .off .las .pcd, or a "
         ".conf scan set")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "Output, by extension: .ply (the input's vertex properties + scalar_sigma, "
                  "and scalar_lattice for vb) or .las (LAS 1.4: every input record kept + extra "
                  "bytes sigma, and lattice for vb)")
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
  cmd->add_option("--classes", args->classes,
                  "Estimate on the points of these classification codes only, e.g. 2,6 "
                  "(LAS input); the others keep their records and get NaN");
  cmd->add_flag("--quality", args->quality,
                "PLY output: sigma also as the vertex property `quality` (MeshLab)");
  cmd->add_flag("--quiet", args->quiet, "No progress bar and no summary");
  cmd->add_flag("--progress", args->progress, "Show the progress bar even off a terminal");
  return {cmd, [args] { return run_estimate(*args); }};
}

}  // namespace vbnoise::cli
