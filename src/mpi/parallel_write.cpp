#include "parallel_write.hpp"

#include <fmt/core.h>
#include <mpi.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <string_view>
#include <system_error>

#include "collective_step.hpp"
#include "exchange.hpp"
#include "vbnoise/io/point_io.hpp"

namespace vbnoise::mpi {
namespace {

/// Creates a fresh ".NAME.tmp-XXXXXXXX" beside `target`, as the single-process writer does:
/// exclusive, so never someone else's file, with the mode the umask gives.
std::filesystem::path create_temp_file(const std::filesystem::path& target) {
  std::random_device entropy;
  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  for (int attempt = 0; attempt < 64; ++attempt) {
    const std::filesystem::path temp =
        folder / fmt::format(".{}.tmp-{:08x}", target.filename().string(), entropy());
    if (std::FILE* file = std::fopen(temp.c_str(), "wbx")) {
      std::fclose(file);
      return temp;
    }
    if (errno != EEXIST) break;
  }
  throw io::IoError(fmt::format("{}: cannot create a temporary file in {}: {}", target.string(),
                                folder.string(), std::strerror(errno)));
}

[[noreturn]] void fail_mpi(const std::filesystem::path& output, std::string_view what, int code) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw io::IoError(
      fmt::format("{}: {}: {}", output.string(), what, std::string_view(text, length)));
}

/// Writes `bytes` at `offset` of `file`, in pieces of int counts.
void write_at(MPI_File file, std::uint64_t offset, std::string_view bytes,
              const std::filesystem::path& output) {
  constexpr std::size_t kPiece = 1 << 30;
  for (std::size_t at = 0; at < bytes.size(); at += kPiece) {
    const int size = static_cast<int>(std::min(kPiece, bytes.size() - at));
    MPI_Status status;
    const int code = MPI_File_write_at(file, static_cast<MPI_Offset>(offset + at),
                                       bytes.data() + at, size, MPI_BYTE, &status);
    if (code != MPI_SUCCESS) fail_mpi(output, "write error", code);
    int written = 0;
    MPI_Get_count(&status, MPI_BYTE, &written);
    if (written != size) {
      throw io::IoError(
          fmt::format("{}: write error: {} of {} bytes written", output.string(), written, size));
    }
  }
}

void remove_quietly(const std::filesystem::path& path) {
  std::error_code ignored;
  std::filesystem::remove(path, ignored);
}

}  // namespace

void write_output(const std::filesystem::path& output, const io::PointStream& input,
                  const io::StreamOutputLayout& layout, std::uint64_t begin,
                  std::span<const double> sigma, std::span<const double> lattice) {
  const bool root = rank() == 0;
  std::string name;
  collective_step([&] {
    if (root) name = create_temp_file(output).string();
  });
  broadcast(name, 0);
  const std::filesystem::path temp = name;
  try {
    collective_step([&] {
      // Each rank its own handle: its writes need no other rank, and an error here stays here.
      MPI_File file;
      int code = MPI_File_open(MPI_COMM_SELF, temp.c_str(), MPI_MODE_WRONLY, MPI_INFO_NULL, &file);
      if (code != MPI_SUCCESS) fail_mpi(output, "cannot open the temporary file", code);
      try {
        if (root) {
          write_at(file, 0, layout.header, output);
          write_at(file, layout.record_offset(layout.count), layout.trailer, output);
        }
        const std::size_t chunk = std::max<std::size_t>(
            1, std::min<std::size_t>(1 << 16, (std::size_t{1} << 30) / layout.record_size));
        std::string records, encoded;
        for (std::size_t i = 0; i < sigma.size(); i += chunk) {
          const std::size_t n = std::min(chunk, sigma.size() - i);
          input.read_records(begin + i, n, records);
          encode_records(layout, begin + i, records, sigma.subspan(i, n),
                         lattice.empty() ? lattice : lattice.subspan(i, n), encoded);
          write_at(file, layout.record_offset(begin + i), encoded, output);
        }
      } catch (...) {
        MPI_File_close(&file);
        throw;
      }
      code = MPI_File_close(&file);
      if (code != MPI_SUCCESS) fail_mpi(output, "write error", code);
    });
    // Every rank has written and closed: the file is whole.
    collective_step([&] {
      if (!root) return;
      std::error_code error;
      std::filesystem::rename(temp, output, error);
      if (error) {
        throw io::IoError(
            fmt::format("{}: cannot replace the file: {}", output.string(), error.message()));
      }
    });
  } catch (const StepFailed&) {
    if (root) remove_quietly(temp);
    throw;
  }
}

}  // namespace vbnoise::mpi
