// Faults during `vbnoise estimate`, through the CLI: an output folder that is missing or not
// writable, a disk that fills while writing, SIGINT / SIGTERM during the fits, two runs writing
// the same output at once, and an input truncated while it is read.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <linux/fs.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <fmt/core.h>
#include <algorithm>
#include <chrono>
#include <fstream>
#include <memory>
#include <thread>

#include "sanitizers.hpp"
#include "test_support.hpp"

namespace vbnoise::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using Clock = std::chrono::steady_clock;

/// A noisy sphere written by `vbnoise generate`.
std::filesystem::path sphere(const TempDir& dir, const std::string& name, int points,
                             const std::string& kind = "sphere") {
  const auto path = dir / name;
  const CliResult result = run_cli(
      {"generate", kind, "-o", path.string(), "--points", std::to_string(points), "--seed", "3"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  return path;
}

/// The names in `folder`, sorted.
std::vector<std::string> entries(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

/// A vbnoise process started in the background, stdout and stderr to files in `dir`.
class Background {
 public:
  Background(const std::vector<std::string>& args, const std::filesystem::path& dir,
             const std::string& tag)
      : err_(dir / (tag + ".err")) {
    std::vector<std::string> argv = {cli_path()};
    argv.insert(argv.end(), args.begin(), args.end());
    const std::string out = (dir / (tag + ".out")).string();
    pid_ = fork();
    if (pid_ == 0) {
      const int in = open("/dev/null", O_RDONLY);
      const int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(in, 0);
      dup2(o, 1);
      dup2(e, 2);
      std::vector<char*> raw;
      for (std::string& arg : argv) raw.push_back(arg.data());
      raw.push_back(nullptr);
      execv(raw[0], raw.data());
      _exit(127);
    }
  }
  pid_t pid() const { return pid_; }
  std::string err() const { return read_file(err_); }
  /// Waits for the exit; the exit code, or 128 + the signal that killed it.
  int wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  std::filesystem::path err_;
  pid_t pid_;
};

// ---------------------------------------------------------------- output folders

TEST(CliFaults, MissingOutputFolderFailsBeforeReadingTheInput) {
  TempDir dir;
  // The input does not exist either: the output folder is checked first, before any work.
  const auto output = dir / "no" / "such" / "out.ply";
  const CliResult result =
      run_cli({"estimate", (dir / "absent.xyz").string(), "-o", output.string(), "--progress"});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.err, HasSubstr("out.ply: the output folder " + (dir / "no/such").string() +
                                    " does not exist"));
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "no"));
}

TEST(CliFaults, UnwritableOutputFolderFailsBeforeAnyCompute) {
  TempDir dir;
  const auto input = sphere(dir, "in.ply", 3000);
  // Root ignores permission bits, so as root take a folder no one can create files in.
  std::filesystem::path folder = "/proc";
  if (geteuid() != 0) {
    folder = dir / "locked";
    std::filesystem::create_directory(folder);
    std::filesystem::permissions(
        folder, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  }
  const CliResult result =
      run_cli({"estimate", input.string(), "-o", (folder / "out.ply").string(), "--progress"});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.err,
              HasSubstr("out.ply: cannot create a temporary file in " + folder.string()));
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1)
      << "no progress: " << result.err;
  for (const char* flag : {"--fits", "--json"}) {  // the side outputs are checked first too
    const CliResult side = run_cli({"estimate", input.string(), "-o", (dir / "o.ply").string(),
                                    flag, (dir / "missing/side.txt").string(), "--progress"});
    EXPECT_EQ(side.exit_code, 1);
    EXPECT_THAT(side.err, HasSubstr("side.txt: the output folder"));
    EXPECT_FALSE(std::filesystem::exists(dir / "o.ply"));
  }
  if (folder != "/proc") std::filesystem::permissions(folder, std::filesystem::perms::owner_all);
}

// ---------------------------------------------------------------- a full disk

TEST(CliFaults, DiskFullKeepsTheEarlierFileAndLeavesNoTemporary) {
  TempDir dir;
  const auto input = sphere(dir, "in.ply", 4000);
  const auto output = dir / "out.ply";
  write_text(output, "the earlier output\n");
  // A file size limit of 16 blocks (8 or 16 KiB, as the shell counts them): the 4000-point
  // output (about 130 KB) cannot be written whole.
  const CliResult result =
      run_cli({"estimate", input.string(), "-o", output.string(), "--method", "plane", "--quiet"},
              "ulimit -f 16; ");
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_THAT(result.err, HasSubstr("out.ply: write error"));
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_EQ(read_file(output), "the earlier output\n");
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"in.ply", "out.ply"}));
}

// The outputs of one run are replaced together: --json failing last (here /dev/full, a device
// written in place, where every write fails with ENOSPC) leaves the earlier -o and --fits, not a
// new -o beside an old --json. In memory and out of core (--tile-size), which write -o apart.
TEST(CliFaults, AFailedJsonLeavesEveryEarlierOutputAsItWas) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this machine";
  TempDir dir;
  const auto input = sphere(dir, "in.ply", 4000);
  const auto output = dir / "out.ply";
  const auto fits = dir / "fits.csv";
  for (const bool tiled : {false, true}) {
    write_text(output, "the earlier output\n");
    write_text(fits, "the earlier fits\n");
    std::vector<std::string> args = {"estimate", input.string(), "-o",     output.string(),
                                     "--json",   "/dev/full",    "--quiet"};
    if (tiled) {
      args.insert(args.end(), {"--tile-size", "0.5"});  // out of core: --fits is not allowed
    } else {
      args.insert(args.end(), {"--fits", fits.string()});
    }
    const CliResult result = run_cli(args);
    EXPECT_EQ(result.exit_code, 1) << result.err;
    EXPECT_THAT(result.err, HasSubstr("/dev/full: write error"));
    // Compared as a truth value: a new output would print its binary bytes.
    EXPECT_TRUE(read_file(output) == "the earlier output\n") << (tiled ? "tiled" : "in memory");
    EXPECT_EQ(read_file(fits), "the earlier fits\n");
    EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"fits.csv", "in.ply", "out.ply"}));

    // And with a --json that can be written, every output is the new one.
    args[5] = (dir / "run.json").string();
    ASSERT_EQ(run_cli(args).exit_code, 0);
    EXPECT_EQ(read_file(output).substr(0, 4), "ply\n");
    EXPECT_THAT(read_file(dir / "run.json"), HasSubstr("\"points\""));
    EXPECT_EQ(read_file(fits) == "the earlier fits\n", tiled);
    std::filesystem::remove(dir / "run.json");
  }
}

/// Sets or clears a file's immutable flag (chattr +i / -i); false where it cannot be set.
bool set_immutable(const std::filesystem::path& path, bool on) {
  const int fd = open(path.c_str(), O_RDONLY);
  if (fd < 0) return false;
  int flags = 0;
  bool done = ioctl(fd, FS_IOC_GETFLAGS, &flags) == 0;
  flags = on ? (flags | FS_IMMUTABLE_FL) : (flags & ~FS_IMMUTABLE_FL);
  done = done && ioctl(fd, FS_IOC_SETFLAGS, &flags) == 0;
  close(fd);
  return done;
}

TEST(CliFaults, AJsonThatCannotBeReplacedLeavesTheOutputAsItWas) {
  // -o was renamed first, then the --json rename failed: exit 1 with a new -o. A user meets it
  // with another user's --json in /tmp (sticky); root only with an immutable file.
  TempDir dir;
  const auto input = sphere(dir, "in.ply", 4000);
  const auto output = dir / "out.ply", json = dir / "run.json";
  write_text(json, "the earlier json\n");
  if (!set_immutable(json, true)) GTEST_SKIP() << "cannot set the immutable flag here (root?)";
  for (const char* tiles : {"auto", "0.5"}) {
    write_text(output, "the earlier output\n");
    const CliResult result = run_cli({"estimate", input.string(), "-o", output.string(), "--json",
                                      json.string(), "--quiet", "--tile-size", tiles});
    EXPECT_EQ(result.exit_code, 1) << result.err;
    EXPECT_THAT(result.err, HasSubstr("run.json: cannot replace the file: the file is immutable"));
    EXPECT_TRUE(read_file(output) == "the earlier output\n") << tiles;
    EXPECT_EQ(read_file(json), "the earlier json\n");
    EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"in.ply", "out.ply", "run.json"}));
  }
  set_immutable(json, false);
}

// The format follows the name given, not a link's target; names up to the longest that
// check_writable lets through are written, and a dangling link is written through, in memory
// and out of core.
TEST(CliFaults, OutputsFollowTheNameGivenAndLongNamesAndDanglingLinksWork) {
  TempDir dir;
  const auto input = sphere(dir, "in.ply", 4000);
  std::filesystem::create_directory(dir / "store");
  write_text(dir / "store" / "real.las", "the earlier output\n");
  std::filesystem::create_symlink("store/real.las", dir / "link.ply");
  std::filesystem::create_symlink("store/new.ply", dir / "dangling.ply");
  const std::string long_name = std::string(230, 'n') + ".json";
  for (const bool tiled : {false, true}) {
    SCOPED_TRACE(tiled ? "out of core" : "in memory");
    std::vector<std::string> tiles;
    if (tiled) tiles = {"--tile-size", "0.5"};
    auto args = [&](const std::string& output, const std::vector<std::string>& more) {
      std::vector<std::string> all = {"estimate", input.string(), "-o", output, "--quiet"};
      all.insert(all.end(), more.begin(), more.end());
      all.insert(all.end(), tiles.begin(), tiles.end());
      return all;
    };
    CliResult result = run_cli(args((dir / "link.ply").string(), {}));
    ASSERT_EQ(result.exit_code, 0) << result.err;
    EXPECT_EQ(read_file(dir / "store" / "real.las").substr(0, 4), "ply\n");
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.ply"));

    result = run_cli(args((dir / "dangling.ply").string(), {}));
    ASSERT_EQ(result.exit_code, 0) << result.err;
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "dangling.ply"));
    EXPECT_EQ(read_file(dir / "store" / "new.ply").substr(0, 4), "ply\n");
    std::filesystem::remove(dir / "store" / "new.ply");

    result = run_cli(args((dir / "out.ply").string(), {"--json", (dir / long_name).string()}));
    ASSERT_EQ(result.exit_code, 0) << result.err;
    EXPECT_THAT(read_file(dir / long_name), HasSubstr("\"points\""));
    std::filesystem::remove(dir / long_name);
  }
  EXPECT_EQ(entries(dir.path()),
            (std::vector<std::string>{"dangling.ply", "in.ply", "link.ply", "out.ply", "store"}));
  EXPECT_EQ(entries(dir / "store"), (std::vector<std::string>{"real.las"}));
}

// ---------------------------------------------------------------- signals

#if VBNOISE_TEST_ASAN
// The fits report progress once per batch (2048 home fits for diff, src/diff_pooling.cpp),
// which took up to 3.7 s under ASan on 2 cores when the batch was 4096 fits: there the bound
// only checks that the signal is honoured at all.
constexpr double kStopWithinSeconds = 10.0;
#else
constexpr double kStopWithinSeconds = 1.0;  // the bound, in the Release pass
#endif

/// Starts an estimate with `args` after its input and output, waits until its progress shows
/// `stage`, sends `signal`, and checks that it exits with `expected_code` within
/// kStopWithinSeconds, leaving only its input behind (no output, temporary or tile folder).
void expect_stops_on(int signal, int expected_code, const std::string& stage = "fits",
                     std::vector<std::string> args = {}) {
  TempDir dir;
  const auto input = sphere(dir, "in.ply", 60000);
  const auto output = dir / "out.ply";
  if (args.empty()) args = {"--fits", (dir / "fits.csv").string()};
  std::vector<std::string> all = {"estimate",   input.string(), "-o", output.string(),
                                  "--progress", "--threads",    "2"};
  all.insert(all.end(), args.begin(), args.end());
  Background run(all, dir.path(), "run");
  const auto give_up = Clock::now() + std::chrono::seconds(120);
  while (run.err().find(stage) == std::string::npos && Clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_THAT(run.err(), HasSubstr(stage)) << stage << " never started";
  const auto sent = Clock::now();
  kill(run.pid(), signal);
  const int code = run.wait();
  const double seconds = std::chrono::duration<double>(Clock::now() - sent).count();
  EXPECT_EQ(code, expected_code) << run.err();
  EXPECT_LT(seconds, kStopWithinSeconds) << "the run took this long to stop";
  EXPECT_THAT(run.err(), HasSubstr("nothing written"));
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"in.ply", "run.err", "run.out"}));
}

TEST(CliFaults, SigintDuringTheFitsStopsWithin1sExit130) {
  expect_stops_on(SIGINT, 130);
}

TEST(CliFaults, SigtermDuringTheFitsStopsWithin1sExit143) {
  expect_stops_on(SIGTERM, 143);
}

TEST(CliFaults, SigtermWhileBinningTilesOutOfCoreStopsWithin1s) {
  // A small --tile-size puts each point into the halos of many tiles: binning took minutes on
  // this input (its progress bar estimated about 100 s) and heeded no signal until its end.
  expect_stops_on(SIGTERM, 143, "binning", {"--tile-size", "0.05"});
}

TEST(CliFaults, ASignalDuringTheWritesCommitsNothing) {
  // --json is a FIFO, so the run waits in its write, after the estimate, until the test reads
  // it: the SIGINT comes while -o is staged and the JSON unwritten. It had been recorded and
  // never looked at again: every output was committed and the run exited 0.
  TempDir dir;
  const auto input = sphere(dir, "in.ply", 3000);
  const auto output = dir / "out.ply", json = dir / "summary.fifo";
  write_text(output, "PREVIOUS");
  ASSERT_EQ(mkfifo(json.c_str(), 0600), 0);
  Background run({"estimate", input.string(), "-o", output.string(), "--json", json.string(),
                  "--tile-size", "none"},
                 dir.path(), "run");
  const auto staged = [&] { return entries(dir.path()).size() > 5; };  // -o's temporary
  const auto give_up = Clock::now() + std::chrono::seconds(120);
  while (!staged() && Clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(staged()) << "-o was never staged: " << run.err();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(run.pid(), SIGINT);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::ifstream reader(json);  // lets the write go on
  const std::string summary((std::istreambuf_iterator<char>(reader)),
                            std::istreambuf_iterator<char>());
  EXPECT_EQ(run.wait(), 130) << run.err();
  EXPECT_THAT(run.err(), HasSubstr("nothing written"));
  EXPECT_TRUE(read_file(output) == "PREVIOUS") << "-o was replaced";
  EXPECT_EQ(entries(dir.path()),
            (std::vector<std::string>{"in.ply", "out.ply", "run.err", "run.out", "summary.fifo"}));
}

TEST(CliFaults, ASecondSignalOfEitherKindStopsAtOnce) {
  // The input is a FIFO held open by the test, so the read, which reports no progress, lasts
  // until the test ends it, on any machine: the SIGINT is recorded and waits for the read to end;
  // SIGTERM then kills the process at once (its default action: no message). A file read in a
  // fixed time was not enough: on a fast machine its read ended before the SIGTERM came.
  TempDir dir;
  const auto input = dir / "in.xyz";
  ASSERT_EQ(mkfifo(input.c_str(), 0600), 0);
  const auto output = dir / "out.ply";
  Background run({"estimate", input.string(), "-o", output.string(), "--method", "plane"},
                 dir.path(), "run");
  // Opening the FIFO to write succeeds once the run has opened it to read: its handlers are
  // installed by then, and it is in the read.
  int fifo = -1;
  const auto give_up = Clock::now() + std::chrono::seconds(60);
  while ((fifo = open(input.c_str(), O_WRONLY | O_NONBLOCK)) < 0 && Clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GE(fifo, 0) << "the run never opened its input: " << run.err();
  const std::string points = "0 0 0\n1 0 0\n0 1 0\n";
  ASSERT_EQ(write(fifo, points.data(), points.size()), static_cast<ssize_t>(points.size()));
  kill(run.pid(), SIGINT);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto sent = Clock::now();
  kill(run.pid(), SIGTERM);
  // Ends the read 2 s on, so that a run which survived the SIGTERM ends too, and fails below.
  std::thread end_of_input([fifo] {
    std::this_thread::sleep_for(std::chrono::seconds(2));
    close(fifo);
  });
  const int code = run.wait();
  const double seconds = std::chrono::duration<double>(Clock::now() - sent).count();
  end_of_input.join();
  EXPECT_EQ(code, 128 + SIGTERM) << run.err();
  EXPECT_EQ(run.err(), "") << "killed, not stopped at the end of the read";
  EXPECT_LT(seconds, 0.5);
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"in.xyz", "run.err", "run.out"}));
}

TEST(CliFaults, ASecondSignalRemovesTheTemporaryBesideTheOutput) {
  // Out of core, the output is staged beside -o from the start. The run is stopped while it bins
  // its points, both signals are sent, and it is continued: the first is recorded, the second
  // ends it at once. It left the staged temporary (hidden, beside -o) behind.
  TempDir dir, tiles;
  const auto input = sphere(dir, "in.ply", 60000);
  Background run({"estimate", input.string(), "-o", (dir / "out.ply").string(), "--progress",
                  "--tile-size", "0.05", "--temp-dir", tiles.path().string()},
                 dir.path(), "run");
  const auto give_up = Clock::now() + std::chrono::seconds(120);
  while (run.err().find("binning") == std::string::npos && Clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_THAT(run.err(), HasSubstr("binning"));
  kill(run.pid(), SIGSTOP);
  kill(run.pid(), SIGINT);
  kill(run.pid(), SIGTERM);
  kill(run.pid(), SIGCONT);
  EXPECT_EQ(run.wait(), 128 + SIGTERM);
  EXPECT_THAT(run.err(), Not(HasSubstr("nothing written"))) << "stopped, not killed";
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"in.ply", "run.err", "run.out"}));
  // And the tile folder, with its files (it was left, with its tiles).
  EXPECT_EQ(entries(tiles.path()), std::vector<std::string>{});
}

TEST(CliFaults, ASignalToACommandWithoutProgressReportsRemovesItsTemporary) {
  // These commands have no progress reports to stop at: a signal ends them at once, and their
  // writer's temporary beside -o (23 MB for 2 million points) was left behind. The run is
  // stopped while the temporary exists, signalled, and continued; should the write have ended
  // between the look and the stop, it is tried again.
  TempDir dir;
  const auto noisy = dir / "big.ply";
  for (int attempt = 0; attempt < 3; ++attempt) {
    for (const auto& name : entries(dir.path())) std::filesystem::remove(dir / name);
    Background run({"generate", "-o", noisy.string(), "--points", "1000000"}, dir.path(), "run");
    const auto staged = [&] {
      for (const auto& name : entries(dir.path())) {
        if (name.starts_with(".big.ply.tmp-")) return true;
      }
      return false;
    };
    const auto give_up = Clock::now() + std::chrono::seconds(120);
    while (!staged() && !std::filesystem::exists(noisy) && Clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    kill(run.pid(), SIGSTOP);
    if (!staged()) {  // written already: try again
      kill(run.pid(), SIGKILL);
      run.wait();
      continue;
    }
    kill(run.pid(), SIGTERM);
    kill(run.pid(), SIGCONT);
    EXPECT_EQ(run.wait(), 128 + SIGTERM);
    EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"run.err", "run.out"}));
    return;
  }
  GTEST_SKIP() << "the write ended before the run could be stopped, three times";
}

// ---------------------------------------------------------------- concurrent writers

TEST(CliFaults, TwoRunsWritingOneOutputLeaveOneWholeOutput) {
  TempDir dir;
  const std::vector<std::filesystem::path> inputs = {sphere(dir, "a.ply", 20000),
                                                     sphere(dir, "b.ply", 20000, "torus")};
  std::vector<std::string> whole;
  for (const auto& input : inputs) {
    const auto alone = dir / ("alone-" + input.filename().string());
    ASSERT_EQ(
        run_cli({"estimate", input.string(), "-o", alone.string(), "--method", "plane", "--quiet"})
            .exit_code,
        0);
    whole.push_back(read_file(alone));
  }
  ASSERT_NE(whole[0], whole[1]);
  const auto shared = dir / "shared.ply";
  for (int round = 0; round < 3; ++round) {
    std::vector<std::unique_ptr<Background>> runs;
    for (std::size_t r = 0; r < inputs.size(); ++r) {
      runs.push_back(std::make_unique<Background>(
          std::vector<std::string>{"estimate", inputs[r].string(), "-o", shared.string(),
                                   "--method", "plane", "--quiet"},
          dir.path(), "run" + std::to_string(r)));
    }
    for (auto& run : runs) EXPECT_EQ(run->wait(), 0) << run->err();
    const std::string result = read_file(shared);
    EXPECT_TRUE(result == whole[0] || result == whole[1])
        << "a mix of " << result.size() << " bytes";
  }
  for (const std::string& name : entries(dir.path())) EXPECT_NE(name.front(), '.') << name;
}

// ---------------------------------------------------------------- an input that changes

TEST(CliFaults, InputTruncatedWhileBeingReadIsAClearError) {
  TempDir dir;
  const auto input = sphere(dir, "in.ply", 20000);  // about 600 KB: several read chunks
  // The shim truncates the file to half its size on the process's first fread, i.e. after the
  // reader has opened it and taken its size, as another process would.
  const std::string prefix =
      "ASAN_OPTIONS=\"$ASAN_OPTIONS:verify_asan_link_order=0\" "
      "LD_PRELOAD='" VBNOISE_TRUNCATE_SHIM "' VBNOISE_TRUNCATE_ON_READ='" +
      input.string() + "' ";
  const CliResult result =
      run_cli({"estimate", input.string(), "-o", (dir / "out.ply").string()}, prefix);
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_THAT(result.err, HasSubstr("in.ply: the file changed size while being read"));
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));
}

}  // namespace
}  // namespace vbnoise::test
