// Test helper of test_huge_pages: restarts as the CLI does, then prints what it runs with.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "vbnoise/huge_pages.hpp"

int main(int argc, char** argv) {
  vbnoise::restart_with_huge_pages(argv);
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  std::string line;
  std::getline(std::cin, line);
  std::printf("tunables=%s\nargs=%d\nstdin=%s\n", tunables != nullptr ? tunables : "", argc,
              line.c_str());
  return 0;
}
