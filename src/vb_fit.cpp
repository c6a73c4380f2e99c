#include "vbnoise/vb_fit.hpp"

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vbnoise/bspline_basis.hpp"

namespace vbnoise {

VbPriors priors_for_radius(double r, const VbOptions& options) {
  const double area = 4.0 * r * r;  // A_P
  return {options.alpha_w_factor / area, options.a0, options.b0_factor * area};
}

NormalEquations assemble_normal_equations(std::span<const Eigen::Vector3d> points, double r,
                                          int m) {
  const int n = m * m;
  NormalEquations eq;
  eq.m = m;
  eq.point_count = static_cast<int>(points.size());
  eq.FFt = Eigen::MatrixXd::Zero(n, n);
  eq.Fz = Eigen::VectorXd::Zero(n);
  double* fft = eq.FFt.data();  // column-major: entry (i, j) at i + n * j
  for (const Eigen::Vector3d& p : points) {
    const BasisRow row = basis_row(p.x(), p.y(), r, m);
    // basis_row lists its indices in increasing order, so the pairs b <= a are the lower
    // triangle: 136 of the 256 products, mirrored once at the end.
    for (int a = 0; a < 16; ++a) {
      const double wa = row[a].weight;
      eq.Fz[row[a].index] += wa * p.z();
      double* column = fft + static_cast<std::ptrdiff_t>(n) * row[a].index;
      for (int b = a; b < 16; ++b) column[row[b].index] += wa * row[b].weight;
    }
    eq.zz += p.z() * p.z();
  }
  // Column j of the accumulated triangle holds rows i >= j: the lower triangle.
  eq.FFt.triangularView<Eigen::StrictlyUpper>() = eq.FFt.transpose();
  return eq;
}

CklTerms kl_cost(const VbPriors& priors, int coefficient_count, int point_count, double a, double b,
                 double alpha_trace_plus_norm, double log_det_lambda, double e_res) {
  using Eigen::numext::digamma;
  const double n = coefficient_count;
  const double i = point_count;
  // Eq. 36: KL between N(wbar, S) and N(0, alpha_w^-1 I).
  const double kl_w =
      0.5 * (alpha_trace_plus_norm - n + log_det_lambda - n * std::log(priors.alpha_w));
  // Eq. 37 with the log-gamma terms the paper omits (erratum 3).
  const double kl_gamma = (a - priors.a0) * digamma(a) - std::lgamma(a) + std::lgamma(priors.a0) +
                          priors.a0 * (std::log(b) - std::log(priors.b0)) + a * (priors.b0 - b) / b;
  // Eq. 38: the expected log-likelihood under Q(w) Q(gamma).
  const double expected_log_likelihood =
      0.5 * i * (digamma(a) - std::log(b) - std::log(2.0 * std::numbers::pi)) -
      0.5 * (a / b) * e_res;
  // Eq. 24-25, as a sum (erratum 2).
  return {kl_w, kl_gamma, expected_log_likelihood, kl_w + kl_gamma - expected_log_likelihood};
}

double initial_precision(const NormalEquations& equations, const VbPriors& priors) {
  const double a = priors.a0 + 0.5 * equations.point_count;
  return a / (priors.b0 + 0.5 * equations.zz);
}

namespace {

/// Everything the fixed point needs at one value of g, in the eigenbasis.
struct EigenbasisState {
  double e_res;           // RSS + tr(S F F^T), Eq. 22
  double trace_s;         // tr(S)
  double norm_w2;         // |wbar|^2
  double log_det_lambda;  // log det Lambda
};

EigenbasisState eigenbasis_state(const Eigen::VectorXd& lambda, const Eigen::VectorXd& c, double zz,
                                 double alpha, double g, Eigen::VectorXd& v) {
  EigenbasisState s{0.0, 0.0, 0.0, 0.0};
  double cross = 0.0;  // v^T c
  double quad = 0.0;   // sum lambda v^2
  double trace_sfft = 0.0;
  for (Eigen::Index j = 0; j < lambda.size(); ++j) {
    const double d = alpha + g * lambda[j];  // eigenvalue of Lambda (Eq. 18)
    v[j] = g * c[j] / d;                     // wbar in the eigenbasis (Eq. 19)
    cross += v[j] * c[j];
    quad += lambda[j] * v[j] * v[j];
    trace_sfft += lambda[j] / d;
    s.trace_s += 1.0 / d;
    s.norm_w2 += v[j] * v[j];
    s.log_det_lambda += std::log(d);
  }
  // RSS = |z - F^T wbar|^2; round-off can take it just below zero when z is exactly fitted.
  const double rss = std::max(0.0, zz - 2.0 * cross + quad);
  s.e_res = rss + trace_sfft;
  return s;
}

}  // namespace

VbFit fit_vb(const NormalEquations& eq, const VbPriors& priors, const VbOptions& options) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(eq.FFt);
  // F F^T is positive semi-definite; clamp the round-off below zero.
  const Eigen::VectorXd lambda = solver.eigenvalues().cwiseMax(0.0);
  const Eigen::VectorXd c = solver.eigenvectors().transpose() * eq.Fz;  // U^T F z
  const double alpha = priors.alpha_w;
  const double a = priors.a0 + 0.5 * eq.point_count;  // Eq. 20

  VbFit fit;
  fit.m = eq.m;
  fit.a = a;
  Eigen::VectorXd v(lambda.size());
  double g = initial_precision(eq, priors);
  EigenbasisState state{};
  for (fit.iterations = 1; fit.iterations <= options.max_iterations; ++fit.iterations) {
    state = eigenbasis_state(lambda, c, eq.zz, alpha, g, v);
    const double b = priors.b0 + 0.5 * state.e_res;  // Eq. 21
    const double g_new = a / b;
    fit.b = b;
    if (std::abs(g_new - g) <= options.tolerance * g) {
      fit.converged = true;
      break;
    }
    g = g_new;
  }
  fit.iterations = std::min(fit.iterations, options.max_iterations);
  fit.gamma = a / fit.b;
  fit.sigma = std::sqrt(fit.b / a);
  fit.wbar = solver.eigenvectors() * v;
  const CklTerms terms =
      kl_cost(priors, static_cast<int>(lambda.size()), eq.point_count, a, fit.b,
              alpha * (state.trace_s + state.norm_w2), state.log_det_lambda, state.e_res);
  fit.kl_w = terms.kl_w;
  fit.kl_gamma = terms.kl_gamma;
  fit.expected_log_likelihood = terms.expected_log_likelihood;
  fit.c_kl = terms.c_kl;
  return fit;
}

}  // namespace vbnoise
