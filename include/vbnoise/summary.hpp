// The summary of an estimate that `vbnoise estimate` prints and writes with --json, and that
// the Python module's Estimate.summary() returns: one implementation for both.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "vbnoise/estimate.hpp"

namespace vbnoise {

/// What the summary says besides the estimate itself.
struct SummaryContext {
  std::string input;                    // the input file as given (empty from Python)
  std::string output;                   // the output file (empty from Python)
  std::string method;                   // the method's name, as parse_noise_method takes it
  int k = 100;                          // neighbours per fit radius
  std::size_t points = 0;               // points of the input, selected or not
  std::size_t selected_points = 0;      // points estimated (fewer with a class selection)
  double read_s = 0.0;                  // seconds spent reading the input
  double write_s = 0.0;                 // seconds spent writing the outputs
  std::vector<double> point_source_id;  // per point of the input, or empty: no per-source part
};

/// sigma (input units) over the points of one point source ID (a LiDAR flight line).
struct SourceSigma {
  long id = 0;             // the point source ID
  std::size_t points = 0;  // points with this ID
  std::size_t count = 0;   // of those, points with an estimate (finite sigma)
  double mean = 0.0;       // mean sigma over `count` (NaN when count is 0)
  double median = 0.0;     // median sigma
  double p95 = 0.0;        // 95th percentile, linear between order statistics
};

/// One SourceSigma per point source ID, in increasing ID order.
std::vector<SourceSigma> sigma_by_source(const std::vector<double>& sigma,
                                         const std::vector<double>& point_source_id);

/// The summary as JSON text (keys in a fixed order; the same for the CLI and Python).
std::string summary_json(const NoiseEstimate& estimate, const SummaryContext& context);

/// The summary as the CLI prints it, one "key: value" line each.
std::string summary_text(const NoiseEstimate& estimate, const SummaryContext& context);

}  // namespace vbnoise
