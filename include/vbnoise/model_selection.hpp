// Choice of the lattice size by the KL cost C_KL (method.md §3, the paper's Section 4.3).
#pragma once

#include <Eigen/Core>
#include <span>
#include <string_view>
#include <vector>

#include "vbnoise/vb_fit.hpp"

namespace vbnoise {

/// How the lattice side m is chosen among m = min_lattice, min_lattice + 1, ...
enum class SelectionRule {
  first_increase,  // the paper's rule: stop at the first m whose C_KL exceeds the previous one
  exhaustive,      // fit every admissible m up to max_lattice and keep the lowest C_KL
};

/// Parses "first-increase" or "exhaustive"; returns false for anything else.
bool parse_selection_rule(std::string_view text, SelectionRule& rule);
std::string_view to_string(SelectionRule rule);

/// Options of one height-field fit with model selection.
struct FitOptions {
  VbOptions vb;                                             // priors and convergence (Eq. 26)
  SelectionRule selection = SelectionRule::first_increase;  // the paper's rule by default
  int min_lattice = 4;                    // smallest lattice side tried (one bicubic patch)
  int max_lattice = 12;                   // largest lattice side ever tried
  double max_coefficient_fraction = 0.5;  // never fit m*m > fraction * points (keeps I >= 2N)
};

/// Outcome of a fit. Every status other than `ok` leaves sigma NaN and m = 0.
enum class FitStatus {
  ok,                    // sigma and m are valid
  too_few_points,        // fewer than min_lattice^2 / max_coefficient_fraction points
  invalid_radius,        // r <= 0 or not finite
  non_finite_input,      // some coordinate is NaN or infinite
  degenerate_footprint,  // the xy positions are collinear or coincide: no surface to fit
  not_converged,         // the fixed point did not converge for the selected lattice
};
std::string_view to_string(FitStatus status);

/// One tried lattice size: Fig. 1 of the paper, for a surface.
struct LatticeTrial {
  int m;           // lattice side
  double sigma;    // sigma_surf = sqrt(b / a), units of z
  double c_kl;     // KL cost
  int iterations;  // fixed-point updates
  bool converged;  // the fixed point met the tolerance
};

/// Result of fit_height_field.
struct HeightFieldFit {
  FitStatus status = FitStatus::ok;
  double sigma = 0.0;                // noise standard deviation of the selected model, units of z
  double gamma = 0.0;                // noise precision E[gamma] of the selected model
  int m = 0;                         // selected lattice side
  double c_kl = 0.0;                 // C_KL of the selected model
  int iterations = 0;                // fixed-point updates of the selected model
  std::vector<LatticeTrial> trials;  // every tried m, in order
};

/// The largest lattice side check_fit_options accepts: a fit solves systems of m^2 unknowns.
inline constexpr int kMaxLattice = 64;

/// Throws std::invalid_argument naming the first option out of range: min_lattice in
/// [4, kMaxLattice] (the bicubic basis needs 4), max_lattice in [min_lattice, kMaxLattice],
/// max_coefficient_fraction in (0, 1], and the VbOptions: alpha_w_factor and tolerance finite and
/// > 0, a0 and b0_factor finite and >= 0, max_iterations >= 1.
void check_fit_options(const FitOptions& options);

/// Fits a height field to `points` (local frame: x, y in [-r, r], z the height, all in one
/// length unit) and selects the lattice size by C_KL. Never throws on bad data: the status
/// says why no estimate was made. Options out of range throw (check_fit_options).
HeightFieldFit fit_height_field(std::span<const Eigen::Vector3d> points, double r,
                                const FitOptions& options = {});

/// Largest lattice side that `point_count` points may support under `options`.
int max_admissible_lattice(int point_count, const FitOptions& options);

}  // namespace vbnoise
