#include "messages.hpp"

#include "bytes.hpp"

namespace vbnoise::mpi {

void append_point(std::string& out, const PointMessage& point, bool normals) {
  ByteWriter w(out);
  w.put(point.tile);
  w.put(point.id);
  w.put_array(point.position.data(), 3);
  if (normals) w.put_array(point.normal.data(), 3);
}

std::vector<PointMessage> read_points(std::string_view bytes, bool normals) {
  std::vector<PointMessage> points;
  const std::size_t size = 2 * sizeof(std::uint64_t) + (normals ? 6 : 3) * sizeof(double);
  points.reserve(bytes.size() / size);
  ByteReader r(bytes);
  while (!r.done()) {
    PointMessage& point = points.emplace_back();
    point.tile = r.get<std::uint64_t>();
    point.id = r.get<std::uint64_t>();
    r.get_array(point.position.data(), 3);
    if (normals) r.get_array(point.normal.data(), 3);
  }
  return points;
}

void append_fit(std::string& out, std::uint64_t tile, const SharedFit& fit) {
  ByteWriter w(out);
  w.put(tile);
  w.put(fit.centre_id);
  w.put_array(fit.centre.data(), 3);
  w.put(fit.radius);
  w.put(fit.sigma);
  w.put(fit.m);
  w.put(static_cast<std::int32_t>(fit.status));
  w.put(static_cast<std::uint64_t>(fit.members.size()));
  w.put_array(fit.members.data(), fit.members.size());
}

std::vector<FitMessage> read_fits(std::string_view bytes) {
  std::vector<FitMessage> fits;
  ByteReader r(bytes);
  while (!r.done()) {
    FitMessage& message = fits.emplace_back();
    message.tile = r.get<std::uint64_t>();
    SharedFit& fit = message.fit;
    fit.centre_id = r.get<std::uint64_t>();
    r.get_array(fit.centre.data(), 3);
    fit.radius = r.get<double>();
    fit.sigma = r.get<double>();
    fit.m = r.get<double>();
    fit.status = static_cast<FitStatus>(r.get<std::int32_t>());
    fit.members.resize(r.get<std::uint64_t>());
    r.get_array(fit.members.data(), fit.members.size());
  }
  return fits;
}

void append_result(std::string& out, const ResultMessage& result, bool lattice) {
  ByteWriter w(out);
  w.put(result.id);
  w.put(result.sigma);
  if (lattice) w.put(result.lattice);
}

std::vector<ResultMessage> read_results(std::string_view bytes, bool lattice) {
  std::vector<ResultMessage> results;
  results.reserve(bytes.size() / (sizeof(std::uint64_t) + (lattice ? 2 : 1) * sizeof(double)));
  ByteReader r(bytes);
  while (!r.done()) {
    ResultMessage& result = results.emplace_back();
    result.id = r.get<std::uint64_t>();
    result.sigma = r.get<double>();
    if (lattice) result.lattice = r.get<double>();
  }
  return results;
}

}  // namespace vbnoise::mpi
