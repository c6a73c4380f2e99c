#include "vbnoise/tile_fits.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vbnoise/point_index.hpp"

namespace vbnoise {

GlobalFrame global_frame(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::uint64_t count,
                         int k) {
  GlobalFrame frame;
  frame.middle = 0.5 * (lo + hi);
  frame.extent = hi - lo;
  frame.count = count;
  const Eigen::Vector3d& e = frame.extent;
  const double largest = e.maxCoeff();
  const double area = (2.0 / 3.0) * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
  const double n = std::max<double>(1.0, double(count));
  // The k-nearest radius of points spread evenly over the area (or along the line).
  double radius = area > 0.0 ? std::sqrt(k * area / (std::numbers::pi * n)) : 0.5 * k * largest / n;
  // Bound the grid's resolution so that integer cell keys stay small whatever the data.
  radius = std::max(radius, largest * 1e-9);
  if (!(radius > 0.0)) radius = 1.0;  // every point coincides: one cell
  frame.radius = radius;
  frame.cell = 0.8 * radius;
  // Distances are at most sqrt(3) largest < 2^(e + 1); 2^62 units per 2^e leave room for 2^40
  // points in 128 bits.
  frame.unit = largest > 0.0 ? std::ldexp(1.0, std::ilogb(largest) - 62) : 1.0;
  return frame;
}

namespace {

/// Nearest-neighbour distances of the core points, summed exactly.
SpacingSum core_spacing(const PointIndex& index, const TilePoints& tile, double unit,
                        tbb::task_arena& arena, std::size_t& escaped) {
  const auto points = index.points();
  struct Partial {
    SpacingSum sum;
    std::size_t escaped = 0;
  };
  const Partial total = arena.execute([&] {
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, points.size(), 1024), Partial{},
        [&](const tbb::blocked_range<std::size_t>& range, Partial partial) {
          std::vector<std::uint32_t> indices;
          std::vector<double> distances;
          for (std::size_t i = range.begin(); i != range.end(); ++i) {
            if (!tile.core[i]) continue;
            index.k_nearest(points[i], 2, indices, distances);
            const double distance = std::sqrt(distances.back());
            if (!tile.loaded.holds_ball(points[i], distance)) ++partial.escaped;
            partial.sum.units += static_cast<__int128>(std::llround(distance / unit));
            ++partial.sum.count;
          }
          return partial;
        },
        [](Partial a, const Partial& b) {
          a.sum.add(b.sum);
          a.escaped += b.escaped;
          return a;
        });
  });
  escaped += total.escaped;
  return total.sum;
}

/// The paper's sweeps over the core points (vb): tile borders change which points become
/// centres, so vb is not tiling-exact (docs/method-notes.md, "Tiles").
Schedule sweep_core(const PointIndex& index, const TilePoints& tile,
                    std::span<const Eigen::Vector3d> normals, const EstimateOptions& options,
                    bool& cancelled) {
  ScheduleOptions schedule_options;
  schedule_options.input = {options.k, options.sheet_gap};
  schedule_options.lmax_step = options.lmax_step;
  schedule_options.candidates = tile.core;
  ScheduleProgress progress;
  if (options.progress) {
    progress = [&](double fraction) { return options.progress("schedule", fraction); };
  }
  Schedule schedule =
      schedule_fits(index, normals, schedule_options, progress, cancelled, options.threads);
  const auto points = index.points();
  for (const FitInput& input : schedule.fits) {
    if (!tile.loaded.holds_ball(points[input.centre], std::numbers::sqrt3 * input.radius)) {
      ++schedule.escaped;
    }
  }
  return schedule;
}

Schedule grid_core(const PointIndex& index, const TilePoints& tile, const GlobalFrame& frame,
                   std::span<const Eigen::Vector3d> normals, const EstimateOptions& options,
                   bool& cancelled) {
  GridScheduleOptions grid;
  grid.input = {options.k, options.sheet_gap};
  grid.cell = frame.cell;
  ScheduleProgress progress;
  if (options.progress) {
    progress = [&](double fraction) { return options.progress("schedule", fraction); };
  }
  return grid_schedule(index, normals, grid, tile.core, tile.loaded, progress, cancelled,
                       options.threads);
}

}  // namespace

TileFits tile_fits(const TilePoints& tile, const GlobalFrame& frame,
                   const EstimateOptions& options) {
  TileFits result;
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  const PointIndex index(tile.positions);
  result.spacing = core_spacing(index, tile, frame.unit, arena, result.escaped);
  if (!is_scheduled(options.method)) {
    std::size_t escaped = 0;
    result.peer_sigma = peer_noise_sigma(index, options.k, options.method, options.threads,
                                         tile.core, tile.loaded, escaped);
    result.escaped += escaped;
    return result;
  }
  // The peers always take PCA planes; only the scheduled fits (diff, vb) use given normals.
  result.normals_given = !tile.normals.empty() && options.normals != NormalSource::pca;
  const std::span<const Eigen::Vector3d> normals =
      result.normals_given ? std::span<const Eigen::Vector3d>(tile.normals)
                           : std::span<const Eigen::Vector3d>{};
  Schedule schedule = options.method == NoiseMethod::vb
                          ? sweep_core(index, tile, normals, options, result.cancelled)
                          : grid_core(index, tile, frame, normals, options, result.cancelled);
  result.escaped += schedule.escaped;
  if (result.cancelled) return result;
  result.cancelled = !run_fits(tile.positions, schedule.fits, options, result.records);
  result.inputs = std::move(schedule.fits);
  if (options.method == NoiseMethod::vb) {
    // Merge order is centre order in every tile (the sweeps' own order is not tile-wide).
    std::vector<std::size_t> order(result.inputs.size());
    for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return result.inputs[a].centre < result.inputs[b].centre;
    });
    std::vector<FitInput> inputs(order.size());
    std::vector<FitRecord> records(order.size());
    for (std::size_t j = 0; j < order.size(); ++j) {
      inputs[j] = std::move(result.inputs[order[j]]);
      records[j] = result.records[order[j]];
    }
    result.inputs = std::move(inputs);
    result.records = std::move(records);
  }
  return result;
}

std::vector<SharedFit> exported_fits(const TilePoints& tile, const TileFits& fits) {
  std::vector<SharedFit> shared;
  for (std::size_t j = 0; j < fits.inputs.size(); ++j) {
    const FitInput& input = fits.inputs[j];
    SharedFit fit;
    for (std::uint32_t i : input.members) {
      if (!tile.core[i]) fit.members.push_back(tile.ids[i]);
    }
    if (fit.members.empty()) continue;
    std::sort(fit.members.begin(), fit.members.end());
    const FitRecord& record = fits.records[j];
    fit.centre_id = tile.ids[input.centre];
    fit.centre = tile.positions[input.centre];
    fit.radius = record.radius;
    fit.sigma = record.sigma;
    fit.m = record.m;
    fit.status = record.status;
    shared.push_back(std::move(fit));
  }
  return shared;
}

namespace {

/// Running sums of one core point.
struct Accumulator {
  double sigma = 0.0;
  double lattice = 0.0;
  double weight = 0.0;
  double coverage = 0.0;
  void add(double phi, FitStatus status, double sigma_fit, double m) {
    coverage += phi;
    if (status != FitStatus::ok) return;
    sigma += phi * sigma_fit;  // Eq. 27-29
    lattice += phi * m;
    weight += phi;
  }
};

TileResult peer_result(const TilePoints& tile, const TileFits& fits) {
  TileResult result;
  for (std::size_t i = 0; i < tile.ids.size(); ++i) {
    if (!tile.core[i]) continue;
    result.ids.push_back(tile.ids[i]);
    result.sigma.push_back(fits.peer_sigma[i]);
  }
  return result;
}

}  // namespace

TileResult merge_tile(const TilePoints& tile, const TileFits& fits,
                      std::span<const SharedFit> imported, const EstimateOptions& options) {
  if (!is_scheduled(options.method)) return peer_result(tile, fits);
  const auto& points = tile.positions;
  std::vector<Accumulator> sums(points.size());
  std::vector<const SharedFit*> others;
  others.reserve(imported.size());
  for (const SharedFit& fit : imported) others.push_back(&fit);
  std::sort(others.begin(), others.end(),
            [](const SharedFit* a, const SharedFit* b) { return a->centre_id < b->centre_id; });
  const auto add_own = [&](std::size_t j) {
    const FitInput& input = fits.inputs[j];
    const FitRecord& record = fits.records[j];
    const Eigen::Vector3d& centre = points[input.centre];
    for (std::uint32_t i : input.members) {
      if (!tile.core[i]) continue;
      sums[i].add(bell_weight((points[i] - centre).norm(), record.radius), record.status,
                  record.sigma, record.m);
    }
  };
  const auto add_other = [&](const SharedFit& fit) {
    for (std::uint64_t id : fit.members) {
      const auto at = std::lower_bound(tile.ids.begin(), tile.ids.end(), id);
      if (at == tile.ids.end() || *at != id) continue;
      const std::size_t i = static_cast<std::size_t>(at - tile.ids.begin());
      if (!tile.core[i]) continue;
      sums[i].add(bell_weight((points[i] - fit.centre).norm(), fit.radius), fit.status, fit.sigma,
                  fit.m);
    }
  };
  // Both lists by increasing centre id, merged: the whole cloud's order.
  std::size_t own = 0;
  std::size_t other = 0;
  while (own < fits.inputs.size() || other < others.size()) {
    const bool take_own =
        other == others.size() ||
        (own < fits.inputs.size() && tile.ids[fits.inputs[own].centre] < others[other]->centre_id);
    if (take_own) {
      add_own(own++);
    } else {
      add_other(*others[other++]);
    }
  }
  TileResult result;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!tile.core[i]) continue;
    const Accumulator& sum = sums[i];
    result.ids.push_back(tile.ids[i]);
    result.coverage.push_back(sum.coverage);
    const bool estimated = sum.weight > 0.0;
    result.sigma.push_back(estimated ? sum.sigma / sum.weight : nan);
    if (options.method == NoiseMethod::vb) {
      result.lattice.push_back(estimated ? sum.lattice / sum.weight : nan);
    }
    if (!estimated) ++result.without_estimate;
  }
  return result;
}

}  // namespace vbnoise
