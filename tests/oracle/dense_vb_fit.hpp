// The paper's VB iteration as written (Eq. 18-22 with a dense F and a dense solve per
// iteration). A test oracle and benchmark baseline only; the product uses fit_vb().
#pragma once

#include <Eigen/Core>
#include <span>

#include "vbnoise/vb_fit.hpp"

namespace vbnoise::oracle {

/// Same inputs, same fixed-point sequence and same stopping rule as vbnoise::fit_vb, but each
/// iteration forms Lambda = alpha_w I + g F F^T, inverts it densely and evaluates E_res from
/// the residual vector z - F^T wbar.
VbFit fit_vb_dense(std::span<const Eigen::Vector3d> points, double r, int m, const VbPriors& priors,
                   const VbOptions& options);

}  // namespace vbnoise::oracle
