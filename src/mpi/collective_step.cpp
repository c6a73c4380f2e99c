#include "collective_step.hpp"

#include <fmt/core.h>
#include <mpi.h>

#include <exception>
#include <string>

#include "exchange.hpp"

namespace vbnoise::mpi {

void print_error(std::string_view message) {
  fmt::print(stderr, "vbnoise-mpi estimate: error: {}\n", message);
  std::fflush(stderr);
}

void collective_step(const std::function<void()>& step) {
  std::string message;
  bool failed = false;
  try {
    step();
  } catch (const std::exception& error) {
    failed = true;
    message = error.what();
  }
  int first = failed ? rank() : ranks();
  MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (first == ranks()) return;
  if (first == rank()) print_error(message);
  throw StepFailed{};
}

}  // namespace vbnoise::mpi
