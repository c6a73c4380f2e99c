#include "mpi_estimate.hpp"

#include <fmt/core.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bytes.hpp"
#include "collective_step.hpp"
#include "commands.hpp"
#include "distributed_tiles.hpp"
#include "exchange.hpp"
#include "parallel_write.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/io/point_stream.hpp"
#include "vbnoise/summary.hpp"

namespace vbnoise::mpi {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// Distances between points farther apart than this overflow when squared: the limit of
/// `vbnoise estimate`.
constexpr double kMaxExtent = 1e150;
constexpr std::size_t kChunk = 1 << 16;  // points read at a time

std::string lower_extension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension;
}

int usage_error(const std::string& message) {
  if (rank() == 0) {
    fmt::print(stderr, "vbnoise-mpi estimate: error: {}\n", message);
  }
  return cli::kExitUsage;
}

/// The bounding box of every rank's points: each rank's box, folded in rank order as one
/// process folds the whole cloud, so that even the sign of a zero is the same.
void bounding_box(const LocalPoints& local, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  std::string mine;
  if (!local.positions.empty()) {
    Eigen::Vector3d a = local.positions.front(), b = a;
    for (const Eigen::Vector3d& p : local.positions) {
      a = a.cwiseMin(p);
      b = b.cwiseMax(p);
    }
    ByteWriter w(mine);
    w.put_array(a.data(), 3);
    w.put_array(b.data(), 3);
  }
  bool first = true;
  for (const std::string& theirs : all_gather(mine)) {
    if (theirs.empty()) continue;
    ByteReader r(theirs);
    Eigen::Vector3d a, b;
    r.get_array(a.data(), 3);
    r.get_array(b.data(), 3);
    lo = first ? a : lo.cwiseMin(a);
    hi = first ? b : hi.cwiseMax(b);
    first = false;
  }
}

/// Rank 0: what `vbnoise estimate` checks before estimating, with its messages: the extent,
/// then estimate_noise's checks (on the first k + 1 points: the others are read and finite).
void check_input(const std::string& input, const io::PointStream& stream,
                 const EstimateOptions& options, const Eigen::Vector3d& lo,
                 const Eigen::Vector3d& hi) {
  const std::uint64_t count = stream.size();
  if (count > 0) {
    const double extent = (hi - lo).maxCoeff();
    if (!(extent <= kMaxExtent)) {
      throw io::IoError(
          fmt::format("{}: the points span {:.3g} units, more than the {:.0e} whose "
                      "squared distances fit in a double",
                      input, extent, kMaxExtent));
    }
  }
  std::vector<Eigen::Vector3d> positions, normals;
  const auto head = static_cast<std::size_t>(
      std::min<std::uint64_t>(count, static_cast<std::uint64_t>(options.k) + 1));
  stream.read(0, head, positions, normals);
  try {
    check_estimate_input(positions, normals, options);
    if (lo == hi) throw std::invalid_argument("all points coincide");
  } catch (const std::invalid_argument& error) {
    throw io::IoError(input + ": " + error.what());
  }
}

/// Rank 0: the point source ID of every point, when the input has the field (LAS).
std::vector<double> point_source_ids(const io::PointStream& stream) {
  const std::vector<ScalarField> fields = stream.scalar_fields();
  std::vector<double> ids, part;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    if (fields[f].name != "point_source_id") continue;
    ids.reserve(stream.size());
    for (std::uint64_t begin = 0; begin < stream.size(); begin += kChunk) {
      const auto n =
          static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, stream.size() - begin));
      stream.read_scalar(f, begin, n, part);
      ids.insert(ids.end(), part.begin(), part.end());
    }
    break;
  }
  return ids;
}

void run(const cli::EstimateArgs& args, const EstimateOptions& options, const TileOptions& tiles) {
  const bool root = rank() == 0;
  collective_step([&] {
    if (!root) return;
    // Every output folder is checked before the input is read.
    for (const std::string& output : {args.output, args.json}) {
      if (!output.empty()) io::check_writable(output);
    }
  });

  auto start = Clock::now();
  std::optional<io::PointStream> stream;
  LocalPoints local;
  collective_step([&] {
    stream.emplace(args.input);
    const std::uint64_t count = stream->size();
    local.begin = share_begin(count, ranks(), rank());
    const std::uint64_t end = share_begin(count, ranks(), rank() + 1);
    std::vector<Eigen::Vector3d> positions, normals;
    for (std::uint64_t at = local.begin; at < end; at += kChunk) {
      const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, end - at));
      stream->read(at, n, positions, normals);
      local.positions.insert(local.positions.end(), positions.begin(), positions.end());
      local.normals.insert(local.normals.end(), normals.begin(), normals.end());
    }
  });
  const std::uint64_t count = stream->size();
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = lo;
  bounding_box(local, lo, hi);
  collective_step([&] {
    if (root) check_input(args.input, *stream, options, lo, hi);
  });
  const double read_s = seconds_since(start);

  // The summary needs every sigma and every fit: gathered on rank 0 only when it is wanted.
  const bool summary = !args.quiet || !args.json.empty();
  start = Clock::now();
  DistributedEstimate estimate =
      estimate_distributed(local, count, lo, hi, options, tiles, summary);
  const double estimate_s = seconds_since(start);
  local.positions = {};
  local.normals = {};

  // The summary's per-point sigma, on rank 0.
  NoiseEstimate& whole = estimate.whole;
  if (summary) {
    std::string mine;
    ByteWriter(mine).put_array(estimate.sigma.data(), estimate.sigma.size());
    const std::vector<std::string> parts = gather(mine, 0);
    if (root) {
      whole.sigma.resize(count);
      std::uint64_t at = 0;
      for (const std::string& part : parts) {
        ByteReader(part).get_array(whole.sigma.data() + at, part.size() / sizeof(double));
        at += part.size() / sizeof(double);
      }
    }
  }

  start = Clock::now();
  // A LAS header holds the bounds and return counts of all records: each rank tallies its own
  // range, and every rank folds the tallies in rank order (ranges are in rank order).
  io::StreamOutputOptions output_options;
  output_options.lattice = options.method == NoiseMethod::vb;
  output_options.quality = args.quality;
  const std::uint64_t end = share_begin(count, ranks(), rank() + 1);
  std::string mine;
  collective_step([&] {
    mine = io::output_bounds_tally(*stream, args.output, output_options, local.begin, end);
  });
  const std::vector<std::string> bounds = all_gather(mine);
  collective_step([&] {
    mine = io::output_returns_tally(*stream, args.output, output_options, bounds, local.begin, end);
  });
  const std::vector<std::string> returns = all_gather(mine);
  std::optional<io::StreamOutputLayout> layout;
  collective_step([&] {
    layout.emplace(io::stream_output_layout(*stream, args.output, output_options, bounds, returns));
  });
  write_output(args.output, *stream, *layout, local.begin, estimate.sigma, estimate.lattice);
  const double write_s = seconds_since(start);
  if (!summary) return;

  SummaryContext context{args.input, args.output, args.method, args.k, count,
                         count,      read_s,      write_s,     {}};
  if (estimate.tiles > 1) whole.times.fits = estimate_s;  // the tiled run's stages are one
  collective_step([&] {
    if (!root) return;
    context.point_source_id = point_source_ids(*stream);
    if (!args.json.empty()) {
      io::write_file_atomically(args.json, {summary_json(whole, context), "\n"});
    }
  });
  if (root && !args.quiet) {
    fmt::print("{}", summary_text(whole, context));
    std::fflush(stdout);
  }
}

}  // namespace

int run_mpi_estimate(const cli::EstimateArgs& args) {
  EstimateOptions options;
  TileOptions tiles;
  if (const std::string error = cli::parse_estimate_args(args, options, tiles); !error.empty()) {
    return usage_error(error);
  }
  const std::string extension = lower_extension(args.output);
  if (extension != ".ply" && extension != ".las") {
    return usage_error("-o must name a .ply or .las file, not '" + args.output + "'");
  }
  if (!args.classes.empty()) {
    return usage_error("--classes is not supported across ranks (use vbnoise estimate)");
  }
  if (!args.fits_csv.empty()) {
    return usage_error("--fits is not supported across ranks (use vbnoise estimate)");
  }
  try {
    run(args, options, tiles);
  } catch (const StepFailed& failed) {
    return failed.exit_code;
  }
  return cli::kExitOk;
}

}  // namespace vbnoise::mpi
