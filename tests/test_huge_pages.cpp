#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace {

/// Output of the probe run with `environment` (an `env` argument list) and one line on stdin.
std::string probe(const std::string& environment) {
  const std::string command = "printf 'kept\\n' | env -u GLIBC_TUNABLES -u VBNOISE_HUGE_PAGES " +
                              environment + " '" VBNOISE_HUGE_PAGES_PROBE "' first second";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return "popen failed";
  std::string output;
  char buffer[256];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  ::pclose(pipe);
  return output;
}

bool glibc_has_the_tunable() {
#if defined(__linux__) && defined(__GLIBC__) && \
    (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 35))
  return true;
#else
  return false;
#endif
}

TEST(HugePages, RestartAddsTheTunableOnceAndKeepsArgumentsAndStdin) {
  if (!glibc_has_the_tunable()) GTEST_SKIP() << "needs Linux with glibc 2.35 or newer";
  EXPECT_EQ(probe(""), "tunables=glibc.malloc.hugetlb=1\nargs=3\nstdin=kept\n");
}

TEST(HugePages, TheUsersTunablesAreKept) {
  if (!glibc_has_the_tunable()) GTEST_SKIP() << "needs Linux with glibc 2.35 or newer";
  EXPECT_EQ(probe("GLIBC_TUNABLES=glibc.malloc.perturb=0"),
            "tunables=glibc.malloc.perturb=0:glibc.malloc.hugetlb=1\nargs=3\nstdin=kept\n");
  // A hugetlb setting of the user's own wins: no restart.
  EXPECT_EQ(probe("GLIBC_TUNABLES=glibc.malloc.hugetlb=0"),
            "tunables=glibc.malloc.hugetlb=0\nargs=3\nstdin=kept\n");
}

TEST(HugePages, ZeroTurnsItOff) {
  EXPECT_EQ(probe("VBNOISE_HUGE_PAGES=0"), "tunables=\nargs=3\nstdin=kept\n");
}

}  // namespace
