// The collective moves of vbnoise-mpi over MPI_COMM_WORLD, on byte strings: every rank calls
// each function at the same point, and any size goes (messages past MPI's int counts are sent
// in several rounds).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vbnoise::mpi {

/// This process's rank and the number of ranks.
int rank();
int ranks();

/// All to all: `send[r]` goes to rank r (send.size() == ranks()). Returns, by source rank, what
/// every rank sent here.
std::vector<std::string> exchange(const std::vector<std::string>& send);

/// Every rank's `mine`, by rank, on every rank.
std::vector<std::string> all_gather(const std::string& mine);

/// Every rank's `mine`, by rank, on rank `root`; empty strings on the others.
std::vector<std::string> gather(const std::string& mine, int root);

/// `bytes` of rank `root`, on every rank.
void broadcast(std::string& bytes, int root);

/// True on every rank when `flag` is true on some rank.
bool any_rank(bool flag);

/// The sum of `value` over the ranks, on every rank.
std::uint64_t sum_over_ranks(std::uint64_t value);

/// `values` summed element-wise over the ranks, in place, on every rank (the same length on
/// every rank).
void sum_over_ranks(std::vector<std::int64_t>& values);

/// The sorted, distinct values that some rank holds, in place, on every rank.
void unite_over_ranks(std::vector<long>& values);

}  // namespace vbnoise::mpi
