// What the ranks send each other, as bytes: points bound for a tile, fits shared between tiles,
// per-point results going home, fit records for the summary.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vbnoise/merge.hpp"
#include "vbnoise/tile_fits.hpp"

namespace vbnoise::mpi {

/// A point of the input sent to the rank of a tile whose core or halo holds it.
struct PointMessage {
  std::uint64_t tile = 0;  // the tile, by its index in the run's key-ordered tile list
  std::uint64_t id = 0;    // global id (input order)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // as read, not recentred
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();    // only with normals
};
void append_point(std::string& out, const PointMessage& point, bool normals);
std::vector<PointMessage> read_points(std::string_view bytes, bool normals);

/// A fit sent to the rank of the tile whose core points it covers.
struct FitMessage {
  std::uint64_t tile = 0;  // the destination tile's index
  SharedFit fit;
};
void append_fit(std::string& out, std::uint64_t tile, const SharedFit& fit);
std::vector<FitMessage> read_fits(std::string_view bytes);

/// A core point's result sent to the rank that read the point.
struct ResultMessage {
  std::uint64_t id = 0;
  double sigma = 0.0;
  double lattice = 0.0;  // only with a lattice (vb)
};
void append_result(std::string& out, const ResultMessage& result, bool lattice);
std::vector<ResultMessage> read_results(std::string_view bytes, bool lattice);

}  // namespace vbnoise::mpi
