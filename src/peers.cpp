#include "vbnoise/peers.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <span>

#include "vbnoise/local_frame.hpp"

namespace vbnoise {

bool parse_noise_method(std::string_view text, NoiseMethod& method) {
  if (text == "vb") {
    method = NoiseMethod::vb;
  } else if (text == "plane") {
    method = NoiseMethod::plane;
  } else if (text == "jet2") {
    method = NoiseMethod::jet2;
  } else {
    return false;
  }
  return true;
}

std::string_view to_string(NoiseMethod method) {
  switch (method) {
    case NoiseMethod::vb:
      return "vb";
    case NoiseMethod::plane:
      return "plane";
    case NoiseMethod::jet2:
      return "jet2";
  }
  return "unknown";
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

/// Residual standard deviation to z = a + b x + c y + d x^2 + e xy + f y^2 in the PCA frame.
double jet2_sigma(const std::vector<Eigen::Vector3d>& local) {
  double scale = 0.0;  // x, y scaled to about [-1, 1] for a well-conditioned 6 x 6 system
  for (const Eigen::Vector3d& q : local)
    scale = std::max({scale, std::abs(q.x()), std::abs(q.y())});
  if (!(scale > 0.0)) return 0.0;
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Vector6 rhs = Vector6::Zero();
  double zz = 0.0;
  for (const Eigen::Vector3d& q : local) {
    const double x = q.x() / scale, y = q.y() / scale;
    Vector6 basis;
    basis << 1.0, x, y, x * x, x * y, y * y;
    normal.selfadjointView<Eigen::Lower>().rankUpdate(basis);
    rhs += basis * q.z();
    zz += q.z() * q.z();
  }
  const Eigen::Matrix<double, 6, 6> full = normal.selfadjointView<Eigen::Lower>();
  const Vector6 coefficients = full.ldlt().solve(rhs);
  double rss = 0.0;
  for (const Eigen::Vector3d& q : local) {
    const double x = q.x() / scale, y = q.y() / scale;
    Vector6 basis;
    basis << 1.0, x, y, x * x, x * y, y * y;
    const double residual = q.z() - basis.dot(coefficients);
    rss += residual * residual;
  }
  return std::sqrt(rss / (static_cast<double>(local.size()) - 6.0));
}

}  // namespace

std::vector<double> peer_noise_sigma(const PointIndex& index, int k, NoiseMethod method,
                                     int threads) {
  const auto points = index.points();
  std::vector<double> sigma(points.size(), 0.0);
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 256),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        std::vector<std::uint32_t> neighbours;
                        std::vector<double> distances;
                        std::vector<Eigen::Vector3d> local;
                        for (std::size_t i = range.begin(); i != range.end(); ++i) {
                          index.k_nearest(points[i], k + 1, neighbours, distances);
                          plane_heights(points, neighbours, points[i], local);
                          sigma[i] =
                              method == NoiseMethod::jet2 ? jet2_sigma(local) : plane_sigma(local);
                        }
                      });
  });
  return sigma;
}

}  // namespace vbnoise
