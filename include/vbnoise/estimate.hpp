// The main job: the per-point noise of a whole point set (the paper's Section 5).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <span>
#include <string_view>
#include <vector>

#include "vbnoise/diff_fit.hpp"
#include "vbnoise/merge.hpp"
#include "vbnoise/model_selection.hpp"
#include "vbnoise/peers.hpp"
#include "vbnoise/schedule.hpp"

namespace vbnoise {

/// Where the tangent planes come from.
enum class NormalSource {
  automatic,  // the input's normals when it has them, else PCA
  given,      // the input's normals (an error when it has none; the peers take PCA's anyway)
  pca,        // PCA of the k nearest neighbours, ignoring any input normals
};
bool parse_normal_source(std::string_view text, NormalSource& source);

/// Called from the calling thread with a stage name and the fraction of that stage done, in
/// [0, 1]: "schedule" then "fits" for an untiled run ("fits" alone for the peers), "tiles" over a
/// run of several tiles (estimate_noise_tiled), "binning" then "tiles" out of core
/// (estimate_out_of_core). Return false to cancel: the run then returns early with `cancelled`
/// set and no per-point output.
using ProgressCallback = std::function<bool(std::string_view stage, double fraction)>;

/// The ranges check_estimate_options accepts (the CLI's and Python's as well).
inline constexpr int kMaxK = 100000;      // k: 1 (3, 6 or 15 for the peers) to this
inline constexpr int kMaxThreads = 1024;  // threads: 0 (all cores) to this
/// Points spanning more than this (input units) are refused: their squared distances would
/// overflow (1e150^2 = 1e300 of the double range's 1.8e308), and the k-d tree and the fits
/// would see infinities.
inline constexpr double kMaxExtent = 1e150;
/// Points spanning less than this (but not 0) are refused too: their squared distances would
/// fall below the smallest normal double (1e-150^2 = 1e-300), and d would read 0.
inline constexpr double kMinExtent = 1e-150;
/// Points farther than this from the origin (input units, in any coordinate) are refused: a
/// midpoint or a sum of two near the double range's end (1.8e308) overflows, and the schedule's
/// cells would be infinite. Far below it, translations change nothing.
inline constexpr double kMaxCoordinate = 1e300;

/// Options of estimate_noise. The defaults are the paper's, except the method (diff, see
/// docs/method-notes.md; NoiseMethod::vb is the paper's) and sheet_gap (the paper takes the whole
/// prism, sheet_gap = infinity; README, "Which points a fit sees").
struct EstimateOptions {
  NoiseMethod method = NoiseMethod::diff;          // diff, vb, or a simple peer (plane, jet2,
                                                   // jet4)
  int k = 100;                                     // neighbours that set each fit's radius r
  double lmax_step = 0.1;                          // schedule thresholds Lmax = 0.1, 0.2, ..., 1
  double sheet_gap = 0.15;                         // height gap (units of r) that ends a sheet
  NormalSource normals = NormalSource::automatic;  // tangent planes: given or PCA
  FitOptions fit;                                  // VB priors and lattice selection per fit
  DiffOptions diff;                                // predictions of the diff method per fit
  int threads = 0;                                 // worker threads, 0 = all cores; never changes
                                                   // the result
  ProgressCallback progress;                       // optional progress and cancel
};

/// Wall time of each stage, in seconds; 0 for a stage not timed on its own. vb times all five.
/// diff and the peers run as one tile, which times the recentring (index), then spacing,
/// schedule and fits together (fits), then the merge. A run of several tiles
/// (estimate_noise_tiled, out of core) interleaves the stages tile by tile and reports all of
/// them as fits.
struct StageTimes {
  double index = 0.0;     // recentring, and for vb the k-d tree
  double spacing = 0.0;   // d: mean distance to the nearest point at another position (vb)
  double schedule = 0.0;  // choosing centres and their neighbourhoods (vb; sequential)
  double fits = 0.0;      // the local fits (parallel), or the peer's whole computation
  double merge = 0.0;     // Eq. 27-29 in schedule order
};

/// Everything estimate_noise produces.
/// With a peer method only sigma, mean_spacing and times (fits: the peer's time) are filled;
/// lattice only with vb.
struct NoiseEstimate {
  std::vector<double> sigma;         // per point, input units; NaN where no fit gave an estimate
  std::vector<double> lattice;       // per point, bell-weighted mean lattice side m (vb only)
  std::vector<double> coverage;      // per point, L of Eq. 28, >= 1 after every sweep (diff, vb)
  std::vector<FitRecord> fits;       // per fit, in schedule order (diff, vb)
  double mean_spacing = 0.0;         // d: mean distance to the nearest point at another
                                     // position (copies aside), input units
  std::size_t without_estimate = 0;  // points with NaN sigma
  bool normals_given = false;        // the frames used the input's normals
  bool cancelled = false;            // the progress callback stopped the run
  std::size_t schedule_precomputed = 0;  // neighbourhoods the schedule computed ahead (vb)
  std::size_t schedule_wasted = 0;       // of those, points that did not become centres
  std::size_t schedule_in_order = 0;     // centres computed serially, at their turn
  StageTimes times;
};

/// The checks of the options alone (k for the method, threads, lmax_step, sheet_gap, diff's
/// options and the fit's (check_fit_options), whichever the method, in the ranges above); throws
/// std::invalid_argument with the reason.
void check_estimate_options(const EstimateOptions& options);

/// Throws std::invalid_argument when the box [lo, hi] spans more than kMaxExtent (or NaN), or
/// less than kMinExtent but more than 0, or reaches beyond kMaxCoordinate from the origin.
void check_extent(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

/// The checks of estimate_noise's input, the options' included; throws std::invalid_argument
/// as described there.
void check_estimate_input(std::span<const Eigen::Vector3d> positions,
                          std::span<const Eigen::Vector3d> normals, const EstimateOptions& options);

/// With NormalSource::given, throws std::invalid_argument naming point `first + i` (counted from
/// 0) for the first of `normals` that is zero or not finite: `auto` takes PCA's normal there, but
/// `given` had done so silently while the summary said "given". Nothing for other sources, nor
/// for the peers, which take PCA planes whatever the source.
void check_given_normals(std::span<const Eigen::Vector3d> normals, const EstimateOptions& options,
                         std::uint64_t first = 0);

/// Estimates the noise standard deviation at every point of `positions` (any units).
/// `normals` is empty or one vector per point. Computation happens on a copy recentred on the
/// bounding-box centre, so georeferenced coordinates keep their precision.
/// Throws std::invalid_argument when the set has fewer than k + 1 points, all points
/// coincide, a coordinate is not finite, the points span more than kMaxExtent, normals are
/// required but absent, sizes disagree, or an option is out of range (check_estimate_options).
NoiseEstimate estimate_noise(std::span<const Eigen::Vector3d> positions,
                             std::span<const Eigen::Vector3d> normals,
                             const EstimateOptions& options = {});

}  // namespace vbnoise
