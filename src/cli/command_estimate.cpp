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
#include "progress_bar.hpp"
#include "vbnoise/estimate.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/point_selection.hpp"
#include "vbnoise/summary.hpp"

namespace vbnoise::cli {
namespace {

struct EstimateArgs {
  std::string input;                         // point cloud file
  std::string output;                        // .ply (scalar_sigma ...) or .las (extra bytes)
  std::string method = "vb";                 // vb | plane | jet2
  int k = 100;                               // neighbours per fit radius
  int threads = 0;                           // 0 = all cores
  std::string normals = "auto";              // auto | given | pca
  std::string selection = "first-increase";  // lattice selection rule
  std::string fits_csv;                      // optional per-fit table
  std::string json;                          // optional machine-readable summary
  std::string classes;                       // "2,6": estimate on these classes only
  bool quality = false;                      // PLY: sigma also as the vertex `quality`
  bool quiet = false;                        // no progress, no summary
  bool progress = false;                     // progress bar even when stderr is not a terminal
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

/// The input's scalars without those named `replaced` (an estimate's output read again).
std::vector<ScalarField> kept_scalars(const PointCloud& input,
                                      std::initializer_list<std::string_view> replaced) {
  std::vector<ScalarField> kept;
  for (const ScalarField& field : input.scalars) {
    if (std::find(replaced.begin(), replaced.end(), field.name) == replaced.end()) {
      kept.push_back(field);
    }
  }
  return kept;
}

/// PLY: every input vertex property, then scalar_sigma, scalar_lattice (vb) and, with
/// --quality, `quality` (what MeshLab shows), all float.
PointCloud ply_output(const PointCloud& input, const NoiseEstimate& e, bool quality) {
  PointCloud out;
  out.positions = input.positions;
  out.normals = input.normals;
  out.scalars = kept_scalars(input, {"scalar_sigma", "scalar_lattice", "quality"});
  out.scalars.push_back({"scalar_sigma", e.sigma});
  if (!e.lattice.empty()) out.scalars.push_back({"scalar_lattice", e.lattice});
  if (quality) out.scalars.push_back({"quality", e.sigma});
  return out;
}

/// LAS: the input (its records kept when it is LAS; normals become nx ny nz) plus the
/// extra-bytes dimensions sigma (double, input units) and lattice (float, vb).
PointCloud las_output(const PointCloud& input, const NoiseEstimate& e) {
  PointCloud out = input;
  out.scalars.push_back({"sigma", e.sigma, ScalarType::float64, "noise sigma (CRS units)"});
  if (!e.lattice.empty()) {
    out.scalars.push_back({"lattice", e.lattice, ScalarType::float32, "VB lattice side m (1)"});
  }
  return out;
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
  ProgressBar bar(!args.quiet && (args.progress || stderr_is_terminal()));
  options.progress = [&bar](std::string_view stage, double fraction) {
    bar.update(stage, fraction);
    return true;
  };

  auto start = Clock::now();
  const PointCloud cloud = io::read_point_cloud(args.input);
  const double read_s = seconds_since(start);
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

  start = Clock::now();
  if (is_las(args.output)) {
    io::write_las(args.output, las_output(cloud, estimate));
  } else {
    io::write_ply(args.output, ply_output(cloud, estimate, args.quality));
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
                  "scalar_lattice) or .las (LAS 1.4: every input record kept + extra bytes "
                  "sigma, lattice)")
      ->required();
  cmd->add_option("--method", args->method,
                  "vb (default), or a simple peer for comparison: plane (residual deviation to a "
                  "least-squares plane, like CloudCompare's Roughness) | jet2 (to a quadric "
                  "height field, like CGAL's jet fitting), over the same k neighbours")
      ->check(CLI::IsMember({"vb", "plane", "jet2"}));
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
