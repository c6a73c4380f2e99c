#include "vbnoise/peers.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <span>

#include "vbnoise/local_frame.hpp"
#include "vbnoise/thread_arena.hpp"

namespace vbnoise {

bool parse_noise_method(std::string_view text, NoiseMethod& method) {
  if (text == "diff") {
    method = NoiseMethod::diff;
  } else if (text == "vb") {
    method = NoiseMethod::vb;
  } else if (text == "plane") {
    method = NoiseMethod::plane;
  } else if (text == "jet2") {
    method = NoiseMethod::jet2;
  } else if (text == "jet4") {
    method = NoiseMethod::jet4;
  } else {
    return false;
  }
  return true;
}

std::string_view to_string(NoiseMethod method) {
  switch (method) {
    case NoiseMethod::diff:
      return "diff";
    case NoiseMethod::vb:
      return "vb";
    case NoiseMethod::plane:
      return "plane";
    case NoiseMethod::jet2:
      return "jet2";
    case NoiseMethod::jet4:
      return "jet4";
  }
  return "unknown";
}

bool is_scheduled(NoiseMethod method) {
  return method == NoiseMethod::diff || method == NoiseMethod::vb;
}

namespace {

/// Heights of the neighbours above their PCA plane, in a frame at `centre`.
void plane_heights(std::span<const Eigen::Vector3d> points,
                   std::span<const std::uint32_t> neighbours, const Eigen::Vector3d& centre,
                   std::vector<Eigen::Vector3d>& local) {
  const LocalFrame frame = local_frame(points, neighbours, centre, nullptr);
  local.clear();
  for (std::uint32_t i : neighbours) local.push_back(frame.to_local(points[i]));
}

/// Residual standard deviation to the least-squares plane: the PCA plane through the mean.
double plane_sigma(const std::vector<Eigen::Vector3d>& local) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& q : local) mean += q;
  mean /= static_cast<double>(local.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& q : local) scatter += (q - mean) * (q - mean).transpose();
  const double rss = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues()[0];
  return std::sqrt(std::max(0.0, rss) / (static_cast<double>(local.size()) - 3.0));
}

/// The monomials x^i y^j with i + j <= Degree, in a fixed order.
template <int Degree>
Eigen::Matrix<double, (Degree + 1) * (Degree + 2) / 2, 1> monomials(double x, double y) {
  Eigen::Matrix<double, (Degree + 1) * (Degree + 2) / 2, 1> basis;
  int n = 0;
  double x_power = 1.0;
  for (int i = 0; i <= Degree; ++i, x_power *= x) {
    double term = x_power;
    for (int j = 0; i + j <= Degree; ++j, term *= y) basis(n++) = term;
  }
  return basis;
}

/// Residual standard deviation sqrt(RSS / (n - p)) to the least-squares height field of total
/// degree `Degree` (p coefficients) in the PCA frame.
template <int Degree>
double jet_sigma(const std::vector<Eigen::Vector3d>& local) {
  constexpr int kTerms = (Degree + 1) * (Degree + 2) / 2;
  double scale = 0.0;  // x, y scaled to about [-1, 1] for a well-conditioned system
  for (const Eigen::Vector3d& q : local)
    scale = std::max({scale, std::abs(q.x()), std::abs(q.y())});
  if (!(scale > 0.0)) return 0.0;
  using Vector = Eigen::Matrix<double, kTerms, 1>;
  Eigen::Matrix<double, kTerms, kTerms> normal = Eigen::Matrix<double, kTerms, kTerms>::Zero();
  Vector rhs = Vector::Zero();
  for (const Eigen::Vector3d& q : local) {
    const Vector basis = monomials<Degree>(q.x() / scale, q.y() / scale);
    normal.template selfadjointView<Eigen::Lower>().rankUpdate(basis);
    rhs += basis * q.z();
  }
  const Eigen::Matrix<double, kTerms, kTerms> full =
      normal.template selfadjointView<Eigen::Lower>();
  const Vector coefficients = full.ldlt().solve(rhs);
  double rss = 0.0;
  for (const Eigen::Vector3d& q : local) {
    const double residual =
        q.z() - monomials<Degree>(q.x() / scale, q.y() / scale).dot(coefficients);
    rss += residual * residual;
  }
  return std::sqrt(rss / (static_cast<double>(local.size()) - kTerms));
}

double peer_sigma(NoiseMethod method, const std::vector<Eigen::Vector3d>& local) {
  switch (method) {
    case NoiseMethod::jet2:
      return jet_sigma<2>(local);
    case NoiseMethod::jet4:
      return jet_sigma<4>(local);
    default:
      return plane_sigma(local);
  }
}

}  // namespace

std::vector<double> peer_noise_sigma(const PointIndex& index, int k, NoiseMethod method,
                                     int threads) {
  std::size_t escaped = 0;
  bool cancelled = false;
  return peer_noise_sigma(index, k, method, threads, {}, Box{}, escaped, {}, cancelled);
}

std::vector<double> peer_noise_sigma(const PointIndex& index, int k, NoiseMethod method,
                                     int threads, std::span<const std::uint8_t> owned,
                                     const Box& loaded, std::size_t& escaped,
                                     const PeerProgress& progress, bool& cancelled) {
  const auto points = index.points();
  std::vector<double> sigma(points.size(), std::numeric_limits<double>::quiet_NaN());
  std::atomic<std::size_t> reached{0};
  ThreadArena arena_threads(threads);
  tbb::task_arena& arena = arena_threads.arena();
  // Batches between the progress reports: each point is computed alone, so the batching
  // changes no value. A point's work grows with k: 32,768 points at k = 100 (a few tenths of a
  // second on 2 cores), fewer for a larger k, so that a cancel is heeded as soon for any k (at
  // k = 400 a fixed batch of 32,768 took 1.8 s; at k = 20,000 a floor of 256 points took 11 s).
  const std::size_t batch =
      std::max<std::size_t>(1, (std::size_t{1} << 15) * 101 / (static_cast<std::size_t>(k) + 1));
  // Four chunks a thread at least, so that every thread has a share of a small batch.
  const std::size_t grain = std::clamp<std::size_t>(
      batch / (4 * static_cast<std::size_t>(arena.max_concurrency())), 1, 256);
  cancelled = false;
  for (std::size_t begin = 0; begin < points.size() && !cancelled; begin += batch) {
    const std::size_t end = std::min(points.size(), begin + batch);
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, grain),
                        [&](const tbb::blocked_range<std::size_t>& range) {
                          std::vector<std::uint32_t> neighbours;
                          std::vector<double> distances;
                          std::vector<Eigen::Vector3d> local;
                          for (std::size_t i = range.begin(); i != range.end(); ++i) {
                            if (!owned.empty() && !owned[i]) continue;
                            index.k_nearest(points[i], k + 1, neighbours, distances);
                            if (!loaded.holds_ball(points[i], std::sqrt(distances.back()))) {
                              ++reached;
                            }
                            plane_heights(points, neighbours, points[i], local);
                            sigma[i] = peer_sigma(method, local);
                          }
                        });
    });
    cancelled = progress && !progress(double(end) / double(points.size()));
  }
  escaped = reached;
  return sigma;
}

}  // namespace vbnoise
