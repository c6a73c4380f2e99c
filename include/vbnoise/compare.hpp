// Accuracy of a per-point noise estimate against the known truth of a synthetic set: the
// metrics that `vbnoise compare`, the validation scripts and the tests report.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace vbnoise {

/// One bin of the profile: the points whose truth falls in [truth_lo, truth_hi).
struct ProfileBin {
  double truth_lo = 0.0, truth_hi = 0.0;  // bin edges, input units (the last bin is closed)
  std::size_t count = 0;                  // points in the bin
  std::optional<double> mean_truth;       // mean true sigma, input units; empty for no points
  std::optional<double> mean_estimate;    // mean estimated sigma, input units; empty likewise
};

/// The metrics of an estimate against the truth. Undefined quantities are empty optionals.
struct ComparisonMetrics {
  std::size_t points = 0;             // pairs compared: estimate, truth (and displacement) finite
  std::size_t skipped = 0;            // pairs left out because one of their values is not finite
  double mean_spacing = 0.0;          // d, input units (given by the caller)
  double mean_estimate_over_d = 0.0;  // mean of estimate / d
  double variance_estimate_over_d = 0.0;   // population variance of estimate / d
  double mean_estimate = 0.0;              // input units
  double mean_truth = 0.0;                 // input units
  std::optional<double> displacement_rms;  // RMS of the applied displacements, input units
  /// mean(estimate) / reference - 1, where the reference is the displacement RMS when
  /// displacements are given, else the mean truth. Empty when the reference is 0. For a noise
  /// that varies over the points (a ramp) a perfect estimate reads low here (RMS > mean).
  std::optional<double> bias;
  /// RMS(estimate) / reference - 1, the reference the displacement RMS, else the truth's RMS:
  /// 0 for a perfect estimate of a noise that varies over the points too. Empty as bias.
  std::optional<double> rms_bias;
  std::optional<double> pearson;   // empty when either side is constant or fewer than 2 pairs
  std::optional<double> spearman;  // Pearson of the average ranks (ties share their mean rank)
  /// median over points with truth > 0 of |estimate - truth| / truth; empty when there are none.
  std::optional<double> median_relative_error;
  double rmse_over_d = 0.0;         // sqrt(mean((estimate - truth)^2)) / d
  std::vector<ProfileBin> profile;  // equal-width bins of the truth's range
};

/// Compares `estimate[i]` with `truth[i]` (same length, input units) for the points where both
/// (and `displacement[i]`, when given) are finite. `mean_spacing` is d (input units, > 0);
/// `displacement` is empty or holds the signed offsets actually applied (input units); the
/// profile has `bins` equal-width bins over [min truth, max truth] (all points in the first bin
/// when the truth is constant). Throws std::invalid_argument on mismatched lengths, d <= 0 or
/// bins < 1.
ComparisonMetrics compare_estimate(std::span<const double> estimate, std::span<const double> truth,
                                   double mean_spacing, std::span<const double> displacement = {},
                                   int bins = 10);

/// Pearson correlation of x and y (same length); empty when either is constant or n < 2.
std::optional<double> pearson_correlation(std::span<const double> x, std::span<const double> y);

/// Spearman rank correlation with average ranks for ties; empty as for Pearson.
std::optional<double> spearman_correlation(std::span<const double> x, std::span<const double> y);

/// The 1-based ranks of `values`, ties given the mean of the ranks they span.
std::vector<double> average_ranks(std::span<const double> values);

}  // namespace vbnoise
