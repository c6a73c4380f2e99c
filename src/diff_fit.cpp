#include "vbnoise/diff_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include "vbnoise/fit_input.hpp"
#include "vbnoise/surface_trend.hpp"

namespace vbnoise {

namespace {

/// Pivots of X^T X below this fraction of the largest mean a footprint too thin to fit.
constexpr double kMinPivot = 1e-9;
/// The footprint of a prediction must be an area, not a curve: the spread of its candidates'
/// (x, y) across their main direction must be at least this fraction of the spread along it.
/// A mesh sliced into rows (CAD exports, scan lines) otherwise puts all ten nearest points on
/// one row, whose plane through q is the row's own and predicts q exactly, noise included.
constexpr double kMinAspect = 0.1;
/// Candidates are doubled at most this many times to reach an areal footprint.
constexpr int kMaxDoublings = 3;
/// Members of one neighbourhood at most; more are thinned to this many, evenly in their order.
/// Real neighbourhoods hold a few hundred (476 at most on the merged bunny); thousands come only
/// from a block of duplicates, whose one grid cell every search would visit whole.
constexpr std::size_t kMaxMembers = 2048;
/// A detrended prediction whose trend took more than 1 - this of its noise variance (a trend
/// of nearly as many terms as points) measures too little: its raw one stands in.
constexpr double kMinNoiseLeft = 0.1;
/// Fixed-point updates of the trimmed mean at most; it settles in a handful.
constexpr int kMaxTrimIterations = 50;

using Candidate = std::pair<double, int>;  // (squared tangential distance, index)

/// The members bucketed in a uniform grid over their (x, y) box, to search tangential
/// neighbours ring by ring: a sweep in x alone visits whole scan lines when they run along x.
struct Grid {
  double x0 = 0.0, y0 = 0.0, cell = 1.0;  // lower corner and cell side
  int columns = 1, rows = 1;
  std::vector<int> start;    // members of cell c: order[start[c] .. start[c + 1])
  std::vector<int> order;    // member indices grouped by cell
  std::vector<int> column;   // cell column of each member
  std::vector<int> row;      // cell row of each member
  std::vector<double> x, y;  // (x, y) of order[k] at k: the search reads them contiguously
  std::vector<int> twins;    // distinct heights at exactly its (x, y), its own included (1
                             // outside cells of more than kCrowdedCell members, not counted
                             // there; exact duplicates count once: mask_repeats leaves them
                             // out of the candidates)
};

/// Cells of more members than this count their twins. predict() skips members with at least
/// neighbours << kMaxDoublings >= 3 * 8 twins, which always lie in such a cell.
constexpr int kCrowdedCell = 16;
static_assert((3 << kMaxDoublings) > kCrowdedCell, "twins to skip must lie in counted cells");

/// Counts, in each crowded cell, the distinct heights of the members at each member's (x, y).
void count_twins(std::span<const Eigen::Vector3d> points, Grid& g) {
  g.twins.assign(g.order.size(), 1);
  std::vector<int> run;
  for (std::size_t c = 0; c + 1 < g.start.size(); ++c) {
    if (g.start[c + 1] - g.start[c] <= kCrowdedCell) continue;
    run.resize(g.start[c + 1] - g.start[c]);
    for (std::size_t j = 0; j < run.size(); ++j) run[j] = g.start[c] + static_cast<int>(j);
    const auto z = [&](int k) { return points[g.order[k]].z(); };
    std::sort(run.begin(), run.end(), [&](int a, int b) {
      if (g.x[a] != g.x[b]) return g.x[a] < g.x[b];
      return g.y[a] != g.y[b] ? g.y[a] < g.y[b] : z(a) < z(b);
    });
    for (std::size_t first = 0; first < run.size();) {
      std::size_t last = first + 1;
      int heights = 1;
      for (; last < run.size() && g.x[run[last]] == g.x[run[first]] &&
             g.y[run[last]] == g.y[run[first]];
           ++last) {
        heights += z(run[last]) != z(run[last - 1]) ? 1 : 0;
      }
      for (std::size_t j = first; j < last; ++j) g.twins[g.order[run[j]]] = heights;
      first = last;
    }
  }
}

/// About four members a cell: the ten nearest then lie mostly within the 3 x 3 cells.
constexpr double kMembersPerCell = 4.0;

Grid bucket(std::span<const Eigen::Vector3d> points) {
  Grid g;
  const int n = static_cast<int>(points.size());
  double x1 = points[0].x(), y1 = points[0].y();
  g.x0 = x1;
  g.y0 = y1;
  for (const Eigen::Vector3d& p : points) {
    g.x0 = std::min(g.x0, p.x());
    g.y0 = std::min(g.y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
  // Cells of about kMembersPerCell members, but never more than n along a side: a footprint
  // that is (nearly) a line has almost no area, and its cells would be too many to count.
  const double width = x1 - g.x0, height = y1 - g.y0, longest = std::max(width, height);
  g.cell = std::max(std::sqrt(width * height * kMembersPerCell / n), longest / n);
  if (!(g.cell > 0.0)) g.cell = 1.0;  // every member at one (x, y): a single cell
  const auto cells_along = [&](double extent) {
    return static_cast<int>(std::min<double>(n, std::floor(extent / g.cell) + 1.0));
  };
  g.columns = cells_along(width);
  g.rows = cells_along(height);
  g.column.resize(n);
  g.row.resize(n);
  g.start.assign(static_cast<std::size_t>(g.columns) * g.rows + 1, 0);
  for (int i = 0; i < n; ++i) {
    g.column[i] = std::min(g.columns - 1, static_cast<int>((points[i].x() - g.x0) / g.cell));
    g.row[i] = std::min(g.rows - 1, static_cast<int>((points[i].y() - g.y0) / g.cell));
    ++g.start[g.row[i] * g.columns + g.column[i] + 1];
  }
  for (std::size_t c = 1; c < g.start.size(); ++c) g.start[c] += g.start[c - 1];
  g.order.resize(n);
  std::vector<int> next(g.start.begin(), g.start.end() - 1);
  for (int i = 0; i < n; ++i) g.order[next[g.row[i] * g.columns + g.column[i]]++] = i;
  g.x.resize(n);
  g.y.resize(n);
  for (int k = 0; k < n; ++k) {
    g.x[k] = points[g.order[k]].x();
    g.y[k] = points[g.order[k]].y();
  }
  count_twins(points, g);
  return g;
}

/// Marks in `mask` each member at the exact position of a member of lower index. A prediction's
/// candidates are then distinct positions: a duplicate of q predicted q exactly, and a doubled
/// candidate counted one noise twice (each point written twice had read 16% low, five times 0).
/// tangential_nearest also leaves out the one unmarked point at q's own position.
void mask_repeats(std::span<const Eigen::Vector3d> points, const Grid& g, std::vector<char>& mask) {
  std::vector<int> cell;
  const auto less = [&](int a, int b) {
    const Eigen::Vector3d &p = points[a], &q = points[b];
    if (p.x() != q.x()) return p.x() < q.x();
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return a < b;
  };
  for (std::size_t c = 0; c + 1 < g.start.size(); ++c) {
    if (g.start[c + 1] - g.start[c] < 2) continue;
    cell.assign(g.order.begin() + g.start[c], g.order.begin() + g.start[c + 1]);
    std::sort(cell.begin(), cell.end(), less);
    for (std::size_t j = 1; j < cell.size(); ++j) {
      if (points[cell[j]] == points[cell[j - 1]]) mask[cell[j]] = 1;
    }
  }
}

/// The members not excluded of the 3 x 3 cells around one cell, gathered contiguously: every
/// search from that cell's members starts with them, so they are read from the grid once per
/// cell instead of once per member.
struct Block {
  std::vector<double> x, y;
  std::vector<int> index;
};

void gather_block(const Grid& g, std::span<const char> excluded, int cx, int cy, Block& block) {
  block.x.clear();
  block.y.clear();
  block.index.clear();
  const int first = std::max(0, cx - 1), last = std::min(g.columns - 1, cx + 1);
  for (int row = std::max(0, cy - 1); row <= std::min(g.rows - 1, cy + 1); ++row) {
    // The three cells of a row are consecutive in the grid's order.
    for (int k = g.start[row * g.columns + first]; k < g.start[row * g.columns + last + 1]; ++k) {
      const int i = g.order[k];
      if (excluded[i]) continue;
      block.x.push_back(g.x[k]);
      block.y.push_back(g.y[k]);
      block.index.push_back(i);
    }
  }
}

/// The `count` points nearest to points[self] in (x, y), itself and the points marked in
/// `excluded` left out, ties by index (so the visiting order does not matter): the grid's
/// rings of cells around q's cell, until the ring's distance exceeds the count-th best.
/// Fewer when fewer are left. `block`, when given, holds rings 0 and 1 (gather_block of q's
/// cell, with the same `excluded`).
void tangential_nearest(std::span<const Eigen::Vector3d> points, const Grid& g,
                        std::span<const char> excluded, const Block* block, int self, int count,
                        std::vector<Candidate>& best) {
  best.clear();  // kept sorted, nearest first; its capacity is reused from call to call
  const Eigen::Vector3d& q = points[self];
  const auto full = [&] { return static_cast<int>(best.size()) == count; };
  const auto insert = [&](const Candidate& c) {
    std::size_t j = best.size();  // insertion from the back: most candidates go there or out
    if (full()) {
      if (!(c < best.back())) return;
      --j;
    } else {
      best.emplace_back();
    }
    for (; j > 0 && c < best[j - 1]; --j) best[j] = best[j - 1];
    best[j] = c;
  };
  const auto offer = [&](int k) {
    const int i = g.order[k];
    if (i == self || excluded[i]) return;
    const double dx = g.x[k] - q.x(), dy = g.y[k] - q.y();
    if (dx == 0.0 && dy == 0.0 && points[i].z() == q.z()) return;  // q's twin (mask_repeats)
    insert({dx * dx + dy * dy, i});
  };
  const auto visit = [&](int column, int row) {
    if (column < 0 || row < 0 || column >= g.columns || row >= g.rows) return;
    const int c = row * g.columns + column;
    for (int k = g.start[c]; k < g.start[c + 1]; ++k) offer(k);
  };
  const int cx = g.column[self], cy = g.row[self];
  // q's offsets from the lower and upper sides of its own cell: with them, the distance from q
  // to any cell is known without visiting it.
  // Computed as the cells were assigned, relative to the grid's corner: the rounding is then
  // relative to the footprint, not to its distance from the origin.
  const double below_x = (q.x() - g.x0) - cx * g.cell, below_y = (q.y() - g.y0) - cy * g.cell;
  const double above_x = g.cell - below_x, above_y = g.cell - below_y;
  // Shortened by a hair, so that rounding in the cell of a point never prunes it wrongly.
  const double margin = 1e-9 * g.cell;
  const auto gap = [&](int d, double below, double above) {
    if (d == 0) return 0.0;
    const double whole = d > 0 ? above + (d - 1) * g.cell : below + (-d - 1) * g.cell;
    return std::max(0.0, whole - margin);
  };
  // A cell all of whose points are farther than the count-th best cannot improve it (a point
  // at the same distance and a lower index could, hence the strict comparison).
  const auto visit_near = [&](int dx, int dy) {
    if (full()) {
      const double gx = gap(dx, below_x, above_x), gy = gap(dy, below_y, above_y);
      if (gx * gx + gy * gy > best.back().first) return;
    }
    visit(cx + dx, cy + dy);
  };
  int first_ring = 0;
  if (block != nullptr) {  // rings 0 and 1, gathered: every point offered, none skipped
    for (std::size_t j = 0; j < block->index.size(); ++j) {
      const int i = block->index[j];
      if (i == self) continue;
      const double dx = block->x[j] - q.x(), dy = block->y[j] - q.y();
      if (dx == 0.0 && dy == 0.0 && points[i].z() == q.z()) continue;  // q's twin
      insert({dx * dx + dy * dy, i});
    }
    first_ring = 2;
  }
  const int rings = std::max(g.columns, g.rows);
  for (int ring = first_ring; ring < rings; ++ring) {
    // A point of this ring or beyond is more than ring - 1 whole cells away in x or in y.
    const double reach = (ring - 1) * g.cell;
    if (ring > 1 && full() && reach * reach > best.back().first) break;
    if (ring == 0) {
      visit(cx, cy);
      continue;
    }
    // From the middles of the ring's four sides out to its corners, nearest cells first: the
    // list fills with near points early, and the farther cells are then mostly skipped.
    for (int d = 0; d <= ring; ++d) {
      for (const int side : {-ring, ring}) {
        visit_near(d, side);
        if (d != 0) visit_near(-d, side);
        if (d == ring) continue;  // the corners are in the rows
        visit_near(side, d);
        if (d != 0) visit_near(side, -d);
      }
    }
  }
}

/// True when the candidates' (x, y) about q span an area (aspect >= kMinAspect).
bool areal(std::span<const Eigen::Vector3d> points, int self, std::span<const Candidate> best) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Candidate& c : best) mean += (points[c.second] - points[self]).head<2>();
  mean /= static_cast<double>(best.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const Candidate& c : best) {
    const Eigen::Vector2d offset = (points[c.second] - points[self]).head<2>() - mean;
    scatter += offset * offset.transpose();
  }
  const double trace = scatter.trace();
  const double det = scatter(0, 0) * scatter(1, 1) - scatter(0, 1) * scatter(1, 0);
  // Eigenvalues l1 <= l2 of the 2 x 2 scatter; l1 / l2 >= aspect^2.
  const double root = std::sqrt(std::max(0.0, trace * trace / 4.0 - det));
  const double l1 = trace / 2.0 - root, l2 = trace / 2.0 + root;
  return l2 > 0.0 && l1 >= kMinAspect * kMinAspect * l2;
}

/// The polynomial terms in (u, v), constant first: degree 1 (3 terms) or 2 (6 terms).
template <int Terms>
Eigen::Matrix<double, Terms, 1> terms(double u, double v) {
  Eigen::Matrix<double, Terms, 1> t;
  if constexpr (Terms == 3) {
    t << 1.0, u, v;
  } else {
    t << 1.0, u, v, u * u, u * v, v * v;
  }
  return t;
}

/// normal += t t^T on the lower triangle, the products Eigen's rankUpdate forms, without the
/// overhead of its general kernel, which took a twentieth of the run on 3 x 3 matrices. (The
/// same bits as rankUpdate's on the project's build, x86-64 without FMA; a target with fused
/// multiply-add may round either differently.)
template <int Terms>
void add_outer_product(Eigen::Matrix<double, Terms, Terms>& normal,
                       const Eigen::Matrix<double, Terms, 1>& t) {
  for (int column = 0; column < Terms; ++column) {
    for (int row = column; row < Terms; ++row) normal(row, column) += t(column) * t(row);
  }
}

/// The two pseudo-residuals of one point: of the heights as they are, and of the heights
/// minus the fit's trend (surface_trend).
struct PseudoResiduals {
  double raw = std::numeric_limits<double>::quiet_NaN();
  double detrended = std::numeric_limits<double>::quiet_NaN();
};

/// The share of the detrended prediction error's noise variance that the trend took: the error
/// is sum_j c_j z_j - z_q over the candidates j, with c_j = w^T t_j (t_j: candidate j's terms
/// at `scale`, w the first column of (X^T X)^-1).
template <int Terms>
double trend_share(const SurfaceTrend& trend, std::span<const Eigen::Vector3d> points, int self,
                   std::span<const Candidate> candidates, double scale,
                   const Eigen::Matrix<double, Terms, 1>& w) {
  TrendTerms g{};
  const Eigen::Vector3d& q = points[self];
  for (const Candidate& c : candidates) {
    const Eigen::Vector3d& p = points[c.second];
    const double coefficient =
        w.dot(terms<Terms>((p.x() - q.x()) * scale, (p.y() - q.y()) * scale));
    add_trend_terms(trend, p, coefficient, g);
  }
  add_trend_terms(trend, q, -1.0, g);
  return absorbed_variance(trend, g);
}

/// The pseudo-residuals of point `self` predicted from `candidates`: (z_q - a)^2 / (1 + h) /
/// (1 + |grad|^2), where a is the polynomial's value at q, h its leverage there and grad the
/// slope of the surface at q. Noise along the normal of a surface tilted by theta in the frame
/// reads 1 / cos theta larger in z; dividing by 1 + |grad|^2 = 1 / cos^2 theta measures it
/// along the normal again. Detrended, z_q - a is a combination of z - T, with T = P z the
/// trend: its noise variance is sigma^2 (1 + h - the share that T took, absorbed_variance),
/// which the denominator then uses (NaN where less than kMinNoiseLeft of it is left). NaN when
/// the candidates' footprint cannot carry the polynomial. `trend` holds the fit's trend
/// (surface_trend), or null for no detrending, and `slope_squared` its quadric's |grad|^2 at every
/// point (the slope of a few noisy neighbours would be mostly noise), or is empty.
template <int Terms>
PseudoResiduals pseudo_residuals(std::span<const Eigen::Vector3d> points, const SurfaceTrend* trend,
                                 std::span<const double> slope_squared, int self,
                                 std::span<const Candidate> candidates) {
  PseudoResiduals result;
  const Eigen::Vector3d& q = points[self];
  double spread = 0.0;
  for (const Candidate& c : candidates) spread = std::max(spread, c.first);
  if (!(spread > 0.0)) return result;
  // Offsets scaled to about [-1, 1] keep X^T X well conditioned; the leverage of the constant
  // term and the prediction do not depend on this scale.
  const double scale = 1.0 / std::sqrt(spread);
  using Matrix = Eigen::Matrix<double, Terms, Terms>;
  using Vector = Eigen::Matrix<double, Terms, 1>;
  Matrix normal = Matrix::Zero();
  Vector rhs = Vector::Zero(), rhs_detrended = Vector::Zero();
  for (const Candidate& c : candidates) {
    const Eigen::Vector3d& p = points[c.second];
    const Vector t = terms<Terms>((p.x() - q.x()) * scale, (p.y() - q.y()) * scale);
    add_outer_product<Terms>(normal, t);
    rhs += t * (p.z() - q.z());  // heights relative to z_q: the prediction is then the error
    if (trend) {
      rhs_detrended += t * (p.z() - trend->height[c.second] - q.z() + trend->height[self]);
    }
  }
  // Only the first row of (X^T X)^-1 is needed: w = (X^T X)^-1 e_0 gives the leverage w_0
  // and the prediction w^T X^T z.
  const Matrix full = normal.template selfadjointView<Eigen::Lower>();
  Vector w;
  if constexpr (Terms == 3) {
    // The 3 x 3 inverse by cofactors; a footprint too thin shows as a small determinant
    // against the product of the diagonal (1 for orthogonal terms, 0 for collinear points).
    const double det = full.determinant();
    if (!(det > kMinPivot * full(0, 0) * full(1, 1) * full(2, 2))) return result;
    w = full.inverse().col(0);
  } else {
    const Eigen::LDLT<Matrix> solver(full);
    const auto pivots = solver.vectorD().cwiseAbs();
    if (solver.info() != Eigen::Success || !(pivots.minCoeff() > kMinPivot * pivots.maxCoeff())) {
      return result;
    }
    w = solver.solve(Vector::Unit(0));
  }
  const double tilt = slope_squared.empty() ? 0.0 : slope_squared[self];
  const double denominator = (1.0 + w(0)) * (1.0 + tilt);
  const double error = w.dot(rhs);
  result.raw = error * error / denominator;
  if (trend) {
    const double detrended_error = w.dot(rhs_detrended);
    const double left = 1.0 + w(0) - trend_share(*trend, points, self, candidates, scale, w);
    if (left > kMinNoiseLeft * (1.0 + w(0))) {
      result.detrended = detrended_error * detrended_error / (left * (1.0 + tilt));
    }
  }
  return result;
}

struct Weighted {
  double value;   // pseudo-residual
  double weight;  // bell weight of its member
};

/// E[Z^2 | |Z| <= c] for a standard normal Z: what a mean trimmed at c^2 sigma^2 reads.
double trimmed_chi2_mean(double c) {
  const double density = std::exp(-0.5 * c * c) / std::sqrt(2.0 * std::numbers::pi);
  return 1.0 - 2.0 * c * density / std::erf(c / std::numbers::sqrt2);
}

/// The median of chi2_1: a weighted median of pseudo-residuals divided by it estimates sigma^2.
constexpr double kChi2Median = 0.454936423119572;

/// The values sorted, with running sums of their weights and weighted values: the weighted
/// median and every trimmed mean then cost a binary search, not a pass over the values.
struct SortedResiduals {
  std::vector<double> value;     // ascending
  std::vector<double> weight;    // weight[j]: sum of the weights of value[0 .. j)
  std::vector<double> weighted;  // weighted[j]: sum of weight * value over value[0 .. j)
};

SortedResiduals sorted_residuals(std::span<const Weighted> residuals) {
  std::vector<Weighted> sorted(residuals.begin(), residuals.end());
  // Ties by weight, so that the order (and the running sums' rounding) is the values' own.
  std::sort(sorted.begin(), sorted.end(), [](const Weighted& a, const Weighted& b) {
    return a.value != b.value ? a.value < b.value : a.weight < b.weight;
  });
  SortedResiduals s;
  s.value.reserve(sorted.size());
  s.weight.assign(1, 0.0);
  s.weighted.assign(1, 0.0);
  for (const Weighted& r : sorted) {
    s.value.push_back(r.value);
    s.weight.push_back(s.weight.back() + r.weight);
    s.weighted.push_back(s.weighted.back() + r.weight * r.value);
  }
  return s;
}

/// The weighted median: the first value at which the running weight reaches half the total.
double weighted_median(const SortedResiduals& s) {
  const double half = 0.5 * s.weight.back();
  const auto at = std::lower_bound(s.weight.begin() + 1, s.weight.end(), half);
  const std::size_t j = static_cast<std::size_t>(at - s.weight.begin());
  return s.value[std::min(j, s.value.size()) - 1];
}

/// The mean of the values <= trim^2 variance, corrected for the trimming, iterated to its fixed
/// point from the median's estimate. A wild point also spoils the predictions of the points it
/// helps predict, so the plain mean can start far too high, where trimming would keep
/// everything; the median cannot be dragged up by less than half the values.
/// `mean` is the plain mean, kept when the median is 0 (most predictions exact).
double trimmed_variance(std::span<const Weighted> residuals, double mean, double trim) {
  const SortedResiduals s = sorted_residuals(residuals);
  double variance = weighted_median(s) / kChi2Median;
  if (!(variance > 0.0)) return mean;
  const double consistency = trimmed_chi2_mean(trim);
  for (int iteration = 0; iteration < kMaxTrimIterations; ++iteration) {
    // The values kept: value[0 .. kept).
    const std::size_t kept = static_cast<std::size_t>(
        std::upper_bound(s.value.begin(), s.value.end(), trim * trim * variance) - s.value.begin());
    if (!(s.weight[kept] > 0.0)) break;
    const double next = s.weighted[kept] / s.weight[kept] / consistency;
    const bool settled = std::abs(next - variance) <= 1e-12 * variance;
    variance = next;
    if (settled) break;
  }
  return variance;
}

/// The bell-weighted mean of the values, then trimmed when `trim` > 0.
double pooled_variance(std::span<const Weighted> residuals, double trim) {
  double weighted = 0.0, weight = 0.0;
  for (const Weighted& r : residuals) {
    weighted += r.weight * r.value;
    weight += r.weight;
  }
  const double variance = weighted / weight;
  if (trim > 0.0 && variance > 0.0) return trimmed_variance(residuals, variance, trim);
  return variance;
}

/// What every prediction of one neighbourhood shares.
struct Predictions {
  std::span<const Eigen::Vector3d> points;  // local coordinates
  Grid grid;                                // the points by cell, for the neighbour search
  const SurfaceTrend* trend;                // the fit's trend, or null (no detrending)
  std::span<const double> slope_squared;    // the trend's |grad|^2 per point
  int neighbours;                           // s
  int terms;                                // 3 (plane) or 6 (quadric)
  double weight_radius;                     // support of the pooling bell, input units
};

/// The pseudo-residuals of every point with a well-posed prediction, with their bell weights.
struct Residuals {
  std::vector<Weighted> raw, detrended;  // detrended empty without detrending
};

/// One member's prediction: its pseudo-residuals.
struct Prediction {
  PseudoResiduals e;  // NaN raw when not well posed
};

/// The prediction of member `self` from its nearest members not `excluded`.
void predict(const Predictions& c, std::span<const char> excluded, const Block& block, int self,
             std::vector<Candidate>& candidates, Prediction& out) {
  out.e = {};
  // With more heights at q's (x, y) than the widest search takes, every candidate would sit
  // there: never an area, so no prediction. Skipping the searches gives the same result, and
  // keeps a column of points from costing its size squared. q's exact copies count once:
  // mask_repeats leaves them out, so q is predicted from the points around it, and its searches
  // pass over their marks (at most kMaxMembers of them, after thinning).
  if (c.grid.twins[self] - 1 >= (c.neighbours << kMaxDoublings)) return;
  int count = c.neighbours;
  tangential_nearest(c.points, c.grid, excluded, &block, self, count, candidates);
  for (int doubling = 0; doubling < kMaxDoublings && static_cast<int>(candidates.size()) == count &&
                         !areal(c.points, self, candidates);
       ++doubling) {
    count *= 2;
    tangential_nearest(c.points, c.grid, excluded, nullptr, self, count, candidates);
  }
  if (static_cast<int>(candidates.size()) < c.neighbours || !areal(c.points, self, candidates)) {
    return;
  }
  out.e = c.terms == 6 ? pseudo_residuals<6>(c.points, c.trend, c.slope_squared, self, candidates)
                       : pseudo_residuals<3>(c.points, c.trend, c.slope_squared, self, candidates);
}

/// The variance of the raw heights, or of the detrended ones when that is lower.
double pooled(const Residuals& e, double trim) {
  const double raw = pooled_variance(e.raw, trim);
  return e.detrended.empty() ? raw : std::min(raw, pooled_variance(e.detrended, trim));
}

}  // namespace

FitStatus neighbourhood_status(std::span<const Eigen::Vector3d> points, double r,
                               const DiffOptions& options) {
  if (!(r > 0.0) || !std::isfinite(r)) return FitStatus::invalid_radius;
  const int neighbours = std::max(options.neighbours, options.degree >= 2 ? 6 : 3);
  if (static_cast<int>(points.size()) < neighbours + 1) return FitStatus::too_few_points;
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) return FitStatus::non_finite_input;
  }
  return FitStatus::ok;
}

void predict_members(std::span<const Eigen::Vector3d> points, double r, const DiffOptions& options,
                     std::span<const int> selected, std::span<const char> excluded,
                     std::span<MemberResiduals> out, std::span<double> reach, bool repeats) {
  for (MemberResiduals& e : out) e = {};
  for (double& r2 : reach) r2 = -1.0;
  if (neighbourhood_status(points, r, options) != FitStatus::ok) return;
  const int terms = options.degree >= 2 ? 6 : 3;
  const int neighbours = std::max(options.neighbours, terms);
  // A block of duplicates: thinned as fit_differences thins; a selected point thinned away
  // gets no prediction.
  std::vector<Eigen::Vector3d> thinned;
  std::vector<int> position(points.size(), -1);
  if (points.size() > kMaxMembers) {
    for (std::size_t i = 0; i < kMaxMembers; ++i) {
      const std::size_t kept = i * points.size() / kMaxMembers;
      position[kept] = static_cast<int>(i);
      thinned.push_back(points[kept]);
    }
    points = thinned;
  } else {
    for (std::size_t i = 0; i < points.size(); ++i) position[i] = static_cast<int>(i);
  }
  std::vector<char> mask(points.size(), 0);
  if (!excluded.empty()) {
    for (std::size_t i = 0; i < position.size(); ++i) {
      if (excluded[i] && position[i] >= 0) mask[position[i]] = 1;
    }
  }
  const SurfaceTrend trend = surface_trend(points, r);
  const Predictions context{points,
                            bucket(points),
                            options.detrend && trend.degree > 0 ? &trend : nullptr,
                            trend.slope_squared,
                            neighbours,
                            terms,
                            options.weight_radius * r};
  const Grid& g = context.grid;
  if (repeats) mask_repeats(points, g, mask);
  // By grid cell, so that the selected members of a cell share one gathered 3 x 3 block (the
  // predictions are independent: their order does not matter).
  std::vector<std::pair<int, std::size_t>> by_cell;  // (cell, j)
  for (std::size_t j = 0; j < selected.size(); ++j) {
    const int self = position[selected[j]];
    if (self >= 0) by_cell.emplace_back(g.row[self] * g.columns + g.column[self], j);
  }
  std::sort(by_cell.begin(), by_cell.end());
  std::vector<Candidate> candidates;
  Block block;
  Prediction prediction;
  int gathered = -1;
  for (const auto& [cell, j] : by_cell) {
    if (cell != gathered) {
      gather_block(g, mask, cell % g.columns, cell / g.columns, block);
      gathered = cell;
    }
    predict(context, mask, block, position[selected[j]], candidates, prediction);
    out[j].raw = prediction.e.raw;
    out[j].detrended =
        std::isnan(prediction.e.detrended) ? prediction.e.raw : prediction.e.detrended;
    if (!reach.empty() && !candidates.empty()) reach[j] = candidates.back().first;
  }
}

bool wild_within(std::span<const Eigen::Vector3d> points, std::span<const int> wild, int self,
                 double reach) {
  if (reach < 0.0) return false;
  const Eigen::Vector3d& q = points[self];
  for (int i : wild) {
    if (i == self) continue;
    const double dx = points[i].x() - q.x(), dy = points[i].y() - q.y();
    if (dx * dx + dy * dy <= reach) return true;
  }
  return false;
}

std::vector<char> wild_points(std::span<const double> residuals, double exclude) {
  std::vector<char> wild(residuals.size(), 0);
  std::vector<double> finite;
  for (double e : residuals) {
    if (!std::isnan(e)) finite.push_back(e);
  }
  if (finite.empty() || !(exclude > 0.0)) return wild;
  const auto middle = finite.begin() + static_cast<std::ptrdiff_t>(finite.size() / 2);
  std::nth_element(finite.begin(), middle, finite.end());
  const double threshold = exclude * exclude * (*middle / kChi2Median);
  if (!(threshold > 0.0)) return wild;  // most predictions exact: nothing stands out
  for (std::size_t i = 0; i < residuals.size(); ++i) wild[i] = residuals[i] > threshold ? 1 : 0;
  return wild;
}

DiffFit pool_residuals(std::span<const MemberResiduals> residuals, std::span<const double> weights,
                       const DiffOptions& options) {
  Residuals e;
  for (std::size_t j = 0; j < residuals.size(); ++j) {
    if (!(weights[j] > 0.0) || std::isnan(residuals[j].raw)) continue;
    e.raw.push_back({residuals[j].raw, weights[j]});
    if (options.detrend) e.detrended.push_back({residuals[j].detrended, weights[j]});
  }
  DiffFit fit;
  fit.residuals = static_cast<int>(e.raw.size());
  if (e.raw.empty()) {
    fit.status = FitStatus::degenerate_footprint;
    fit.sigma = std::numeric_limits<double>::quiet_NaN();
    return fit;
  }
  fit.sigma = std::sqrt(pooled(e, options.trim));
  return fit;
}

DiffFit fit_differences(std::span<const Eigen::Vector3d> points, double r,
                        const DiffOptions& options) {
  const FitStatus status = neighbourhood_status(points, r, options);
  if (status != FitStatus::ok) return {status, std::numeric_limits<double>::quiet_NaN(), 0};
  std::vector<int> selected;
  std::vector<double> weights;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double phi =
        bell_weight(std::hypot(points[i].x(), points[i].y()), options.weight_radius * r);
    if (phi <= 0.0) continue;
    selected.push_back(static_cast<int>(i));
    weights.push_back(phi);
  }
  std::vector<MemberResiduals> residuals(selected.size());
  std::vector<double> reach(selected.size());
  predict_members(points, r, options, selected, {}, residuals, reach);
  const DiffFit first = pool_residuals(residuals, weights, options);
  if (first.status != FitStatus::ok || !(options.exclude > 0.0)) return first;
  // Wild points predict nothing: with them out of the candidates, predict again the members
  // whose candidates held one.
  std::vector<double> own(points.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t j = 0; j < selected.size(); ++j) own[selected[j]] = residuals[j].raw;
  const std::vector<char> wild = wild_points(own, options.exclude);
  std::vector<int> wild_list;
  for (std::size_t i = 0; i < wild.size(); ++i) {
    if (wild[i]) wild_list.push_back(static_cast<int>(i));
  }
  std::vector<int> again;
  std::vector<std::size_t> slot;
  for (std::size_t j = 0; j < selected.size(); ++j) {
    if (wild_within(points, wild_list, selected[j], reach[j])) {
      again.push_back(selected[j]);
      slot.push_back(j);
    }
  }
  if (again.empty()) return first;
  std::vector<MemberResiduals> redone(again.size());
  predict_members(points, r, options, again, wild, redone);
  for (std::size_t t = 0; t < again.size(); ++t) residuals[slot[t]] = redone[t];
  return pool_residuals(residuals, weights, options);
}

}  // namespace vbnoise
