// vbnoise estimate: per-point noise of a point cloud file, written as PLY scalar fields or as
// LAS 1.4 extra bytes (by the output's extension); --classes estimates on LiDAR classes only.
#include <fmt/core.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "distinct_paths.hpp"
#include "estimate_args.hpp"
#include "interrupt.hpp"
#include "progress_bar.hpp"
#include "read_options.hpp"
#include "vbnoise/estimate.hpp"
#include "vbnoise/io/output_set.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/io/point_stream.hpp"
#include "vbnoise/out_of_core.hpp"
#include "vbnoise/point_selection.hpp"
#include "vbnoise/summary.hpp"
#include "vbnoise/thread_arena.hpp"
#include "waveform_copy.hpp"

namespace vbnoise::cli {
namespace {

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

bool is_las(const std::string& path) {
  return lower_extension(path) == ".las";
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

/// Binary PLY and LAS inputs beyond one tile are estimated out of core: read in chunks, never
/// whole. --classes and --fits need the whole cloud, so they run in memory.
bool use_out_of_core(const EstimateArgs& args, const TileOptions& tiles) {
  if (!args.classes.empty() || !args.fits_csv.empty() || std::isinf(tiles.tile_size)) return false;
  if (!io::PointStream::streamable(args.input)) return false;
  return tiles.tile_size > 0.0 || io::PointStream(args.input).size() > tiles.auto_points;
}

int run_out_of_core(const EstimateArgs& args, const EstimateOptions& options,
                    const TileOptions& tiles, ProgressBar& bar) {
  const io::PointStream input(args.input);
  OutOfCoreOptions files;
  files.temp_dir = args.temp_dir.empty() ? std::filesystem::absolute(args.output).parent_path()
                                         : std::filesystem::path(args.temp_dir);
  files.output.quality = args.quality;
  // A value that the LAS output cannot hold fails now, not after the estimate (as in memory).
  io::StreamOutputOptions written = files.output;
  written.lattice = options.method == NoiseMethod::vb;  // as estimate_out_of_core sets it
  io::check_stream_output(args.output, input, written);
  OutOfCoreRun run;
  io::OutputSet outputs;  // -o and --json replaced together, as in run_estimate
  try {
    outputs.write(args.output, [&](const std::filesystem::path& path) {
      run = estimate_out_of_core(input, path, options, tiles, files);
    });
  } catch (const std::invalid_argument& error) {
    bar.finish();
    throw io::IoError(args.input + ": " + error.what());
  }
  bar.finish();
  throw_if_interrupted();
  stage_waveforms(outputs, args.input, args.output, "vbnoise estimate");
  const std::size_t n = static_cast<std::size_t>(input.size());
  SummaryContext context{args.input, args.output, args.method, args.k, n,
                         n,          run.read_s,  run.write_s, {},     {}};
  context.tiles = {run.tiling.tiles,   run.tiling.tile_size,    "out of core",
                   run.tiling.widened, run.tiling.largest_tile, double(run.temp_bytes) * 1e-9};
  if (!args.json.empty()) {
    outputs.write(args.json, [&](const std::filesystem::path& path) {
      io::write_file_atomically(path, {summary_json(run.estimate, run.summary, context), "\n"});
    });
  }
  throw_if_interrupted();  // a signal during the writes: nothing is committed
  outputs.commit();
  if (!args.quiet) fmt::print("{}", summary_text(run.estimate, run.summary, context));
  return kExitOk;
}

int run_estimate(const EstimateArgs& args) {
  EstimateOptions options;
  TileOptions tiles;
  if (const std::string error = parse_estimate_args(args, options, tiles); !error.empty()) {
    return usage_error("estimate", error);
  }
  if (const std::string error =
          same_file_error({{"INPUT", args.input},
                           {"-o", args.output},
                           {"--fits", args.fits_csv},
                           {"--json", args.json},
                           {"-o's waveform file", waveform_target(args.input, args.output)}});
      !error.empty()) {
    return usage_error("estimate", error);
  }
  std::vector<int> classes;
  if (!args.classes.empty() && !parse_class_list(args.classes, classes)) {
    return usage_error("estimate", "--classes takes class codes 0-255 separated by commas, not '" +
                                       args.classes + "'");
  }
  if (const std::string error = columns_error(args.input, args.read); !error.empty()) {
    return usage_error("estimate", error);
  }
  // Every output folder is checked before the input is read: a typo fails now, not after the fits.
  for (const std::string& output : {args.output, args.fits_csv, args.json}) {
    if (!output.empty()) io::check_writable(output);
  }
  for (const std::string& warning : options_without_effect(args)) {
    fmt::print(stderr, "vbnoise estimate: warning: {}\n", warning);
  }
  install_interrupt_handlers();
  ProgressBar bar(!args.quiet && (args.progress || stderr_is_terminal()));
  options.progress = [&bar](std::string_view stage, double fraction) {
    bar.update(stage, fraction);
    return received_signal() == 0;  // false cancels the run at this report
  };

  io::check_read_options(args.input, args.read);  // its extension, before a stream starts
  if (use_out_of_core(args, tiles)) return run_out_of_core(args, options, tiles, bar);
  auto start = Clock::now();
  // In an arena of --threads: a scan set reads its scans in parallel, and --threads 1 must
  // mean one core throughout.
  ThreadArena read_arena_threads(args.threads);
  tbb::task_arena& read_arena = read_arena_threads.arena();
  const PointCloud cloud =
      read_arena.execute([&] { return io::read_point_cloud(args.input, args.read); });
  const double read_s = seconds_since(start);
  throw_if_interrupted();
  // A value that the LAS output cannot hold (a classification of 300 from a PLY) fails now, not
  // after the estimate.
  io::StreamOutputOptions written;
  written.lattice = options.method == NoiseMethod::vb;  // as estimate_output is given one
  written.quality = args.quality;
  io::check_estimate_output(cloud, args.output, written);
  const std::vector<bool> keep = class_selection(args, cloud);
  NoiseEstimate estimate;
  TilingReport tiling;
  try {
    // --classes tiles the selected points, as the whole cloud is tiled without it.
    const SubsetEstimate tiled = [&](std::span<const Eigen::Vector3d> positions,
                                     std::span<const Eigen::Vector3d> normals) {
      return estimate_noise_tiled(positions, normals, options, tiles, &tiling);
    };
    estimate = keep.empty()
                   ? tiled(cloud.positions, cloud.normals)
                   : estimate_noise_selected(cloud.positions, cloud.normals, keep, options, tiled);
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
  // Replaced together at the end: a failed --json must not leave a new -o beside an old --json.
  io::OutputSet outputs;
  outputs.write(args.output, [&](const std::filesystem::path& path) {
    if (is_las(args.output)) {
      io::write_las(path, output);
    } else {
      io::write_ply(path, output);
    }
  });
  stage_waveforms(outputs, args.input, args.output, "vbnoise estimate");
  if (!args.fits_csv.empty()) {
    outputs.write(args.fits_csv, [&](const std::filesystem::path& path) {
      io::write_file_atomically(path, {fits_csv(cloud, estimate)});
    });
  }
  const double write_s = seconds_since(start);

  SummaryContext context{args.input,   args.output, args.method, args.k, cloud.size(),
                         cloud.size(), read_s,      write_s,     {},     {}};
  if (!keep.empty()) context.selected_points = std::count(keep.begin(), keep.end(), true);
  if (const ScalarField* source = cloud.find_scalar("point_source_id")) {
    context.point_source_id = source->values;
  }
  // A file that cannot be streamed (an ascii PLY, a text file ...) is tiled in memory.
  context.tiles = in_memory_tiles(tiling, tiles);
  if (!args.json.empty()) {
    outputs.write(args.json, [&](const std::filesystem::path& path) {
      io::write_file_atomically(path, {summary_json(estimate, context), "\n"});
    });
  }
  throw_if_interrupted();  // a signal during the writes: nothing is committed
  outputs.commit();
  if (!args.quiet) fmt::print("{}", summary_text(estimate, context));
  return kExitOk;
}

}  // namespace

Command add_estimate_command(CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* cmd = app.add_subcommand("estimate", "Estimate the noise sigma at every point");
  add_estimate_options(*cmd, *args);
  return {cmd, [args] { return run_estimate(*args); }};
}

}  // namespace vbnoise::cli
