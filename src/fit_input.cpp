#include "vbnoise/fit_input.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace vbnoise {

namespace {

/// Fewest points that count as a sheet of their own; smaller runs are outliers.
constexpr std::size_t kMinSheetPoints = 5;
/// Twice the factor by which the frame's neighbourhood grows per step (3: by half again).
constexpr std::size_t kGrowth = 3;

/// Indices of the square's points in the centre's sheet; `heights` sorted by z in place.
/// Indices of the points on the centre's sheet; `heights` is sorted by z in place.
/// The sheet is the run of sorted heights around the centre (z = 0) bounded by gaps larger
/// than max_gap. When that run holds fewer than kMinSheetPoints points the centre itself is an
/// outlier, and its run joins the neighbouring run across the smaller gap, until it is large
/// enough; a centre never ends up fitted alone.
/// Returns how many points lie below the sheet (the rest of those off it lie above).
std::size_t keep_centre_sheet(std::vector<std::pair<double, std::uint32_t>>& heights,
                              double max_gap, std::vector<std::uint32_t>& members) {
  std::sort(heights.begin(), heights.end());
  const std::size_t n = heights.size();
  members.clear();
  if (n == 0) return 0;
  const auto gap_above = [&](std::size_t i) { return heights[i + 1].first - heights[i].first; };
  // [lo, hi] positions; the centre is the first height >= 0 (its own height is exactly 0).
  std::size_t lo = static_cast<std::size_t>(
      std::lower_bound(heights.begin(), heights.end(), std::pair<double, std::uint32_t>{0.0, 0}) -
      heights.begin());
  std::size_t hi = lo;
  const auto extend = [&] {
    while (lo > 0 && gap_above(lo - 1) <= max_gap) --lo;
    while (hi + 1 < n && gap_above(hi) <= max_gap) ++hi;
  };
  extend();
  while (hi - lo + 1 < kMinSheetPoints && (lo > 0 || hi + 1 < n)) {
    const bool down = hi + 1 == n || (lo > 0 && gap_above(lo - 1) <= gap_above(hi));
    down ? --lo : ++hi;
    extend();
  }
  for (std::size_t i = lo; i <= hi; ++i) members.push_back(heights[i].second);
  return lo;
}

/// A run of heights with no gap above max_gap inside: its extent and how many points it holds.
struct HeightRun {
  double low = 0.0, high = 0.0;
  std::size_t count = 0;
};

/// The runs of `heights` (any order), in increasing height, found through bins of max_gap / 2:
/// two heights in one bin are less than max_gap apart, so a gap above max_gap lies between the
/// top of a bin and the bottom of the next non-empty one. O(n + bins), no sort. False (no runs)
/// when the bins would outnumber the points many times (then sort).
bool height_runs(std::span<const double> heights, double max_gap, std::vector<HeightRun>& runs) {
  struct Bin {
    double low, high;
    std::size_t count;
  };
  thread_local std::vector<Bin> bins;
  runs.clear();
  const auto [lo, hi] = std::minmax_element(heights.begin(), heights.end());
  const double width = 0.5 * max_gap;
  const double span = (*hi - *lo) / width;
  if (!(width > 0.0) || !(span < 4.0 * static_cast<double>(heights.size()) + 16.0)) return false;
  bins.assign(static_cast<std::size_t>(span) + 1, {std::numeric_limits<double>::infinity(),
                                                   -std::numeric_limits<double>::infinity(), 0});
  for (const double h : heights) {
    const auto b = std::min(bins.size() - 1, static_cast<std::size_t>((h - *lo) / width));
    bins[b] = {std::min(bins[b].low, h), std::max(bins[b].high, h), bins[b].count + 1};
  }
  for (const Bin& bin : bins) {
    if (bin.count == 0) continue;
    if (!runs.empty() && bin.low - runs.back().high <= max_gap) {
      runs.back().high = bin.high;
      runs.back().count += bin.count;
    } else {
      runs.push_back({bin.low, bin.high, bin.count});
    }
  }
  return true;
}

/// The neighbours of `neighbours` on the centre's sheet, heights measured along `normal`, in
/// the order of `neighbours`: the sheet of keep_centre_sheet, found without sorting. Returns
/// how many of them lie below the sheet.
std::size_t neighbours_on_sheet(std::span<const Eigen::Vector3d> points,
                                std::span<const std::uint32_t> neighbours,
                                const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                                double max_gap, FitInputScratch& scratch) {
  thread_local std::vector<double> heights;
  thread_local std::vector<HeightRun> runs;
  heights.clear();
  for (std::uint32_t i : neighbours) heights.push_back(normal.dot(points[i] - centre));
  if (!height_runs(heights, max_gap, runs)) {
    scratch.heights.clear();
    for (std::size_t j = 0; j < neighbours.size(); ++j) {
      scratch.heights.emplace_back(heights[j], neighbours[j]);
    }
    return keep_centre_sheet(scratch.heights, max_gap, scratch.sheet);
  }
  // The centre's run (the centre is among its nearest neighbours, at height 0: fit_input calls
  // this with r > 0, so fewer than k + 1 points coincide with it), then, with fewer than
  // kMinSheetPoints (the centre is an outlier), its neighbouring runs across the smaller gap,
  // as keep_centre_sheet joins them.
  std::size_t first = 0;
  while (runs[first].high < 0.0) ++first;
  std::size_t last = first;
  std::size_t count = runs[first].count;
  while (count < kMinSheetPoints && (first > 0 || last + 1 < runs.size())) {
    const bool down =
        last + 1 == runs.size() || (first > 0 && runs[first].low - runs[first - 1].high <=
                                                     runs[last + 1].low - runs[last].high);
    count += down ? runs[--first].count : runs[++last].count;
  }
  const double low = runs[first].low, high = runs[last].high;
  scratch.sheet.clear();
  std::size_t below = 0;
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    const double h = heights[j];
    if (h < low) {
      ++below;
    } else if (h <= high) {
      scratch.sheet.push_back(neighbours[j]);
    }
  }
  return below;
}

/// The frame at the centre from the neighbours of its own sheet.
/// The plain PCA of the k neighbours (the paper's frame) tilts when a second sheet lies within
/// r (the far side of a thin part), and a tilted frame can merge the sheets. So the frame
/// grows from the nearest neighbours, which lie on the centre's sheet: at each step kGrowth/2
/// times as many neighbours are seen in the current frame, the gap rule keeps those on the
/// centre's sheet, and their PCA is the next frame. On a single sheet the last step keeps all k
/// neighbours and the frame is the paper's plain PCA.
/// Points along sparse parallel lines (a profile scanner's, or a mesh's cross-sections) break
/// the growth: the nearest neighbours lie on the centre's line, their PCA takes the line's
/// plane for the tangent plane, and the neighbouring lines then lie off that "sheet", so the
/// frame never turns. The noise lies in the line's plane and reads as nothing. Lines off the
/// centre's "sheet" on both sides tell that case from a thin part, whose far side lies on one
/// side only: their plain PCA is the frame.
LocalFrame sheet_frame(std::span<const Eigen::Vector3d> points, const Eigen::Vector3d* normal,
                       std::uint32_t centre, const FitInputOptions& options, double r,
                       FitInputScratch& scratch) {
  const double max_gap = options.sheet_gap * r;
  const Eigen::Vector3d& p = points[centre];
  const std::span<const std::uint32_t> neighbours = scratch.knn_indices;
  if (normal != nullptr) return local_frame(points, neighbours, p, normal);
  constexpr std::size_t kMinSeed = 8;  // enough for a PCA plane through noisy points
  std::size_t count = std::min(neighbours.size(), std::max(kMinSeed, neighbours.size() / 16));
  // Only the normal matters while growing; the tangent axes come from the last sheet.
  Eigen::Vector3d growing_normal = pca_normal(points, neighbours.first(count), p);
  std::size_t below = 0;
  while (true) {
    count = std::min(neighbours.size(), count * kGrowth / 2);
    below =
        neighbours_on_sheet(points, neighbours.first(count), p, growing_normal, max_gap, scratch);
    if (count == neighbours.size()) break;
    growing_normal = pca_normal(points, scratch.sheet, p);
  }
  const std::size_t above = neighbours.size() - below - scratch.sheet.size();
  if (options.ladder_share > 0.0 &&
      static_cast<double>(std::min(below, above)) >= options.ladder_share * neighbours.size()) {
    return local_frame(points, neighbours, p, nullptr);
  }
  return local_frame(points, scratch.sheet, p, nullptr);
}

/// A split needs this many members, and leaves at least max(kMinSplitGroup, kMinSplitShare n)
/// of the n on each side: a few points off the surface are the trimming's business, not a sheet.
constexpr std::size_t kMinSplitMembers = 30;
constexpr std::size_t kMinSplitGroup = 10;
constexpr double kMinSplitShare = 0.1;
/// Sheets of more members are left whole, as diff thins them to 2048 points: a block of
/// duplicates makes one (sorting the heights of 10^6 of them cost seconds), and so does a fit
/// centred on an outlier, whose square spans many spacings of the surface.
constexpr std::size_t kMaxSplitMembers = 2048;
/// Rounds of splitting: the second can part a third sheet from the centre's.
constexpr int kSplitRounds = 2;

/// The heights of the points `local` (frame coordinates) about their least-squares quadric in
/// (x / r, y / r), in their order: the quadric follows a curved shell, so that a second wall
/// sits at a steady offset from it. `centre_height` is the centre's (the frame's origin). False
/// when the quadric is not well posed (points along a line).
bool heights_about_quadric(std::span<const Eigen::Vector3d> local, double r,
                           std::vector<double>& heights, double& centre_height) {
  using Terms = Eigen::Matrix<double, 6, 1>;
  const auto terms = [r](const Eigen::Vector3d& q) {
    const double u = q.x() / r, v = q.y() / r;
    return (Terms() << 1.0, u, v, u * u, u * v, v * v).finished();
  };
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Terms rhs = Terms::Zero();
  for (const Eigen::Vector3d& q : local) {
    const Terms t = terms(q);
    normal += t * t.transpose();
    rhs += t * q.z();
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> solver(normal);
  const auto pivots = solver.vectorD().cwiseAbs();
  if (solver.info() != Eigen::Success || !(pivots.minCoeff() > 1e-12 * pivots.maxCoeff())) {
    return false;
  }
  const Terms quadric = solver.solve(rhs);
  if (!quadric.allFinite()) return false;
  heights.clear();
  for (const Eigen::Vector3d& q : local) heights.push_back(q.z() - quadric.dot(terms(q)));
  centre_height = -quadric(0);
  return true;
}

/// The best cut of ascending heights in two groups: the one with the least within-group sum of
/// squares, each group at least max(kMinSplitGroup, kMinSplitShare n) long.
struct HeightCut {
  double level = 0.0;   // halfway between the two groups
  double within = 1.0;  // their within-group sum of squares over the total (1: no cut)
  double apart = 0.0;   // the distance between their mean heights
};

HeightCut best_cut(std::span<const double> sorted) {
  const std::size_t n = sorted.size();
  double sum = 0.0, squares = 0.0;
  for (const double h : sorted) {
    sum += h;
    squares += h * h;
  }
  const auto spread = [](double s, double q, std::size_t m) {  // sum of squares about the mean
    return q - s * s / static_cast<double>(m);
  };
  HeightCut cut;
  const double total = spread(sum, squares, n);
  if (!(total > 0.0)) return cut;
  const std::size_t least =
      std::max(kMinSplitGroup, static_cast<std::size_t>(kMinSplitShare * static_cast<double>(n)));
  double best = total, below = 0.0, below_squares = 0.0;
  std::size_t at = 0;
  double best_below = 0.0;
  for (std::size_t j = 0; j + least <= n; ++j) {
    if (j >= least) {  // the first j heights below the cut
      const double within =
          spread(below, below_squares, j) + spread(sum - below, squares - below_squares, n - j);
      if (within < best) {
        best = within;
        at = j;
        best_below = below;
      }
    }
    below += sorted[j];
    below_squares += sorted[j] * sorted[j];
  }
  if (at == 0) return cut;
  cut.level = 0.5 * (sorted[at - 1] + sorted[at]);
  cut.within = best / total;
  cut.apart =
      (sum - best_below) / static_cast<double>(n - at) - best_below / static_cast<double>(at);
  return cut;
}

/// Keeps, of `members`, the centre's group while their heights about a quadric fall in two
/// groups with a within-group sum of squares below `share` of the total and mean heights at
/// least `min_apart` apart (FitInputOptions::sheet_split). The order of the members (by height
/// in the frame) is kept.
void split_centre_sheet(std::span<const Eigen::Vector3d> points, const LocalFrame& frame, double r,
                        double share, double min_apart, std::vector<std::uint32_t>& members) {
  if (members.size() > kMaxSplitMembers) return;
  thread_local std::vector<Eigen::Vector3d> local;
  thread_local std::vector<double> heights, sorted;
  local.clear();
  for (const std::uint32_t i : members) local.push_back(frame.to_local(points[i]));
  for (int round = 0; round < kSplitRounds && members.size() >= kMinSplitMembers; ++round) {
    double centre_height = 0.0;
    if (!heights_about_quadric(local, r, heights, centre_height)) return;
    sorted.assign(heights.begin(), heights.end());
    std::sort(sorted.begin(), sorted.end());
    const HeightCut cut = best_cut(sorted);
    if (!(cut.within < share) || !(cut.apart >= min_apart)) return;
    const bool centre_below = centre_height < cut.level;
    std::size_t kept = 0;
    for (std::size_t k = 0; k < members.size(); ++k) {
      if ((heights[k] < cut.level) != centre_below) continue;
      members[kept] = members[k];
      local[kept] = local[k];
      ++kept;
    }
    members.resize(kept);
    local.resize(kept);
  }
}

}  // namespace

FitInput fit_input(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
                   std::uint32_t centre, const FitInputOptions& options, FitInputScratch& scratch) {
  const auto points = index.points();
  const Eigen::Vector3d& p = points[centre];
  FitInput input;
  input.centre = centre;
  index.k_nearest(p, options.k + 1, scratch.knn_indices, scratch.knn_squared_distances);
  input.radius = std::sqrt(scratch.knn_squared_distances.back());
  const double r = input.radius;
  if (!(r > 0.0)) {
    // k + 1 or more points at one position: no surface to fit (the fit reports
    // invalid_radius), but all of them are the fit's members, so that the schedule covers them.
    index.within_radius(p, 0.0, scratch.ball);
    for (const auto& match : scratch.ball) input.members.push_back(match.first);
    return input;
  }
  input.frame = sheet_frame(points, normals.empty() ? nullptr : &normals[centre], centre, options,
                            r, scratch);

  // The ball of radius sqrt(3) r holds the whole cube [-r, r]^3 of the frame.
  index.within_radius(p, std::numbers::sqrt3 * r, scratch.ball);
  scratch.heights.clear();
  for (const auto& [i, squared_distance] : scratch.ball) {
    const Eigen::Vector3d q = input.frame.to_local(points[i]);
    if (std::abs(q.x()) <= r && std::abs(q.y()) <= r && std::abs(q.z()) <= r) {
      scratch.heights.emplace_back(q.z(), i);
    }
  }
  keep_centre_sheet(scratch.heights, options.sheet_gap * r, input.members);
  if (options.sheet_split > 0.0) {
    // Walls nearer than the gap rule's own step stay one sheet: scans merged with a small
    // registration offset are one surface (the merged bunny: 24,906 fits with this bound,
    // 37,204 without it, 21,155 with no split).
    split_centre_sheet(points, input.frame, r, options.sheet_split, options.sheet_gap * r,
                       input.members);
  }
  return input;
}

double bell_weight(double distance, double radius) {
  if (distance <= 0.0) return 1.0;  // also when r = 0 (k + 1 coincident points): no NaN
  const double s = 2.0 * distance / radius;
  if (s < 1.0) return (4.0 - 6.0 * s * s + 3.0 * s * s * s) / 4.0;
  if (s < 2.0) return (2.0 - s) * (2.0 - s) * (2.0 - s) / 4.0;
  return 0.0;
}

void local_coordinates(std::span<const Eigen::Vector3d> points, const FitInput& input,
                       std::vector<Eigen::Vector3d>& local) {
  local.clear();
  for (std::uint32_t i : input.members) local.push_back(input.frame.to_local(points[i]));
}

}  // namespace vbnoise
