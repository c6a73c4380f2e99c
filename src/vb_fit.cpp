#include "vbnoise/vb_fit.hpp"

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <cmath>
#include <limits>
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

/// E_res = RSS + tr(S F F^T) (Eq. 22) at one value of g, in the eigenbasis; v receives wbar
/// in the eigenbasis (Eq. 19). This is all that one fixed-point update needs.
double residual_energy(const Eigen::VectorXd& lambda, const Eigen::VectorXd& c, double zz,
                       double alpha, double g, Eigen::VectorXd& v) {
  double cross = 0.0;  // v^T c
  double quad = 0.0;   // sum lambda v^2
  double trace_sfft = 0.0;
  for (Eigen::Index j = 0; j < lambda.size(); ++j) {
    const double d = alpha + g * lambda[j];  // eigenvalue of Lambda (Eq. 18)
    v[j] = g * c[j] / d;
    cross += v[j] * c[j];
    quad += lambda[j] * v[j] * v[j];
    trace_sfft += lambda[j] / d;
  }
  // RSS = |z - F^T wbar|^2; round-off can take it just below zero when z is exactly fitted.
  const double rss = std::max(0.0, zz - 2.0 * cross + quad);
  return rss + trace_sfft;
}

/// The posterior terms of C_KL beyond E_res, at the converged g (Eq. 36).
struct PosteriorTerms {
  double trace_s;         // tr(S)
  double norm_w2;         // |wbar|^2
  double log_det_lambda;  // log det Lambda
};

PosteriorTerms posterior_terms(const Eigen::VectorXd& lambda, const Eigen::VectorXd& v,
                               double alpha, double g) {
  PosteriorTerms t{0.0, v.squaredNorm(), 0.0};
  for (Eigen::Index j = 0; j < lambda.size(); ++j) {
    const double d = alpha + g * lambda[j];
    t.trace_s += 1.0 / d;
    t.log_det_lambda += std::log(d);
  }
  return t;
}

}  // namespace

/// Implicit QL with Wilkinson-type shifts on the symmetric tridiagonal matrix (diag, sub),
/// sub[i] coupling diag[i] and diag[i + 1], applying every rotation to y as well: on return
/// diag holds the eigenvalues and y = V^T y, V the eigenvectors. This is the textbook
/// algorithm (Golub and Van Loan, Section 8.3) with the rotations applied to one vector
/// instead of accumulated into V: O(N^2) instead of O(N^3). Returns false if an eigenvalue
/// needs more than 60 sweeps.
bool tridiagonal_eigen_projection(Eigen::VectorXd& diag, Eigen::VectorXd sub, Eigen::VectorXd& y) {
  const Eigen::Index n = diag.size();
  if (n == 0) return true;
  sub.conservativeResize(n);
  sub[n - 1] = 0.0;
  constexpr int kMaxSweeps = 60;
  const double eps = std::numeric_limits<double>::epsilon();
  for (Eigen::Index l = 0; l < n; ++l) {
    for (int sweep = 0;; ++sweep) {
      Eigen::Index m = l;  // end of the unreduced block that starts at l
      while (m + 1 < n && std::abs(sub[m]) > eps * (std::abs(diag[m]) + std::abs(diag[m + 1]))) ++m;
      if (m == l) break;
      if (sweep == kMaxSweeps) return false;
      // Shift from the leading 2 x 2 block, then chase the bulge from m - 1 up to l.
      double g = (diag[l + 1] - diag[l]) / (2.0 * sub[l]);
      double r = std::sqrt(g * g + 1.0);
      g = diag[m] - diag[l] + sub[l] / (g + std::copysign(r, g));
      double s = 1.0, c = 1.0, p = 0.0;
      Eigen::Index i = m - 1;
      bool underflow = false;
      for (; i >= l; --i) {
        const double f = s * sub[i];
        const double b = c * sub[i];
        r = std::sqrt(f * f +
                      g * g);  // no hypot: entries of F F^T are at most I, far from overflow
        sub[i + 1] = r;
        if (r == 0.0) {  // the rotation vanished: deflate and sweep again
          diag[i + 1] -= p;
          sub[m] = 0.0;
          underflow = true;
          break;
        }
        s = f / r;
        c = g / r;
        g = diag[i + 1] - p;
        r = (diag[i] - g) * s + 2.0 * c * b;
        p = s * r;
        diag[i + 1] = g + p;
        g = c * r - b;
        const double y_next = y[i + 1];  // y <- G^T y for the rotation of columns i, i + 1
        y[i + 1] = s * y[i] + c * y_next;
        y[i] = c * y[i] - s * y_next;
      }
      if (underflow) continue;
      diag[l] -= p;
      sub[l] = g;
      sub[m] = 0.0;
    }
  }
  return true;
}

namespace {

/// The spectrum of F F^T and the projection c = U^T F z; U itself only when asked for.
struct Spectrum {
  Eigen::VectorXd lambda;        // eigenvalues, clamped at 0 (F F^T is semi-definite)
  Eigen::VectorXd c;             // U^T F z
  Eigen::MatrixXd eigenvectors;  // U, or empty
};

Spectrum spectrum(const NormalEquations& eq, bool with_eigenvectors) {
  Spectrum result;
  if (!with_eigenvectors) {
    const Eigen::Tridiagonalization<Eigen::MatrixXd> tridiagonal(eq.FFt);
    result.lambda = tridiagonal.diagonal();
    result.c = tridiagonal.matrixQ().adjoint() * eq.Fz;
    if (tridiagonal_eigen_projection(result.lambda, tridiagonal.subDiagonal(), result.c)) {
      result.lambda = result.lambda.cwiseMax(0.0);
      return result;
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(eq.FFt);
  result.lambda = solver.eigenvalues().cwiseMax(0.0);
  result.c = solver.eigenvectors().transpose() * eq.Fz;
  result.eigenvectors = solver.eigenvectors();
  return result;
}

}  // namespace

VbFit fit_vb(const NormalEquations& eq, const VbPriors& priors, const VbOptions& options,
             bool with_coefficients) {
  const Spectrum spec = spectrum(eq, with_coefficients);
  const Eigen::VectorXd& lambda = spec.lambda;
  const Eigen::VectorXd& c = spec.c;
  const double alpha = priors.alpha_w;
  const double a = priors.a0 + 0.5 * eq.point_count;  // Eq. 20

  VbFit fit;
  fit.m = eq.m;
  fit.a = a;
  Eigen::VectorXd v(lambda.size());
  double g = initial_precision(eq, priors);
  double e_res = 0.0;
  double g_evaluated = g;  // the g that v and e_res belong to
  for (fit.iterations = 1; fit.iterations <= options.max_iterations; ++fit.iterations) {
    g_evaluated = g;
    e_res = residual_energy(lambda, c, eq.zz, alpha, g, v);
    const double b = priors.b0 + 0.5 * e_res;  // Eq. 21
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
  if (spec.eigenvectors.size() > 0) fit.wbar = spec.eigenvectors * v;
  // v, e_res and fit.b all belong to the last g evaluated, as in the dense oracle.
  const PosteriorTerms posterior = posterior_terms(lambda, v, alpha, g_evaluated);
  const CklTerms terms =
      kl_cost(priors, static_cast<int>(lambda.size()), eq.point_count, a, fit.b,
              alpha * (posterior.trace_s + posterior.norm_w2), posterior.log_det_lambda, e_res);
  fit.kl_w = terms.kl_w;
  fit.kl_gamma = terms.kl_gamma;
  fit.expected_log_likelihood = terms.expected_log_likelihood;
  fit.c_kl = terms.c_kl;
  return fit;
}

}  // namespace vbnoise
