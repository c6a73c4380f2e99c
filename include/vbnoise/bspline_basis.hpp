// Uniform cubic B-spline basis on the square [-r, r]^2 (method.md §1, the paper's Eq. 6-8).
#pragma once

#include <array>
#include <cstdint>

namespace vbnoise {

/// One non-zero basis function at a point: flat lattice index w[l + m*k] (Eq. 7) and weight.
struct BasisTerm {
  std::int32_t index;  // l + m * k, l along x, k along y
  double weight;       // B_{l,k}(x, y), in [0, 1]
};

/// The 16 non-zero tensor-product basis values at one point (Eq. 8).
using BasisRow = std::array<BasisTerm, 16>;

/// The four non-zero uniform cubic B-spline values at local parameter u in [0, 1].
/// Output: values for the lattice indices span, span+1, span+2, span+3; they sum to 1.
std::array<double, 4> cubic_bspline_weights(double u);

/// Knot span and local parameter of coordinate x on [-r, r] split into `spans` equal spans.
/// The edges belong to the domain: x = r falls in the last span with u = 1.
/// Coordinates outside [-r, r] are clamped onto the edge. Requires r > 0, spans >= 1.
struct SpanCoordinate {
  int span;  // 0 .. spans-1
  double u;  // in [0, 1]
};
SpanCoordinate span_coordinate(double x, double r, int spans);

/// Sparse basis row of point (x, y) for an m x m lattice (m >= 4) on [-r, r]^2.
/// Inputs: x, y in the units of r; m = n + 4 coefficients per axis (n + 1 knot spans).
BasisRow basis_row(double x, double y, double r, int m);

/// Value of the spline with flat coefficients w (size m*m) at (x, y).
double evaluate_spline(const double* w, double x, double y, double r, int m);

}  // namespace vbnoise
