// Memory bounded by the file: a header count that the file's size cannot hold is refused before
// anything is allocated. Each case is a file of a few hundred bytes claiming 10^12 points (or
// 5 * 10^6, which an unchecked reader could allocate and survive), run through the CLI under an
// address-space limit (RLIMIT_AS, as `ulimit -v` sets it) far below what the claim would take:
// it must exit 1 with a one-line error that names the file, within a few MB of RSS. Under
// AddressSanitizer, which reserves terabytes of address space, the limit is ASan's own
// max_allocation_size_mb instead: any single allocation over 64 MB aborts the run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

#include "vbnoise/io/point_io.hpp"

#include "sanitizers.hpp"
#include "test_support.hpp"

namespace vbnoise::test {
namespace {

using ::testing::HasSubstr;

constexpr bool kAddressSanitizer = VBNOISE_TEST_ASAN;

constexpr rlim_t kAddressSpaceLimit = 64ull << 20;  // a whole small estimate runs in 20 MB
constexpr long kMaxRssKib = 16 * 1024;

struct Outcome {
  int exit_code;
  std::string err;
  long max_rss_kib;
};

/// Runs `vbnoise estimate input -o out (+ extra)` under the limit (the address space limit only
/// when `limit_address_space`: a run of several threads reserves more); its exit code, stderr,
/// peak RSS.
Outcome run_limited(const std::filesystem::path& input, const TempDir& dir,
                    const std::string& output = "out.ply", std::vector<std::string> extra = {},
                    bool limit_address_space = true) {
  std::vector<std::string> args = {cli_path(), "estimate", input.string(), "-o",
                                   (dir / output).string()};
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  const std::string err = (dir / "err").string();
  const pid_t pid = fork();
  if (pid == 0) {
    const rlimit limit = {kAddressSpaceLimit, kAddressSpaceLimit};
    if (!kAddressSanitizer && limit_address_space) setrlimit(RLIMIT_AS, &limit);
    if (kAddressSanitizer) {
      const char* options = std::getenv("ASAN_OPTIONS");
      const std::string asan = std::string(options ? options : "") + ":max_allocation_size_mb=64";
      setenv("ASAN_OPTIONS", asan.c_str(), 1);
    }
    const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(e, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return {code, read_file(err), usage.ru_maxrss};
}

struct HugeCount {
  std::string name;     // test label
  std::string file;     // its extension picks the reader
  std::string content;  // a few hundred bytes
};

void PrintTo(const HugeCount& huge, std::ostream* os) {
  *os << huge.name;
}

template <typename T>
void append(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));  // little-endian hosts
}

std::string ply(const std::string& format, const std::string& count) {
  std::string text = "ply\nformat " + format + " 1.0\nelement vertex " + count +
                     "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  if (format == "ascii") return text + "1 2 3\n4 5 6\n";
  for (int i = 0; i < 6; ++i) append(text, 1.0f);
  return text;
}

std::string pcd(const std::string& data, const std::string& count) {
  std::string text = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
                     count + "\nHEIGHT 1\nPOINTS " + count + "\nDATA " + data + "\n";
  if (data == "ascii") return text + "1 2 3\n4 5 6\n";
  for (int i = 0; i < 6; ++i) append(text, 1.0f);
  return text;
}

/// A LAS 1.4 header (375 bytes) with point format 6 and a 64-bit point count, then one record.
std::string las(std::uint64_t count) {
  std::string bytes(375, '\0');
  bytes.replace(0, 4, "LASF");
  bytes[24] = 1;
  bytes[25] = 4;
  const auto put = [&](std::size_t at, auto value) {
    std::memcpy(bytes.data() + at, &value, sizeof value);
  };
  put(94, std::uint16_t{375});
  put(96, std::uint32_t{375});
  bytes[104] = 6;
  put(105, std::uint16_t{30});
  for (int axis = 0; axis < 3; ++axis) put(131 + 8 * axis, 0.01);
  put(247, count);
  return bytes + std::string(30, '\1');
}

std::string off(const std::string& count) {
  return "OFF\n" + count + " 0 0\n0 0 0\n1 0 0\n0 1 0\n";
}

class MemoryBound : public ::testing::TestWithParam<HugeCount> {};

TEST_P(MemoryBound, HugeCountExitsOneWithinTheLimit) {
  const HugeCount& huge = GetParam();
  TempDir dir;
  const auto input = dir / huge.file;
  write_text(input, huge.content);
  ASSERT_LT(huge.content.size(), 600u);
  const Outcome outcome = run_limited(input, dir);
  EXPECT_EQ(outcome.exit_code, 1) << outcome.err;
  EXPECT_THAT(outcome.err, HasSubstr(input.string() + ": "));
  EXPECT_THAT(outcome.err, HasSubstr("truncated"));
  EXPECT_THAT(outcome.err, ::testing::Not(HasSubstr("bad_alloc")));
  EXPECT_EQ(std::count(outcome.err.begin(), outcome.err.end(), '\n'), 1) << outcome.err;
  if (!kAddressSanitizer) {
    EXPECT_LT(outcome.max_rss_kib, kMaxRssKib);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));
}

// A file that never ends (a link to /dev/zero, a device, a pipe that keeps writing) cannot be
// held in memory: a one-line error that names it, not a bad_alloc or the OOM killer.
TEST(MemoryBound, AnEndlessInputExitsOneWithinTheLimit) {
  if (kAddressSanitizer) {
    // ASan's operator new reports out of memory and aborts: it never throws std::bad_alloc.
    GTEST_SKIP() << "AddressSanitizer's operator new aborts instead of throwing std::bad_alloc";
  }
  TempDir dir;
  const auto input = dir / "endless.xyz";
  std::filesystem::create_symlink("/dev/zero", input);
  const Outcome outcome = run_limited(input, dir);
  EXPECT_EQ(outcome.exit_code, 1) << outcome.err;
  EXPECT_THAT(outcome.err, HasSubstr(input.string() + ": out of memory after reading "));
  EXPECT_THAT(outcome.err, HasSubstr("not a regular file"));
  EXPECT_EQ(std::count(outcome.err.begin(), outcome.err.end(), '\n'), 1) << outcome.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));
}

// A binary format's magic is checked on the first 64 KiB: an endless input, or a huge file of
// another kind, named .ply or .las is refused at once by its first bytes, not read whole.
TEST(MemoryBound, AnEndlessInputWithoutTheMagicIsRefusedAtOnce) {
  TempDir dir;
  for (const char* name : {"endless.ply", "endless.las", "sparse.ply", "sparse.las"}) {
    const auto input = dir / name;
    if (std::string(name).starts_with("sparse")) {
      // A terabyte of zeros, sparse: the buffer for it had been reserved before the check.
      { std::ofstream create(input); }
      std::filesystem::resize_file(input, std::uintmax_t{1} << 40);
    } else {
      std::filesystem::create_symlink("/dev/zero", input);
    }
    const Outcome outcome = run_limited(input, dir);
    EXPECT_EQ(outcome.exit_code, 1) << outcome.err;
    EXPECT_THAT(outcome.err, HasSubstr(input.string() + ": not a "));
    EXPECT_EQ(std::count(outcome.err.begin(), outcome.err.end(), '\n'), 1) << outcome.err;
    if (!kAddressSanitizer) {
      EXPECT_LT(outcome.max_rss_kib, kMaxRssKib);
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));
  }
}

// Declared sizes the reader checks only loosely hold no memory beyond the file: an ascii PCD of
// 2,003 fields and 100,000 blank lines had reserved 100,000 values for each field (1.6 GB, out
// of memory from 200 KB); a compressed PCD of 0xFF bytes, 88 times smaller than it says it
// expands to (the most that LZF can), had been given its whole output, zeroed, before the
// decoder failed at the first byte (44 MB resident from 0.5 MB).
TEST(MemoryBound, LooseBoundsHoldNoMemoryBeyondTheFile) {
  TempDir dir;
  std::string fields = "x y z", sizes = "4 4 4", types = "F F F", counts = "1 1 1";
  for (int f = 0; f < 2000; ++f) {
    fields += " f" + std::to_string(f);
    sizes += " 4";
    types += " F";
    counts += " 1";
  }
  const auto wide = dir / "wide.pcd";
  write_text(wide, "VERSION 0.7\nFIELDS " + fields + "\nSIZE " + sizes + "\nTYPE " + types +
                       "\nCOUNT " + counts +
                       "\nWIDTH 100000\nHEIGHT 1\nPOINTS 100000\nDATA ascii\n" +
                       std::string(200000, '\n'));
  Outcome outcome = run_limited(wide, dir);
  EXPECT_EQ(outcome.exit_code, 1) << outcome.err;
  EXPECT_THAT(outcome.err, HasSubstr(wide.string() + ": truncated ascii body"));
  if (!kAddressSanitizer) {
    EXPECT_LT(outcome.max_rss_kib, kMaxRssKib);
  }

  const std::uint32_t points = 3666667, expanded = points * 12, packed = expanded / 88 + 1;
  std::string compressed =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
      "WIDTH " +
      std::to_string(points) + "\nHEIGHT 1\nPOINTS " + std::to_string(points) +
      "\nDATA binary_compressed\n";
  append(compressed, packed);
  append(compressed, expanded);
  compressed += std::string(packed, '\xFF');
  const auto garbage = dir / "garbage.pcd";
  write_text(garbage, compressed);
  // Its output buffer is reserved (44 MB of address space), so only resident memory is bounded.
  outcome = run_limited(garbage, dir, "out.ply", {}, false);
  EXPECT_EQ(outcome.exit_code, 1) << outcome.err;
  EXPECT_THAT(outcome.err, HasSubstr(garbage.string() + ": bad LZF stream"));
  if (!kAddressSanitizer) {
    EXPECT_LT(outcome.max_rss_kib, kMaxRssKib);
  }
}

// Out of core, a LAS input's EVLRs and waveforms (often larger than its points) are copied to
// the output part by part: they were read whole, twice (240 MB of RSS for a 100 MB waveform EVLR,
// against 42 MB now, as without it).
TEST(MemoryBound, OutOfCoreEvlrsAreCopiedNotHeld) {
  TempDir dir;
  PointCloud plane;
  for (int i = 0; i < 3000; ++i) {
    plane.positions.emplace_back(0.01 * (i % 60), 0.01 * (i / 60), 0.001 * std::sin(i));
  }
  const auto input = dir / "waveforms.las";
  io::write_las(input, plane);
  std::string bytes = read_file(input);
  const std::uint64_t first_evlr = bytes.size();
  std::memcpy(bytes.data() + 235, &first_evlr, 8);
  bytes[243] = 1;  // one EVLR
  std::string evlr(60, '\0');
  evlr.replace(2, 9, "LASF_Spec");
  const std::uint16_t waveforms = 65535;
  const std::uint64_t payload = 160ull << 20;
  std::memcpy(evlr.data() + 18, &waveforms, 2);
  std::memcpy(evlr.data() + 20, &payload, 8);
  std::ofstream file(input, std::ios::binary | std::ios::trunc);
  file << bytes << evlr;
  const std::string megabyte(1 << 20, 'W');
  for (std::uint64_t i = 0; i < (payload >> 20); ++i) file << megabyte;
  file.close();
  const Outcome outcome =
      run_limited(input, dir, "out.las", {"--tile-size", "0.2", "--quiet"}, false);
  ASSERT_EQ(outcome.exit_code, 0) << outcome.err;
  if (!kAddressSanitizer) {
    EXPECT_LT(outcome.max_rss_kib, 80 * 1024);  // half the EVLR (a run without it: about 42 MB)
  }
  const std::string out = read_file(dir / "out.las");
  std::uint64_t moved = 0;
  std::memcpy(&moved, out.data() + 235, 8);
  ASSERT_EQ(out.size(), moved + evlr.size() + payload);
  EXPECT_EQ(out.substr(moved, evlr.size()), evlr);
  EXPECT_EQ(out.find_first_not_of('W', moved + evlr.size()), std::string::npos);
}

constexpr const char* kTera = "1000000000000";
constexpr const char* kMillions = "5000000";

INSTANTIATE_TEST_SUITE_P(
    Files, MemoryBound,
    ::testing::Values(HugeCount{"PlyBinaryTera", "tera.ply", ply("binary_little_endian", kTera)},
                      HugeCount{"PlyBinaryMillions", "m.ply", ply("binary_big_endian", kMillions)},
                      HugeCount{"PlyAsciiTera", "tera.ply", ply("ascii", kTera)},
                      HugeCount{"PlyAsciiMillions", "m.ply", ply("ascii", kMillions)},
                      HugeCount{"PcdBinaryTera", "tera.pcd", pcd("binary", kTera)},
                      HugeCount{"PcdAsciiTera", "tera.pcd", pcd("ascii", kTera)},
                      HugeCount{"PcdAsciiMillions", "m.pcd", pcd("ascii", kMillions)},
                      HugeCount{"LasTera", "tera.las", las(1000000000000ull)},
                      HugeCount{"LasMillions", "m.las", las(5000000)},
                      HugeCount{"OffTera", "tera.off", off(kTera)},
                      HugeCount{"OffMillions", "m.off", off(kMillions)}),
    [](const ::testing::TestParamInfo<HugeCount>& info) { return info.param.name; });

}  // namespace
}  // namespace vbnoise::test
