// The difference-based local noise estimate (`--method diff`, docs/method-notes.md): every
// member of a fit's neighbourhood is predicted by a small polynomial through its tangentially
// nearest fellow members, leaving itself out, and the noise is the root mean pseudo-residual.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <span>
#include <vector>

#include "vbnoise/model_selection.hpp"

namespace vbnoise {

/// Options of fit_differences.
/// The ranges of DiffOptions' fields that check_estimate_options accepts (the CLI's and
/// Python's as well).
inline constexpr int kMaxDiffNeighbours = 1000;  // neighbours: 3 (6 for degree 2) to this
inline constexpr double kMinWeightRadius = 0.5;  // weight_radius: this to kMaxBellRadius
inline constexpr double kMaxBellRadius = 1e6;    // weight_radius and merge_radius, units of r
inline constexpr double kMaxSheetSplit = 0.999;  // sheet_split: 0 to this

struct DiffOptions {
  int neighbours = 10;         // s: tangentially nearest members that predict each member
  int degree = 1;              // polynomial of the prediction: 1 plane (3 terms), 2 quadric (6)
  double weight_radius = 4.0;  // support of the bell that weighs members, units of r
  double trim = 3.0;           // pseudo-residuals above trim^2 sigma^2 are left out (0: none)
  bool detrend = true;         // also try the heights minus the fit's sextic; keep the lower
  double exclude = 4.0;        // points whose own pseudo-residual is above exclude^2 sigma0^2
                               // (sigma0^2: the median over the fit / 0.4549) predict no other
                               // point (0: never)
  double merge_radius = 2.83;  // support of the bell that merges a fit into its members, units
                               // of r: about 2 sqrt 2, so that the bell is still 1/4 at the
                               // square's corners (sqrt 2 r); vb's is 1
  double sheet_split = 0.25;   // a fit keeps only the centre's group of its sheet when the
                               // heights about their quadric split in two groups leaving less
                               // than this share of their sum of squares within the groups:
                               // the walls of a thin shell (FitInputOptions; 0: never)
};

/// Result of fit_differences. sigma is NaN exactly when status is not ok.
struct DiffFit {
  FitStatus status = FitStatus::ok;
  double sigma = 0.0;  // noise standard deviation, units of z
  int residuals = 0;   // members that got a pseudo-residual (a well-posed prediction)
};

/// `points` are a neighbourhood in its centre's frame (x, y tangent, z height along the
/// normal, the centre at x = y = 0), `r` its radius. For each point q: the `neighbours`
/// others nearest to q in (x, y) (ties by index) fit z = poly(x - x_q, y - y_q) by least
/// squares; its value at q, a, predicts z_q with variance sigma^2 h (h = leverage of q, the
/// (0, 0) entry of (X^T X)^-1), so the pseudo-residual e = (z_q - a)^2 / (1 + h) has
/// expectation sigma^2 when the polynomial follows the surface over the spacing. sigma^2 is
/// the mean of e weighted by bell(|(x_q, y_q)|, weight_radius r) (the bell of Eq. 27, wider),
/// so that the estimate belongs to the centre as the VB fit's does (at 4 r a member at r weighs
/// 0.72 and a corner member 0.52: in `estimate` each member's pseudo-residual comes from its
/// home fit, where it lies near that fit's centre, so edge members are not extrapolations).
/// Then, for trim > 0, the mean is taken again over the e <= trim^2 sigma^2 only and divided by
/// E[chi2_1 | chi2_1 <= trim^2], until it settles: unbiased for Gaussian noise, while a sharp
/// edge or an outlier, whose pseudo-residuals are far above the noise, no longer drags sigma
/// up; and the members whose candidates held a wild point (wild_points) are predicted again
/// without the wild points, which spoil the predictions they take part in. Differences measure
/// the shape at the scale of the point spacing, not of r: curvature that a polynomial over r
/// would read as noise cancels. This is one neighbourhood on its own: `estimate` predicts each
/// point in its home fit only and pools there (diff_pooling.hpp), with predict_members and
/// pool_residuals. More than 2048 points are thinned to 2048, evenly in their order (only a block
/// of duplicates makes a neighbourhood that large; the search would visit it whole). Never throws:
/// too_few_points below neighbours + 1 points, invalid_radius for r <= 0 or not finite,
/// non_finite_input, degenerate_footprint when no prediction is well posed.
DiffFit fit_differences(std::span<const Eigen::Vector3d> points, double r,
                        const DiffOptions& options = {});

/// What fit_differences reports before any prediction: invalid_radius, too_few_points or
/// non_finite_input, else ok (the neighbourhood can be predicted and pooled).
FitStatus neighbourhood_status(std::span<const Eigen::Vector3d> points, double r,
                               const DiffOptions& options);

/// The two pseudo-residuals of one point predicted in one neighbourhood: of its heights as
/// they are, and of its heights minus the neighbourhood's trend (surface_trend; the raw one
/// where the neighbourhood carries no quadric, where the trend took more than nine tenths of
/// that prediction's noise, or when detrending is off). NaN when the point's prediction is not
/// well posed.
struct MemberResiduals {
  double raw = std::numeric_limits<double>::quiet_NaN();
  double detrended = std::numeric_limits<double>::quiet_NaN();
};

/// The pseudo-residuals of the `selected` points of a neighbourhood (indices into `points`),
/// each predicted from its tangentially nearest fellow members not marked in `excluded` (empty:
/// none) as in fit_differences; out[j] belongs to selected[j]. `reach`, when not empty,
/// receives the squared (x, y) distance from selected[j] to its farthest candidate (-1 with
/// none): a prediction can change when points are excluded only if one lies within it. Same
/// inputs as fit_differences; all NaN where it would fail. `repeats` false says that no two
/// points share a position, so that the search for copies is skipped (the same result).
void predict_members(std::span<const Eigen::Vector3d> points, double r, const DiffOptions& options,
                     std::span<const int> selected, std::span<const char> excluded,
                     std::span<MemberResiduals> out, std::span<double> reach = {},
                     bool repeats = true);

/// Whether one of the points `wild` (indices), other than `self`, lies within squared (x, y)
/// distance `reach` of points[self]: only then can the prediction of `self` change without the
/// wild points (predict_members' reach).
bool wild_within(std::span<const Eigen::Vector3d> points, std::span<const int> wild, int self,
                 double reach);

/// 1 for each point whose pseudo-residual (raw; NaN: none) is above exclude^2 times the
/// median of the finite ones / 0.4549 (the median of chi2_1): the wild points, which predict
/// no other point. All 0 for exclude <= 0, or when the median is 0.
std::vector<char> wild_points(std::span<const double> residuals, double exclude);

/// sigma from the pseudo-residuals of a fit's members, each with its bell weight, pooled as
/// fit_differences pools its own (bell-weighted mean, trimmed; the lower of raw and detrended).
/// Members with a NaN raw value or a weight <= 0 are left out. Status degenerate_footprint
/// when none is left.
DiffFit pool_residuals(std::span<const MemberResiduals> residuals, std::span<const double> weights,
                       const DiffOptions& options);

}  // namespace vbnoise
