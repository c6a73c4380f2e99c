#include "exchange.hpp"

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cstddef>

#include "bytes.hpp"

namespace vbnoise::mpi {

int rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int ranks() {
  int p = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  return p;
}

namespace {

/// Most bytes one rank sends one peer in one round: the P pieces of a round then have int
/// displacements.
std::uint64_t piece_size(int p) {
  return static_cast<std::uint64_t>(INT_MAX) / static_cast<std::uint64_t>(p);
}

std::uint64_t rounds_for(std::uint64_t bytes, std::uint64_t piece) {
  return (bytes + piece - 1) / piece;
}

}  // namespace

std::vector<std::string> exchange(const std::vector<std::string>& send) {
  const int p = ranks();
  std::vector<std::uint64_t> send_sizes(p), receive_sizes(p);
  for (int r = 0; r < p; ++r) send_sizes[r] = send[r].size();
  MPI_Alltoall(send_sizes.data(), 1, MPI_UINT64_T, receive_sizes.data(), 1, MPI_UINT64_T,
               MPI_COMM_WORLD);
  const std::uint64_t piece = piece_size(p);
  std::uint64_t rounds = 0;
  for (int r = 0; r < p; ++r) {
    rounds =
        std::max({rounds, rounds_for(send_sizes[r], piece), rounds_for(receive_sizes[r], piece)});
  }
  MPI_Allreduce(MPI_IN_PLACE, &rounds, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);

  std::vector<std::string> received(p);
  for (int r = 0; r < p; ++r) received[r].resize(receive_sizes[r]);
  std::vector<int> send_counts(p), send_displs(p), receive_counts(p), receive_displs(p);
  std::string send_buffer, receive_buffer;
  for (std::uint64_t round = 0; round < rounds; ++round) {
    const std::uint64_t start = round * piece;
    auto part = [&](std::uint64_t size) {
      return static_cast<int>(size > start ? std::min(piece, size - start) : 0);
    };
    int send_total = 0, receive_total = 0;
    for (int r = 0; r < p; ++r) {
      send_counts[r] = part(send_sizes[r]);
      send_displs[r] = send_total;
      send_total += send_counts[r];
      receive_counts[r] = part(receive_sizes[r]);
      receive_displs[r] = receive_total;
      receive_total += receive_counts[r];
    }
    send_buffer.resize(static_cast<std::size_t>(send_total));
    for (int r = 0; r < p; ++r) {
      std::copy_n(send[r].data() + (send_counts[r] ? start : 0), send_counts[r],
                  send_buffer.data() + send_displs[r]);
    }
    receive_buffer.resize(static_cast<std::size_t>(receive_total));
    MPI_Alltoallv(send_buffer.data(), send_counts.data(), send_displs.data(), MPI_BYTE,
                  receive_buffer.data(), receive_counts.data(), receive_displs.data(), MPI_BYTE,
                  MPI_COMM_WORLD);
    for (int r = 0; r < p; ++r) {
      if (receive_counts[r] == 0) continue;
      std::copy_n(receive_buffer.data() + receive_displs[r], receive_counts[r],
                  received[r].data() + start);
    }
  }
  return received;
}

std::vector<std::string> all_gather(const std::string& mine) {
  return exchange(std::vector<std::string>(ranks(), mine));
}

std::vector<std::string> gather(const std::string& mine, int root) {
  std::vector<std::string> send(ranks());
  send[root] = mine;
  return exchange(send);
}

void broadcast(std::string& bytes, int root) {
  std::uint64_t size = bytes.size();
  MPI_Bcast(&size, 1, MPI_UINT64_T, root, MPI_COMM_WORLD);
  bytes.resize(size);
  const std::uint64_t piece = INT_MAX;
  for (std::uint64_t start = 0; start < size; start += piece) {
    MPI_Bcast(bytes.data() + start, static_cast<int>(std::min(piece, size - start)), MPI_BYTE, root,
              MPI_COMM_WORLD);
  }
}

bool any_rank(bool flag) {
  int value = flag ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  return value != 0;
}

std::uint64_t sum_over_ranks(std::uint64_t value) {
  MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  return value;
}

void sum_over_ranks(std::vector<std::int64_t>& values) {
  const std::size_t piece = INT_MAX;
  for (std::size_t start = 0; start < values.size(); start += piece) {
    MPI_Allreduce(MPI_IN_PLACE, values.data() + start,
                  static_cast<int>(std::min(piece, values.size() - start)), MPI_INT64_T, MPI_SUM,
                  MPI_COMM_WORLD);
  }
}

void unite_over_ranks(std::vector<long>& values) {
  std::string mine;
  ByteWriter(mine).put_array(values.data(), values.size());
  values.clear();
  for (const std::string& theirs : all_gather(mine)) {
    const std::size_t before = values.size();
    values.resize(before + theirs.size() / sizeof(long));
    ByteReader(theirs).get_array(values.data() + before, theirs.size() / sizeof(long));
  }
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
}

}  // namespace vbnoise::mpi
