// A check for the floating-point options of every command: CLI11's Range and PositiveNumber let
// NaN through (they test v < lo || v > hi, which NaN fails), and a NaN --cancel crashed
// `generate`.
#pragma once

#include <CLI/CLI.hpp>

namespace vbnoise::cli {

/// Accepts a finite number in [lo, hi]; "nan", "inf" and anything else is a usage error naming
/// the value and the range.
CLI::Validator finite_range(double lo, double hi);

/// Accepts a finite number above 0.
CLI::Validator positive_finite();

}  // namespace vbnoise::cli
