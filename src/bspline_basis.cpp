#include "vbnoise/bspline_basis.hpp"

#include <algorithm>
#include <cmath>

namespace vbnoise {

std::array<double, 4> cubic_bspline_weights(double u) {
  const double u2 = u * u;
  const double u3 = u2 * u;
  const double v = 1.0 - u;
  return {v * v * v / 6.0, (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0,
          (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0, u3 / 6.0};
}

SpanCoordinate span_coordinate(double x, double r, int spans) {
  const double t = std::clamp((x + r) / (2.0 * r), 0.0, 1.0) * spans;
  // The closed right edge t == spans belongs to the last span (u = 1).
  const int span = std::min(static_cast<int>(std::floor(t)), spans - 1);
  return {span, t - span};
}

BasisRow basis_row(double x, double y, double r, int m) {
  const int spans = m - 3;
  const SpanCoordinate sx = span_coordinate(x, r, spans);
  const SpanCoordinate sy = span_coordinate(y, r, spans);
  const std::array<double, 4> bx = cubic_bspline_weights(sx.u);
  const std::array<double, 4> by = cubic_bspline_weights(sy.u);
  BasisRow row{};
  for (int k = 0; k < 4; ++k) {
    for (int l = 0; l < 4; ++l) {
      row[4 * k + l] = {static_cast<std::int32_t>((sx.span + l) + m * (sy.span + k)),
                        bx[l] * by[k]};
    }
  }
  return row;
}

double evaluate_spline(const double* w, double x, double y, double r, int m) {
  double value = 0.0;
  for (const BasisTerm& term : basis_row(x, y, r, m)) value += term.weight * w[term.index];
  return value;
}

}  // namespace vbnoise
