#include "vbnoise/model_selection.hpp"

#include <Eigen/Eigenvalues>

#include <fmt/core.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace vbnoise {

bool parse_selection_rule(std::string_view text, SelectionRule& rule) {
  if (text == "first-increase") {
    rule = SelectionRule::first_increase;
  } else if (text == "exhaustive") {
    rule = SelectionRule::exhaustive;
  } else {
    return false;
  }
  return true;
}

std::string_view to_string(SelectionRule rule) {
  return rule == SelectionRule::first_increase ? "first-increase" : "exhaustive";
}

std::string_view to_string(FitStatus status) {
  switch (status) {
    case FitStatus::ok:
      return "ok";
    case FitStatus::too_few_points:
      return "too_few_points";
    case FitStatus::invalid_radius:
      return "invalid_radius";
    case FitStatus::non_finite_input:
      return "non_finite_input";
    case FitStatus::degenerate_footprint:
      return "degenerate_footprint";
    case FitStatus::not_converged:
      return "not_converged";
  }
  return "unknown";
}

int max_admissible_lattice(int point_count, const FitOptions& options) {
  int m = options.min_lattice - 1;
  while (m + 1 <= options.max_lattice &&
         (m + 1) * (m + 1) <= options.max_coefficient_fraction * point_count) {
    ++m;
  }
  return m;
}

namespace {

bool all_finite(std::span<const Eigen::Vector3d> points) {
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) return false;
  }
  return true;
}

/// True when the xy footprint spans no area: its 2x2 scatter has a (relatively) zero
/// eigenvalue. Collinear or coincident footprints leave the surface unidentified across the
/// line, so the noise is undefined there.
bool degenerate_footprint(std::span<const Eigen::Vector3d> points, double r) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p.head<2>();
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector2d q = p.head<2>() - mean;
    scatter += q * q.transpose();
  }
  scatter /= static_cast<double>(points.size());
  const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvalues()[0];
  return smallest <= 1e-12 * r * r;
}

HeightFieldFit failed(FitStatus status) {
  HeightFieldFit fit;
  fit.status = status;
  fit.sigma = std::numeric_limits<double>::quiet_NaN();
  fit.gamma = std::numeric_limits<double>::quiet_NaN();
  fit.c_kl = std::numeric_limits<double>::quiet_NaN();
  return fit;
}

}  // namespace

void check_fit_options(const FitOptions& options) {
  const auto fail = [](const std::string& message) { throw std::invalid_argument(message); };
  if (options.min_lattice < 4 || options.min_lattice > kMaxLattice) {
    fail(fmt::format("the fit's min_lattice must be in [4, {}], not {}", kMaxLattice,
                     options.min_lattice));
  }
  if (options.max_lattice < options.min_lattice || options.max_lattice > kMaxLattice) {
    fail(fmt::format("the fit's max_lattice must be in [min_lattice = {}, {}], not {}",
                     options.min_lattice, kMaxLattice, options.max_lattice));
  }
  if (!(options.max_coefficient_fraction > 0.0 && options.max_coefficient_fraction <= 1.0)) {
    fail(fmt::format("the fit's max_coefficient_fraction must be in (0, 1], not {}",
                     options.max_coefficient_fraction));
  }
  const VbOptions& vb = options.vb;
  const auto positive = [&](double value, const char* name) {
    if (!(std::isfinite(value) && value > 0.0)) {
      fail(fmt::format("the fit's {} must be finite and > 0, not {}", name, value));
    }
  };
  const auto not_negative = [&](double value, const char* name) {
    if (!(std::isfinite(value) && value >= 0.0)) {
      fail(fmt::format("the fit's {} must be finite and >= 0, not {}", name, value));
    }
  };
  positive(vb.alpha_w_factor, "alpha_w_factor");
  positive(vb.tolerance, "tolerance");
  not_negative(vb.a0, "a0");
  not_negative(vb.b0_factor, "b0_factor");
  if (vb.max_iterations < 1) {
    fail(fmt::format("the fit's max_iterations must be >= 1, not {}", vb.max_iterations));
  }
}

HeightFieldFit fit_height_field(std::span<const Eigen::Vector3d> points, double r,
                                const FitOptions& options) {
  // Checked here too: a lattice side below 4 wrote past the normal equations (the bicubic basis
  // has 4 functions a side).
  check_fit_options(options);
  if (!std::isfinite(r) || r <= 0.0) return failed(FitStatus::invalid_radius);
  if (!all_finite(points)) return failed(FitStatus::non_finite_input);
  const int point_count = static_cast<int>(points.size());
  const int largest = max_admissible_lattice(point_count, options);
  if (largest < options.min_lattice) return failed(FitStatus::too_few_points);
  if (degenerate_footprint(points, r)) return failed(FitStatus::degenerate_footprint);

  const VbPriors priors = priors_for_radius(r, options.vb);
  HeightFieldFit best = failed(FitStatus::ok);
  for (int m = options.min_lattice; m <= largest; ++m) {
    const VbFit fit = fit_vb(assemble_normal_equations(points, r, m), priors, options.vb,
                             /*with_coefficients=*/false);
    best.trials.push_back({m, fit.sigma, fit.c_kl, fit.iterations, fit.converged});
    const bool first = best.m == 0;
    if (first || fit.c_kl < best.c_kl) {
      best.sigma = fit.sigma;
      best.gamma = fit.gamma;
      best.m = m;
      best.c_kl = fit.c_kl;
      best.iterations = fit.iterations;
      // A fixed point at NaN or infinity (coordinates near the double range's end) is no
      // estimate: it would reach the merge's sums as garbage.
      const bool finite = std::isfinite(fit.sigma) && std::isfinite(fit.c_kl);
      best.status = fit.converged && finite ? FitStatus::ok : FitStatus::not_converged;
    } else if (options.selection == SelectionRule::first_increase) {
      break;  // the paper's rule: C_KL rose, keep the previous lattice
    }
  }
  if (best.status != FitStatus::ok) {
    HeightFieldFit unconverged = failed(best.status);
    unconverged.trials = std::move(best.trials);
    return unconverged;
  }
  return best;
}

}  // namespace vbnoise
