// The diff method over a schedule of fits (docs/method-notes.md, "Home predictions"): each
// point is predicted once, in the fit of its own leaf cell (its home fit), and every fit pools
// the pseudo-residuals of its members, wherever they were predicted.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "vbnoise/estimate.hpp"
#include "vbnoise/fit_input.hpp"
#include "vbnoise/merge.hpp"

namespace vbnoise {

/// Which fits of a diff schedule do what. The fits are listed in three groups: those whose sigma
/// is wanted (a tile's own fits), then the home fits of their members, then the home fits of
/// those fits' members; untiled, every fit is in the first group.
struct DiffFitGroups {
  std::size_t pooled = 0;   // fits [0, pooled) pool their members' pseudo-residuals
  std::size_t checked = 0;  // fits [0, checked) predict again without their wild points
};

/// Runs diff on the fits `inputs` over `points` (input units), in three passes, each in
/// parallel and in batches that report progress as "fits":
/// 1. every fit predicts, in its own frame, its members i whose home fit it is
///    (home[i] == its index; Schedule::kNoHome for a point that no fit is home to);
/// 2. each fit j < groups.checked marks its members' wild points (wild_points over their
///    pass-one pseudo-residuals) and predicts again, without them, the points it is home to
///    whose candidates held one;
/// 3. each fit j < groups.pooled pools its members' pseudo-residuals, weighted by its bell at
///    their tangential distance (pool_residuals).
/// records[j] is fit j's outcome for j < pooled (sigma in input units, NaN unless ok). Threads
/// never change the result: each point is predicted by its home fit only, and each pool reads
/// in member order. Returns false when progress cancels.
/// `copies[i]`, when not empty, is how many points share point i's position: each weighs
/// 1 / copies in its fits' pools, so that one position counts once (80 copies of one point had
/// outweighed their neighbours). Empty says that no two points share one: the predictions then
/// skip their search for copies.
bool diff_fits(std::span<const Eigen::Vector3d> points, std::span<const FitInput> inputs,
               std::span<const std::uint32_t> home, const DiffFitGroups& groups,
               const EstimateOptions& options, std::vector<FitRecord>& records,
               std::span<const std::uint32_t> copies = {});

}  // namespace vbnoise
