// The end-to-end benchmark of the paper's real data set: vbnoise estimate on the ten Stanford
// bunny scans merged per bun.conf (362,272 points). Prints wall time per stage, fits per second
// and peak RSS of the default diff method and the paper's vb for 1 and 2 threads, the plane and
// jet4 peers over every point in the same run, the ratios between them, and the time of diff at
// 1/4, 1/2 and the full size against n log n.
//
//   build/bench/bench_bunny [PATH/TO/bun.conf] [--repeat N]
//
// Each configuration runs in a child process of its own (this program with --run), so that
// peak RSS is that run's alone. The configurations run in rounds, one run of each per round
// (--repeat N rounds); a row is each figure's median over the rounds, and a ratio the median of
// the rounds' ratios, so that drift of a shared machine does not fall on one configuration.
#include <fmt/core.h>
#include <sys/resource.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "vbnoise/estimate.hpp"
#include "vbnoise/huge_pages.hpp"
#include "vbnoise/io/point_io.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// One configuration: method, threads, and the stride of the subsample (1, 2, 4).
struct Config {
  std::string method;
  int threads;
  int stride;
};

/// Child: runs one configuration and prints "key value" pairs on one line.
int run_child(const std::filesystem::path& conf, const Config& config) {
  auto start = Clock::now();
  // Read as `vbnoise estimate --threads N` reads: in an arena of N threads.
  tbb::task_arena arena(config.threads);
  vbnoise::PointCloud cloud = arena.execute([&] { return vbnoise::io::read_point_cloud(conf); });
  if (config.stride > 1) {
    vbnoise::PointCloud every;
    for (std::size_t i = 0; i < cloud.size(); i += config.stride) {
      every.positions.push_back(cloud.positions[i]);
    }
    cloud = std::move(every);
  }
  const double read_s = seconds_since(start);
  vbnoise::EstimateOptions options;
  options.threads = config.threads;
  vbnoise::parse_noise_method(config.method, options.method);
  const vbnoise::NoiseEstimate e = vbnoise::estimate_noise(cloud.positions, {}, options);

  start = Clock::now();
  vbnoise::PointCloud out;
  out.positions = cloud.positions;
  out.scalars.push_back({"scalar_sigma", e.sigma});
  if (!e.lattice.empty()) out.scalars.push_back({"scalar_lattice", e.lattice});
  const auto path = std::filesystem::temp_directory_path() /
                    fmt::format("vbnoise-bench-{}.ply", static_cast<long>(::getpid()));
  vbnoise::io::write_ply(path, out);
  std::filesystem::remove(path);
  const double write_s = seconds_since(start);

  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto& t = e.times;
  const double total = read_s + t.index + t.spacing + t.schedule + t.fits + t.merge + write_s;
  fmt::print(
      "points {} fits {} read {:.4f} index {:.4f} spacing {:.4f} schedule {:.4f} fit {:.4f} "
      "merge {:.4f} write {:.4f} total {:.4f} rss_mb {:.1f} precomputed {} wasted {} "
      "in_order {}\n",
      cloud.size(), e.fits.size(), read_s, t.index, t.spacing, t.schedule, t.fits, t.merge, write_s,
      total, usage.ru_maxrss / 1024.0, e.schedule_precomputed, e.schedule_wasted,
      e.schedule_in_order);
  return 0;
}

using Figures = std::map<std::string, double>;

/// Runs `self --run ...` and parses its line.
Figures run_config(const std::string& self, const std::filesystem::path& conf,
                   const Config& config) {
  const std::string command = fmt::format("'{}' --run '{}' {} {} {}", self, conf.string(),
                                          config.method, config.threads, config.stride);
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("cannot start " + command);
  char buffer[1024];
  std::string line;
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) line += buffer;
  if (::pclose(pipe) != 0) throw std::runtime_error("failed: " + command);
  Figures figures;
  std::istringstream fields(line);
  std::string key;
  double value;
  while (fields >> key >> value) figures[key] = value;
  return figures;
}

/// The median of values (the upper one of an even count).
double median_of(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

/// Each figure's median over the rounds.
Figures median_figures(const std::vector<Figures>& rounds) {
  std::map<std::string, std::vector<double>> values;
  for (const Figures& round : rounds) {
    for (const auto& [key, value] : round) values[key].push_back(value);
  }
  Figures median;
  for (auto& [key, list] : values) median[key] = median_of(list);
  return median;
}

/// The median over the rounds of a / b, each ratio of two runs of the same round.
double median_ratio(const std::vector<Figures>& a, const std::vector<Figures>& b,
                    const std::string& key) {
  std::vector<double> ratios;
  for (std::size_t r = 0; r < a.size(); ++r) ratios.push_back(a[r].at(key) / b[r].at(key));
  return median_of(ratios);
}

std::string cpu_model() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown CPU";
}

void print_row(const std::string& label, const Figures& f) {
  fmt::print(
      "{:<22} {:>7.0f} {:>6.0f} {:>6.3f} {:>6.3f} {:>7.3f} {:>8.3f} {:>6.3f} {:>6.3f} "
      "{:>6.3f} {:>6.3f} {:>8.0f} {:>7.1f}\n",
      label, f.at("points"), f.at("fits"), f.at("read"), f.at("index"), f.at("spacing"),
      f.at("schedule"), f.at("fit"), f.at("merge"), f.at("write"), f.at("total"),
      f.at("fits") > 0 ? f.at("fits") / f.at("fit") : 0.0, f.at("rss_mb"));
}

}  // namespace

int main(int argc, char** argv) {
  vbnoise::restart_with_huge_pages(argv);  // as the CLI does; the children inherit it
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 5 && args[0] == "--run") {
    return run_child(args[1], {args[2], std::stoi(args[3]), std::stoi(args[4])});
  }
  std::filesystem::path conf = "../shared/data/stanford-bunny-scans/bun.conf";
  int repeat = 3;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--repeat" && i + 1 < args.size()) {
      repeat = std::max(1, std::stoi(args[++i]));
    } else {
      conf = args[i];
    }
  }
  if (!std::filesystem::exists(conf)) {
    fmt::print("bench_bunny: {} is absent (../shared/data is not in this checkout): skipped\n",
               conf.string());
    return 0;
  }
  const std::string self = std::filesystem::canonical("/proc/self/exe").string();
  fmt::print("vbnoise bunny benchmark: {}\nmachine: {}, {} hardware threads; median of {} rounds\n",
             conf.string(), cpu_model(), std::thread::hardware_concurrency(), repeat);
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  fmt::print("heap: GLIBC_TUNABLES={} (the CLI's setting; VBNOISE_HUGE_PAGES=0 turns it off)\n\n",
             tunables != nullptr ? tunables : "");
  fmt::print("{:<22} {:>7} {:>6} {:>6} {:>6} {:>7} {:>8} {:>6} {:>6} {:>6} {:>6} {:>8} {:>7}\n",
             "config (wall s)", "points", "fits", "read", "index", "spacing", "schedule", "fits",
             "merge", "write", "total", "fits/s", "RSS MB");
  // Rounds of every configuration in turn, so that the machine's drift (a shared host) falls
  // on all of them alike, and each ratio is taken within a round.
  const std::vector<std::pair<std::string, Config>> configs = {
      {"diff, 1 thread", {"diff", 1, 1}},
      {"diff, 2 threads", {"diff", 2, 1}},
      {"vb, 1 thread", {"vb", 1, 1}},
      {"vb, 2 threads", {"vb", 2, 1}},
      {"plane peer, 1 thread", {"plane", 1, 1}},
      {"plane peer, 2 threads", {"plane", 2, 1}},
      {"jet4 peer, 2 threads", {"jet4", 2, 1}},
      {"diff 1/4, 2 threads", {"diff", 2, 4}},
      {"diff 1/2, 2 threads", {"diff", 2, 2}}};
  std::map<std::string, std::vector<Figures>> rounds;
  for (int r = 0; r < repeat; ++r) {
    for (const auto& [label, config] : configs) {
      rounds[label].push_back(run_config(self, conf, config));
    }
  }
  std::map<std::string, Figures> median;
  for (const auto& [label, config] : configs) {
    median[label] = median_figures(rounds[label]);
    print_row(label, median[label]);
  }
  const Figures& diff2 = median["diff, 2 threads"];
  const Figures& vb2 = median["vb, 2 threads"];
  const Figures& plane2 = median["plane peer, 2 threads"];
  const Figures& quarter = median["diff 1/4, 2 threads"];
  const Figures& half = median["diff 1/2, 2 threads"];
  const auto ratio = [&](const std::string& a, const std::string& b) {
    return median_ratio(rounds[a], rounds[b], "total");
  };

  const auto n_log_n = [](double n) { return n * std::log(n); };
  fmt::print("\nratios: the median over the rounds of each round's ratio\n");
  fmt::print("speedup 1 -> 2 threads: diff {:.2f}x (target >= 1.8), vb {:.2f}x\n",
             ratio("diff, 1 thread", "diff, 2 threads"), ratio("vb, 1 thread", "vb, 2 threads"));
  fmt::print("diff end to end, 2 threads: {:.2f} s (target <= 1.5 s)\n", diff2.at("total"));
  fmt::print("diff time / plane time (2 threads): {:.2f}  (target <= 1); vb {:.2f}, jet4 {:.2f}\n",
             ratio("diff, 2 threads", "plane peer, 2 threads"),
             ratio("vb, 2 threads", "plane peer, 2 threads"),
             ratio("jet4 peer, 2 threads", "plane peer, 2 threads"));
  fmt::print("total, 2 threads: diff {:.2f} s, vb {:.2f} s, plane {:.2f} s (paper 299 s)\n",
             diff2.at("total"), vb2.at("total"), plane2.at("total"));
  fmt::print(
      "schedule, vb 2 threads: {:.0f} neighbourhoods computed ahead, {:.0f} of them "
      "wasted, {:.0f} centres computed in order (diff: the grid, no sweeps)\n",
      vb2.at("precomputed"), vb2.at("wasted"), vb2.at("in_order"));
  fmt::print("peak RSS, 2 threads: diff {:.0f} MB, vb {:.0f} MB\n", diff2.at("rss_mb"),
             vb2.at("rss_mb"));
  // The subsamples are cut after reading the full scans, so the scaling leaves the read out.
  const auto compute = [](const Figures& f) { return f.at("total") - f.at("read"); };
  fmt::print(
      "diff time without read, 1/2 : 1/4 = {:.2f}, full : 1/2 = {:.2f};  n log n ratios "
      "{:.2f}, {:.2f}\n",
      compute(half) / compute(quarter), compute(diff2) / compute(half),
      n_log_n(half.at("points")) / n_log_n(quarter.at("points")),
      n_log_n(diff2.at("points")) / n_log_n(half.at("points")));
  return 0;
}
