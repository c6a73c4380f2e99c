// Variational Bayesian fit of one B-spline height field for a fixed lattice size
// (method.md §2-3; the paper's Eq. 12-22 for the fit, Eq. 24-25 and 35-37 for C_KL).
#pragma once

#include <Eigen/Core>
#include <span>

namespace vbnoise {

/// The paper's constants (Eq. 26), made scale-invariant through the domain area A_P = (2r)^2.
struct VbOptions {
  double alpha_w_factor = 4.5;     // prior precision of w: alpha_w = alpha_w_factor / A_P
  double a0 = 1e-3;                // Gamma shape of the noise-precision prior
  double b0_factor = 1.0 / 1.5e4;  // Gamma rate of the noise-precision prior: b0 = factor * A_P
  double tolerance = 1e-10;        // stop when |g_new - g| <= tolerance * g (g = E[gamma])
  int max_iterations = 10000;      // give up (converged = false) after this many updates
};

/// Prior parameters of one neighbourhood (Eq. 13, 14, 26).
struct VbPriors {
  double alpha_w;  // precision of the coefficient prior, 1 / length^2
  double a0;       // Gamma shape, dimensionless
  double b0;       // Gamma rate, length^2
};

/// Priors for the square [-r, r]^2 (A_P = 4 r^2).
VbPriors priors_for_radius(double r, const VbOptions& options);

/// What the iteration needs from the data for one lattice size: F F^T, F z and z^T z,
/// accumulated from the sparse basis rows (never from a dense F).
struct NormalEquations {
  int m = 0;            // lattice side; N = m * m coefficients
  int point_count = 0;  // I
  Eigen::MatrixXd FFt;  // N x N, banded
  Eigen::VectorXd Fz;   // N
  double zz = 0.0;      // z^T z
};

/// Assembles the normal equations of `points` (local frame: x, y in [-r, r], z the height).
NormalEquations assemble_normal_equations(std::span<const Eigen::Vector3d> points, double r, int m);

/// The converged posterior Q(w) = N(wbar, S), Q(gamma) = Gamma(a, b) and its cost C_KL.
struct VbFit {
  int m = 0;              // lattice side
  double sigma = 0.0;     // sigma_surf = sqrt(b / a), units of z
  double gamma = 0.0;     // E[gamma] = a / b, 1 / length^2
  double a = 0.0;         // posterior Gamma shape (Eq. 20)
  double b = 0.0;         // posterior Gamma rate (Eq. 21)
  double c_kl = 0.0;      // C_KL = kl_w + kl_gamma - expected_log_likelihood (Eq. 24, 25)
  double kl_w = 0.0;      // KL(Q(w) || P(w)), Eq. 36
  double kl_gamma = 0.0;  // KL(Q(gamma) || P(gamma)), Eq. 37 with erratum 3
  double expected_log_likelihood = 0.0;  // E_Q[log P(z | w, gamma)], Eq. 38
  int iterations = 0;                    // fixed-point updates of g until convergence
  bool converged = false;                // false when max_iterations was reached
  Eigen::VectorXd wbar;                  // posterior mean of the coefficients, units of z
};

/// Terms of C_KL shared by every implementation of the fit (errata 2 and 3 applied).
/// Inputs: the priors, N, I, the posterior a and b, alpha_w tr(S) + alpha_w |wbar|^2,
/// log det Lambda and E_res (Eq. 22).
struct CklTerms {
  double kl_w, kl_gamma, expected_log_likelihood, c_kl;
};
CklTerms kl_cost(const VbPriors& priors, int coefficient_count, int point_count, double a, double b,
                 double alpha_trace_plus_norm, double log_det_lambda, double e_res);

/// Initial E[gamma]: the precision that explains all of z as noise (wbar = 0).
double initial_precision(const NormalEquations& equations, const VbPriors& priors);

/// The production fit: F F^T = U diag(lambda) U^T once, then the scalar fixed point in g
/// (method.md §2, "exact reformulation"); O(N) per iteration. Only lambda and c = U^T F z
/// enter sigma and C_KL, so without `with_coefficients` U is never formed (the rotations of
/// the tridiagonal QL are applied to c alone) and wbar is left empty.
VbFit fit_vb(const NormalEquations& equations, const VbPriors& priors, const VbOptions& options,
             bool with_coefficients = true);

/// Eigenvalues of the symmetric tridiagonal matrix with diagonal `diag` and sub-diagonal `sub`
/// (written into diag) and y <- V^T y for its eigenvectors V, without forming V. False when
/// the QL iteration does not converge (the caller then uses a full eigensolver).
bool tridiagonal_eigen_projection(Eigen::VectorXd& diag, Eigen::VectorXd sub, Eigen::VectorXd& y);

}  // namespace vbnoise
