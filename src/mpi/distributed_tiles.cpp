#include "distributed_tiles.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "bytes.hpp"
#include "collective_step.hpp"
#include "exchange.hpp"
#include "messages.hpp"
#include "tile_assignment.hpp"

namespace vbnoise::mpi {

std::uint64_t share_begin(std::uint64_t count, int ranks, int r) {
  return static_cast<std::uint64_t>(static_cast<unsigned __int128>(count) *
                                    static_cast<unsigned>(r) / static_cast<unsigned>(ranks));
}

namespace {

/// The tiles of the run, the same on every rank: key order, core point counts, ranks, halos.
struct TileTable {
  std::vector<CellKey> keys;
  std::vector<std::uint64_t> counts;
  std::vector<int> owner;
  std::vector<double> halo;  // the halo each tile has now
  std::map<CellKey, std::size_t, CellKeyLess> index;
};

/// What the run agrees on.
struct Run {
  GlobalFrame frame;
  TileGrid grid;
  Box cloud_box;  // recentred bounding box
  EstimateOptions options;
  bool normals = false;  // the input has normals
  bool lattice = false;  // vb: a lattice per point
  int rank = 0, ranks = 1;
};

/// A tile this rank computes.
struct OwnTile {
  std::size_t index = 0;  // in the TileTable
  TilePoints points;
  TileFits fits;
  bool done = false;
};

/// The tile list: each rank's (key, count) pairs, gathered and merged by key.
TileTable tile_table(const LocalPoints& local, const Run& run,
                     std::vector<Eigen::Vector3d>& recentred) {
  std::map<CellKey, std::uint64_t, CellKeyLess> counts;
  recentred.resize(local.positions.size());
  for (std::size_t i = 0; i < local.positions.size(); ++i) {
    recentred[i] = local.positions[i] - run.frame.middle;
    ++counts[run.grid.tile_of(recentred[i])];
  }
  std::string mine;
  ByteWriter w(mine);
  for (const auto& [key, count] : counts) {
    w.put_array(key.data(), 3);
    w.put(count);
  }
  counts.clear();
  for (const std::string& theirs : all_gather(mine)) {
    ByteReader r(theirs);
    while (!r.done()) {
      CellKey key;
      r.get_array(key.data(), 3);
      counts[key] += r.get<std::uint64_t>();
    }
  }
  TileTable table;
  for (const auto& [key, count] : counts) {
    table.index.emplace(key, table.keys.size());
    table.keys.push_back(key);
    table.counts.push_back(count);
  }
  table.owner = assign_tiles(table.counts, run.ranks);
  return table;
}

/// Merges points that arrived for a tile into it: ids increasing, recentred, core flags, and
/// `loaded` for the tile's current halo (all of space once it holds the whole cloud), as the
/// in-memory driver gathers a tile.
void merge_arrivals(OwnTile& tile, std::vector<PointMessage>& arrivals, const TileTable& table,
                    const Run& run) {
  std::sort(arrivals.begin(), arrivals.end(),
            [](const PointMessage& a, const PointMessage& b) { return a.id < b.id; });
  const CellKey& key = table.keys[tile.index];
  TilePoints old = std::move(tile.points);
  TilePoints& now = tile.points;
  now = {};
  const std::size_t total = old.ids.size() + arrivals.size();
  now.ids.reserve(total);
  now.positions.reserve(total);
  now.core.reserve(total);
  if (run.normals) now.normals.reserve(total);
  std::size_t a = 0, b = 0;
  while (a < old.ids.size() || b < arrivals.size()) {
    if (b == arrivals.size() || (a < old.ids.size() && old.ids[a] < arrivals[b].id)) {
      now.ids.push_back(old.ids[a]);
      now.positions.push_back(old.positions[a]);
      if (run.normals) now.normals.push_back(old.normals[a]);
      now.core.push_back(old.core[a]);
      ++a;
      continue;
    }
    const PointMessage& p = arrivals[b++];
    if (!now.ids.empty() && now.ids.back() == p.id) continue;  // never sent twice; be safe
    const Eigen::Vector3d recentred = p.position - run.frame.middle;
    now.ids.push_back(p.id);
    now.positions.push_back(recentred);
    if (run.normals) now.normals.push_back(p.normal);
    now.core.push_back((run.grid.tile_of(recentred) == key).all() ? 1 : 0);
  }
  now.loaded = run.grid.core(key, table.halo[tile.index]);
  // A halo past the whole cloud misses nothing, however far a neighbourhood reaches.
  if ((now.loaded.lo.array() < run.cloud_box.lo.array()).all() &&
      (now.loaded.hi.array() > run.cloud_box.hi.array()).all()) {
    now.loaded = Box{};
  }
}

/// Sends every point of this rank's share to the ranks of the `selected` tiles whose box (core
/// widened by the tile's halo) holds it, but not those already sent, in the box of halo
/// `previous[t]` (negative: none), and merges what arrives into this rank's tiles.
void send_points(const LocalPoints& local, const std::vector<Eigen::Vector3d>& recentred,
                 const std::vector<std::size_t>& selected, const std::vector<double>& previous,
                 const TileTable& table, const Run& run, std::vector<OwnTile>& own,
                 const std::vector<std::size_t>& own_slot) {
  std::vector<char> is_selected(table.keys.size(), 0);
  std::vector<Box> box(table.keys.size()), old_box(table.keys.size());
  double reach = 0.0;
  for (std::size_t t : selected) {
    is_selected[t] = 1;
    box[t] = run.grid.core(table.keys[t], table.halo[t]);
    if (previous[t] >= 0.0) old_box[t] = run.grid.core(table.keys[t], previous[t]);
    reach = std::max(reach, table.halo[t]);
  }
  std::vector<std::string> out(run.ranks);
  auto offer = [&](std::size_t t, std::size_t i) {
    const Eigen::Vector3d& p = recentred[i];
    if (!box[t].contains(p)) return;
    if (previous[t] >= 0.0 && old_box[t].contains(p)) return;
    PointMessage message;
    message.tile = t;
    message.id = local.begin + i;
    message.position = local.positions[i];
    if (run.normals) message.normal = local.normals[i];
    append_point(out[table.owner[t]], message, run.normals);
  };
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(reach);
  for (std::size_t i = 0; i < recentred.size() && !selected.empty(); ++i) {
    // The tiles near the point, one tile more on every side against rounding.
    const CellKey first = run.grid.tile_of(recentred[i] - margin) - 1;
    const CellKey last = run.grid.tile_of(recentred[i] + margin) + 1;
    const double near = double(last[0] - first[0] + 1) * double(last[1] - first[1] + 1) *
                        double(last[2] - first[2] + 1);
    if (near > double(selected.size())) {
      for (std::size_t t : selected) offer(t, i);
      continue;
    }
    CellKey key;
    for (key[0] = first[0]; key[0] <= last[0]; ++key[0]) {
      for (key[1] = first[1]; key[1] <= last[1]; ++key[1]) {
        for (key[2] = first[2]; key[2] <= last[2]; ++key[2]) {
          const auto at = table.index.find(key);
          if (at != table.index.end() && is_selected[at->second]) offer(at->second, i);
        }
      }
    }
  }
  std::vector<std::vector<PointMessage>> arrivals(own.size());
  for (const std::string& bytes : exchange(out)) {
    for (PointMessage& point : read_points(bytes, run.normals)) {
      arrivals[own_slot[point.tile]].push_back(std::move(point));
    }
  }
  for (std::size_t slot = 0; slot < own.size(); ++slot) {
    if (!is_selected[own[slot].index]) continue;
    merge_arrivals(own[slot], arrivals[slot], table, run);
  }
}

/// The indices of every rank's `mine`, merged in increasing order.
std::vector<std::size_t> gather_indices(const std::vector<std::size_t>& mine) {
  std::string bytes;
  ByteWriter w(bytes);
  for (std::size_t t : mine) w.put(static_cast<std::uint64_t>(t));
  std::vector<std::size_t> all;
  for (const std::string& theirs : all_gather(bytes)) {
    ByteReader r(theirs);
    while (!r.done()) all.push_back(r.get<std::uint64_t>());
  }
  std::sort(all.begin(), all.end());
  return all;
}

/// The rank that read point `id`.
int reader_of(std::uint64_t id, const std::vector<std::uint64_t>& begins) {
  return static_cast<int>(std::upper_bound(begins.begin(), begins.end(), id) - begins.begin()) - 1;
}

/// One tile: estimate_noise itself on rank 0, as estimate_noise_tiled does (vb's untiled merge
/// order kept), the points gathered there and the results sent home.
DistributedEstimate single_tile(const LocalPoints& local, std::uint64_t count, const Run& run,
                                const std::vector<std::uint64_t>& begins) {
  DistributedEstimate result;
  result.tiles = 1;
  std::string mine;
  ByteWriter w(mine);
  // Vector3d is three doubles, contiguous in a vector.
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double));
  if (!local.positions.empty()) {
    w.put_array(local.positions.front().data(), 3 * local.positions.size());
    if (run.normals) w.put_array(local.normals.front().data(), 3 * local.normals.size());
  }
  const std::vector<std::string> shares = gather(mine, 0);
  std::vector<std::string> out(run.ranks);
  collective_step([&] {
    if (run.rank != 0) return;
    std::vector<Eigen::Vector3d> positions(count), normals(run.normals ? count : 0);
    for (int r = 0; r < run.ranks; ++r) {
      const std::size_t n = begins[r + 1] - begins[r];
      if (n == 0) continue;
      ByteReader reader(shares[r]);
      reader.get_array(positions[begins[r]].data(), 3 * n);
      if (run.normals) reader.get_array(normals[begins[r]].data(), 3 * n);
    }
    result.whole = estimate_noise(positions, normals, run.options);
    result.fits = std::move(result.whole.fits);
    for (int r = 0; r < run.ranks; ++r) {
      ByteWriter back(out[r]);
      const std::size_t n = begins[r + 1] - begins[r];
      back.put_array(result.whole.sigma.data() + begins[r], n);
      if (run.lattice) back.put_array(result.whole.lattice.data() + begins[r], n);
    }
    result.whole.sigma = {};
    result.whole.lattice = {};
    result.whole.coverage = {};
  });
  const std::vector<std::string> back = exchange(out);
  ByteReader reader(back[0]);
  result.sigma.resize(local.positions.size());
  reader.get_array(result.sigma.data(), result.sigma.size());
  if (run.lattice) {
    result.lattice.resize(local.positions.size());
    reader.get_array(result.lattice.data(), result.lattice.size());
  }
  return result;
}

}  // namespace

DistributedEstimate estimate_distributed(const LocalPoints& local, std::uint64_t count,
                                         const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                         const EstimateOptions& options,
                                         const TileOptions& tile_options, bool fits) {
  Run run;
  run.rank = rank();
  run.ranks = ranks();
  run.frame = global_frame(lo, hi, count, options.k);
  run.grid = tile_grid(run.frame, tile_options, options.k);
  run.cloud_box = {lo - run.frame.middle, hi - run.frame.middle};
  run.options = options;
  run.options.progress = {};
  run.normals = !local.normals.empty();
  run.normals = any_rank(run.normals);  // a rank with no points has no normals either
  run.lattice = options.method == NoiseMethod::vb;
  std::vector<std::uint64_t> begins(run.ranks + 1);
  for (int r = 0; r <= run.ranks; ++r) begins[r] = share_begin(count, run.ranks, r);

  std::vector<Eigen::Vector3d> recentred;
  TileTable table = tile_table(local, run, recentred);
  if (table.keys.size() == 1) return single_tile(local, count, run, begins);

  DistributedEstimate result;
  result.tiles = table.keys.size();
  result.tile_size = run.grid.cell * double(run.grid.cells_per_tile);
  std::vector<OwnTile> own;
  std::vector<std::size_t> own_slot(table.keys.size(), 0), everything(table.keys.size());
  for (std::size_t t = 0; t < table.keys.size(); ++t) {
    everything[t] = t;
    if (table.owner[t] != run.rank) continue;
    own_slot[t] = own.size();
    own.emplace_back().index = t;
  }
  table.halo.assign(table.keys.size(), first_halo(run.frame, tile_options));
  std::vector<double> previous(table.keys.size(), -1.0);
  send_points(local, recentred, everything, previous, table, run, own, own_slot);

  // Phase one, tile by tile; the tiles whose computations reached past their halo double it,
  // fetch the points of the wider box and start again, until none does.
  const bool scheduled = is_scheduled(options.method);
  std::vector<std::string> fits_out(run.ranks);
  while (true) {
    std::vector<std::size_t> widened;
    collective_step([&] {
      for (OwnTile& tile : own) {
        if (tile.done) continue;
        tile.fits = tile_fits(tile.points, run.frame, run.options);
        if (tile.fits.escaped > 0) {
          tile.fits = {};
          widened.push_back(tile.index);
          continue;
        }
        tile.done = true;
        for (const ExportedFit& fit : exported_fits(tile.points, tile.fits, run.grid)) {
          const std::size_t destination = table.index.at(fit.tile);
          append_fit(fits_out[table.owner[destination]], destination, fit.fit);
        }
        if (fits) {
          for (FitRecord record : tile.fits.records) {
            record.centre = static_cast<std::uint32_t>(tile.points.ids[record.centre]);
            result.fits.push_back(record);
          }
        }
        tile.fits.inputs = {};  // phase two needs the sums, not the neighbourhoods
      }
    });
    const std::vector<std::size_t> all_widened = gather_indices(widened);
    if (all_widened.empty()) break;
    result.widened += all_widened.size();
    for (std::size_t t : all_widened) {
      previous[t] = table.halo[t];
      table.halo[t] *= 2.0;
    }
    send_points(local, recentred, all_widened, previous, table, run, own, own_slot);
  }

  // Phase two: the fits shared with other tiles, then each core point's result, sent home.
  std::vector<std::vector<SharedFit>> imported(own.size());
  for (const std::string& bytes : exchange(fits_out)) {
    for (FitMessage& message : read_fits(bytes)) {
      imported[own_slot[message.tile]].push_back(std::move(message.fit));
    }
  }
  fits_out = {};
  SpacingSum spacing;
  std::uint64_t without_estimate = 0;
  bool normals_given = false;
  std::vector<std::string> results_out(run.ranks);
  collective_step([&] {
    for (std::size_t slot = 0; slot < own.size(); ++slot) {
      OwnTile& tile = own[slot];
      spacing.add(tile.fits.spacing);
      normals_given = normals_given || tile.fits.normals_given;
      if (scheduled) {
        add_imported(tile.points, run.frame, imported[slot], tile.fits.home_radius, options,
                     tile.fits.sums);
      }
      imported[slot] = {};
      const TileResult merged = finish_tile(tile.points, run.frame, tile.fits, options);
      without_estimate += merged.without_estimate;
      for (std::size_t j = 0; j < merged.ids.size(); ++j) {
        ResultMessage message;
        message.id = merged.ids[j];
        message.sigma = merged.sigma[j];
        if (run.lattice) message.lattice = merged.lattice[j];
        append_result(results_out[reader_of(message.id, begins)], message, run.lattice);
      }
      tile = {};
    }
  });
  // Every point gets a value in memory too, 0 where no tile's core holds it (none should).
  result.sigma.assign(local.positions.size(), 0.0);
  if (run.lattice) result.lattice.assign(local.positions.size(), 0.0);
  for (const std::string& bytes : exchange(results_out)) {
    for (const ResultMessage& message : read_results(bytes, run.lattice)) {
      result.sigma[message.id - local.begin] = message.sigma;
      if (run.lattice) result.lattice[message.id - local.begin] = message.lattice;
    }
  }

  // The run's totals: exact sums, so the order of the ranks does not matter.
  std::string mine;
  ByteWriter w(mine);
  w.put(spacing.units);
  w.put(spacing.count);
  SpacingSum total;
  for (const std::string& theirs : all_gather(mine)) {
    ByteReader r(theirs);
    SpacingSum part;
    part.units = r.get<__int128>();
    part.count = r.get<std::uint64_t>();
    total.add(part);
  }
  NoiseEstimate& whole = result.whole;
  whole.mean_spacing = total.mean(run.frame.unit);
  whole.without_estimate = sum_over_ranks(without_estimate);
  whole.normals_given = any_rank(normals_given);
  if (run.rank != 0) whole = {};
  return result;
}

}  // namespace vbnoise::mpi
