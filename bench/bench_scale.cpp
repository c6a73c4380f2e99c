// Time and peak RSS against the point count, in memory and tiled (out of core), and across MPI
// ranks: `vbnoise estimate` (default method) on generated random-order tori of 10^5 ... 5x10^7
// points, each run a child process of its own so that its peak RSS is its alone.
//
//   build/bench/bench_scale [--sizes 1e5,1e6,1e7,5e7] [--memory-max 1e7] [--mpi-size 1e6]
//                           [--threads 0] [--dir DIR]
//
// In memory: `--tile-size none`, the whole cloud at once (up to --memory-max points). Tiled:
// the default `--tile-size auto` (about 2x10^6 points a tile) above 4x10^6 points, else tiles of
// about n / 4 points, so that small clouds are cut too; binary PLY input, so out of core. MPI:
// `mpirun -np P vbnoise-mpi estimate` for P = 1, 2, 4 on one cloud, when both are found.
// Prints one row per run: n, mode, tiles, wall seconds, microseconds per point, peak RSS (MB)
// and bytes per point.
#include <fmt/core.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Run {
  double seconds = 0.0;
  double peak_mb = 0.0;
  int status = -1;
  std::string out;
};

/// Runs argv as a child process; wall time, its peak RSS and its stdout.
Run run(const std::vector<std::string>& argv) {
  const fs::path capture = fs::temp_directory_path() / fmt::format("bench_scale_{}.out", getpid());
  std::fflush(stdout);  // else the child inherits unwritten output and prints it again
  const auto start = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* out = std::freopen(capture.c_str(), "w", stdout);
    (void)out;
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    std::_Exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  Run result;
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.peak_mb = usage.ru_maxrss / 1024.0;  // ru_maxrss is in KiB on Linux
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(capture);
  std::stringstream text;
  text << in.rdbuf();
  result.out = text.str();
  fs::remove(capture);
  return result;
}

std::vector<double> parse_list(const std::string& text) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) values.push_back(std::stod(item));
  return values;
}

/// The "tiles: N of S" count of the summary, or 1.
std::string tiles_of(const std::string& out) {
  const auto at = out.find("tiles:");
  if (at == std::string::npos) return "1";
  std::stringstream line(out.substr(at + 6));
  std::string count;
  line >> count;
  return count;
}

bool found(const std::string& program) {
  return std::system(fmt::format("command -v {} >/dev/null 2>&1", program).c_str()) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes{1e5, 1e6, 1e7, 5e7};
  double memory_max = 1e7, mpi_size = 1e6;
  std::string threads = "0";
  fs::path dir = fs::temp_directory_path() / "vbnoise_bench_scale";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--sizes")
      sizes = parse_list(value);
    else if (flag == "--memory-max")
      memory_max = std::stod(value);
    else if (flag == "--mpi-size")
      mpi_size = std::stod(value);
    else if (flag == "--threads")
      threads = value;
    else if (flag == "--dir")
      dir = value;
    else {
      fmt::print(stderr, "bench_scale: unknown option {}\n", flag);
      return 2;
    }
  }
  const fs::path build = fs::canonical("/proc/self/exe").parent_path().parent_path();
  const std::string vbnoise = (build / "vbnoise").string();
  const std::string vbnoise_mpi = (build / "vbnoise-mpi").string();
  fs::create_directories(dir);
  fmt::print("{:>10} {:>10} {:>6} {:>9} {:>9} {:>9} {:>8}\n", "n", "mode", "tiles", "wall_s",
             "us/point", "peak_MB", "B/point");
  const auto row = [](double n, const std::string& mode, const std::string& tiles, const Run& r) {
    fmt::print("{:>10.0f} {:>10} {:>6} {:>9.2f} {:>9.2f} {:>9.0f} {:>8.0f}{}\n", n, mode, tiles,
               r.seconds, 1e6 * r.seconds / n, r.peak_mb, r.peak_mb * 1048576.0 / n,
               r.status == 0 ? "" : fmt::format("  (exit {})", r.status));
    std::fflush(stdout);
  };
  // Torus radii 1 and 0.4: surface 4 pi^2 R r; a tile of side S holds about n S^2 / area
  // points on each of the two faces it cuts.
  const double area = 4.0 * std::numbers::pi * std::numbers::pi * 0.4;
  for (double n : sizes) {
    const fs::path input = dir / fmt::format("torus_{:.0f}.ply", n);
    const fs::path output = dir / "out.ply";
    if (!fs::exists(input)) {
      const Run g = run({vbnoise, "generate", "torus", "-o", input.string(), "--points",
                         fmt::format("{:.0f}", n), "--sigma", "1", "--seed", "1"});
      if (g.status != 0) {
        fmt::print(stderr, "bench_scale: generate failed for n = {:.0f}\n", n);
        return 1;
      }
    }
    if (n <= memory_max) {
      row(n, "memory", "1",
          run({vbnoise, "estimate", input.string(), "-o", output.string(), "--tile-size", "none",
               "--threads", threads}));
    }
    const std::string tile =
        n >= 4e6 ? "auto" : fmt::format("{:.4g}", std::sqrt(area * 0.25 / 2.0));
    const Run tiled = run({vbnoise, "estimate", input.string(), "-o", output.string(),
                           "--tile-size", tile, "--threads", threads});
    row(n, "tiled", tiles_of(tiled.out), tiled);
    if (n == mpi_size && found("mpirun") && fs::exists(vbnoise_mpi)) {
      for (int ranks : {1, 2, 4}) {
        const Run m = run({"mpirun", "--oversubscribe", "--allow-run-as-root", "-np",
                           std::to_string(ranks), vbnoise_mpi, "estimate", input.string(), "-o",
                           output.string(), "--tile-size", tile, "--threads", "1", "--quiet"});
        row(n, fmt::format("mpi P={}", ranks), "-", m);
      }
    }
    fs::remove(output);
  }
  return 0;
}
