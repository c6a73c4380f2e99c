#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <random>

#include "dense_vb_fit.hpp"
#include "vbnoise/bspline_basis.hpp"
#include "vbnoise/synthetic.hpp"
#include "vbnoise/vb_fit.hpp"

namespace vbnoise {
namespace {

std::vector<Eigen::Vector3d> random_points(int count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < count; ++i) {
    points.emplace_back(uniform(rng), uniform(rng), 0.5 * uniform(rng));
  }
  return points;
}

double relative(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

TEST(VbFit, EigenbasisEqualsDenseIteration) {
  const VbOptions options;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const auto points = random_points(130, seed);
    const double r = 1.0;
    const VbPriors priors = priors_for_radius(r, options);
    for (int m = 4; m <= 8; ++m) {
      const NormalEquations equations = assemble_normal_equations(points, r, m);
      const VbFit fast = fit_vb(equations, priors, options);
      const VbFit dense = oracle::fit_vb_dense(points, r, m, priors, options);
      // The production path of model selection: no eigenvectors, rotations applied to U^T F z.
      const VbFit projected = fit_vb(equations, priors, options, /*with_coefficients=*/false);
      EXPECT_LT(relative(projected.sigma, dense.sigma), 1e-8) << "m = " << m;
      EXPECT_LT(relative(projected.c_kl, dense.c_kl), 1e-8) << "m = " << m;
      EXPECT_EQ(projected.wbar.size(), 0);
      ASSERT_TRUE(fast.converged);
      ASSERT_TRUE(dense.converged);
      EXPECT_EQ(fast.iterations, dense.iterations) << "m = " << m;
      EXPECT_LT(relative(fast.sigma, dense.sigma), 1e-8) << "m = " << m;
      EXPECT_LT(relative(fast.c_kl, dense.c_kl), 1e-8) << "m = " << m;
      EXPECT_LT((fast.wbar - dense.wbar).norm() / dense.wbar.norm(), 1e-8) << "m = " << m;
    }
  }
}

TEST(VbFit, TridiagonalProjectionMatchesAFullEigensolver) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int n : {1, 2, 5, 16, 36, 64}) {
    Eigen::VectorXd diag(n), sub(std::max(n - 1, 0)), y(n);
    for (int i = 0; i < n; ++i) diag[i] = uniform(rng), y[i] = uniform(rng);
    for (int i = 0; i + 1 < n; ++i) sub[i] = uniform(rng);
    Eigen::MatrixXd t = Eigen::MatrixXd::Zero(n, n);
    t.diagonal() = diag;
    for (int i = 0; i + 1 < n; ++i) t(i + 1, i) = t(i, i + 1) = sub[i];
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> full(t);
    const Eigen::VectorXd expected = full.eigenvectors().transpose() * y;
    Eigen::VectorXd values = diag, projected = y;
    ASSERT_TRUE(tridiagonal_eigen_projection(values, sub, projected));
    // Eigenvalues come unsorted; pair them with the full solver's by value.
    std::vector<std::pair<double, double>> mine, reference;
    for (int i = 0; i < n; ++i) {
      mine.emplace_back(values[i], std::abs(projected[i]));
      reference.emplace_back(full.eigenvalues()[i], std::abs(expected[i]));
    }
    std::sort(mine.begin(), mine.end());
    std::sort(reference.begin(), reference.end());
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(mine[i].first, reference[i].first, 1e-12) << "n = " << n;
      EXPECT_NEAR(mine[i].second, reference[i].second, 1e-10) << "n = " << n;
    }
    EXPECT_NEAR(projected.norm(), y.norm(), 1e-12);  // a product of rotations
  }
}

TEST(VbFit, ProjectedSpectrumHandlesRepeatedEigenvalues) {
  // A diagonal (already reduced) matrix and one with a repeated eigenvalue both converge.
  Eigen::VectorXd diag = Eigen::VectorXd::Constant(6, 2.0), sub = Eigen::VectorXd::Zero(5);
  Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(6, 1.0, 6.0);
  const Eigen::VectorXd y0 = y;
  ASSERT_TRUE(tridiagonal_eigen_projection(diag, sub, y));
  EXPECT_EQ(y, y0);
  const auto points = wavy_surface_samples(40, 0.0, 1);  // flat, rank-deficient F F^T for m = 8
  std::vector<Eigen::Vector3d> flat = points;
  for (Eigen::Vector3d& p : flat) p.z() = 0.25;
  const VbOptions options;
  const NormalEquations eq = assemble_normal_equations(flat, 1.0, 8);
  const VbFit full = fit_vb(eq, priors_for_radius(1.0, options), options, true);
  const VbFit fast = fit_vb(eq, priors_for_radius(1.0, options), options, false);
  EXPECT_LT(relative(fast.sigma, full.sigma), 1e-9);
  EXPECT_LT(relative(fast.c_kl, full.c_kl), 1e-9);
}

TEST(VbFit, NormalEquationsMatchDenseProducts) {
  const auto points = random_points(60, 3);
  const int m = 6;
  const NormalEquations eq = assemble_normal_equations(points, 1.0, m);
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(m * m, 60);
  Eigen::VectorXd z(60);
  for (int i = 0; i < 60; ++i) {
    for (const BasisTerm& t : basis_row(points[i].x(), points[i].y(), 1.0, m)) {
      f(t.index, i) = t.weight;
    }
    z[i] = points[i].z();
  }
  EXPECT_LT((eq.FFt - f * f.transpose()).norm(), 1e-12);
  EXPECT_LT((eq.Fz - f * z).norm(), 1e-12);
  EXPECT_NEAR(eq.zz, z.squaredNorm(), 1e-12);
}

TEST(VbFit, PosteriorSatisfiesTheUpdateEquations) {
  // At the fixed point, b = b0 + E_res / 2 with E_res evaluated at g = a / b.
  const auto points = wavy_surface_samples(130, 0.05, 11);
  const VbOptions options;
  const VbPriors priors = priors_for_radius(1.0, options);
  const VbFit fit = fit_vb(assemble_normal_equations(points, 1.0, 6), priors, options);
  EXPECT_DOUBLE_EQ(fit.a, priors.a0 + 65.0);
  EXPECT_NEAR(fit.sigma * fit.sigma, fit.b / fit.a, 1e-15);
  EXPECT_NEAR(fit.c_kl, fit.kl_w + fit.kl_gamma - fit.expected_log_likelihood, 1e-9);
  EXPECT_GT(fit.kl_w, 0.0);
  EXPECT_GT(fit.kl_gamma, 0.0);
}

TEST(VbFit, KlOfGammaVanishesWhenPosteriorEqualsPrior) {
  const VbPriors priors{1.0, 2.5, 0.7};
  // KL(Gamma(a0, b0) || Gamma(a0, b0)) = 0; the other terms are inert here.
  const CklTerms terms = kl_cost(priors, 1, 0, 2.5, 0.7, 1.0, 0.0, 0.0);
  EXPECT_NEAR(terms.kl_gamma, 0.0, 1e-14);
  EXPECT_NEAR(terms.kl_w, 0.0, 1e-14);  // alpha tr(S) = 1, N = 1, log det = log alpha = 0
}

TEST(VbFit, ReportsNonConvergenceWhenCappedAtOneIteration) {
  const auto points = wavy_surface_samples(130, 0.05, 2);
  VbOptions options;
  options.max_iterations = 1;
  const VbFit fit =
      fit_vb(assemble_normal_equations(points, 1.0, 5), priors_for_radius(1.0, options), options);
  EXPECT_FALSE(fit.converged);
  EXPECT_EQ(fit.iterations, 1);
}

}  // namespace
}  // namespace vbnoise
