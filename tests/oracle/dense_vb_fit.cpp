#include "dense_vb_fit.hpp"

#include <Eigen/Cholesky>

#include <cmath>

#include "vbnoise/bspline_basis.hpp"

namespace vbnoise::oracle {

VbFit fit_vb_dense(std::span<const Eigen::Vector3d> points, double r, int m, const VbPriors& priors,
                   const VbOptions& options) {
  const int n = m * m;
  const int count = static_cast<int>(points.size());
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(n, count);  // F, N x I (Eq. 10)
  Eigen::VectorXd z(count);
  for (int i = 0; i < count; ++i) {
    for (const BasisTerm& term : basis_row(points[i].x(), points[i].y(), r, m)) {
      f(term.index, i) = term.weight;
    }
    z[i] = points[i].z();
  }
  const Eigen::MatrixXd fft = f * f.transpose();
  const Eigen::VectorXd fz = f * z;
  const double a = priors.a0 + 0.5 * count;

  NormalEquations eq;
  eq.point_count = count;
  eq.zz = z.squaredNorm();
  double g = initial_precision(eq, priors);

  VbFit fit;
  fit.m = m;
  fit.a = a;
  Eigen::MatrixXd s;
  double e_res = 0.0;
  for (fit.iterations = 1; fit.iterations <= options.max_iterations; ++fit.iterations) {
    const Eigen::MatrixXd lambda =
        priors.alpha_w * Eigen::MatrixXd::Identity(n, n) + g * fft;  // Eq. 18
    const Eigen::LLT<Eigen::MatrixXd> llt(lambda);
    s = llt.solve(Eigen::MatrixXd::Identity(n, n));  // S = Lambda^-1 (erratum 1)
    fit.wbar = g * s * fz;                           // Eq. 19
    e_res = (z - f.transpose() * fit.wbar).squaredNorm() + (s * fft).trace();  // Eq. 22
    fit.b = priors.b0 + 0.5 * e_res;                                           // Eq. 21
    const double g_new = a / fit.b;
    if (std::abs(g_new - g) <= options.tolerance * g) {
      fit.converged = true;
      break;
    }
    g = g_new;
  }
  fit.iterations = std::min(fit.iterations, options.max_iterations);
  const Eigen::MatrixXd lambda = priors.alpha_w * Eigen::MatrixXd::Identity(n, n) + g * fft;
  const Eigen::LLT<Eigen::MatrixXd> llt(lambda);
  const double log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  fit.gamma = a / fit.b;
  fit.sigma = std::sqrt(fit.b / a);
  const CklTerms terms =
      kl_cost(priors, n, count, a, fit.b, priors.alpha_w * (s.trace() + fit.wbar.squaredNorm()),
              log_det, e_res);
  fit.kl_w = terms.kl_w;
  fit.kl_gamma = terms.kl_gamma;
  fit.expected_log_likelihood = terms.expected_log_likelihood;
  fit.c_kl = terms.c_kl;
  return fit;
}

}  // namespace vbnoise::oracle
