#include "vbnoise/huge_pages.hpp"

#include <cstdlib>
#include <cstring>
#include <string>

#if defined(__linux__)
#include <unistd.h>
#endif

namespace vbnoise {

void restart_with_huge_pages(char** argv) {
#if defined(__linux__) && defined(__GLIBC__) && \
    (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 35))
  const char* choice = std::getenv("VBNOISE_HUGE_PAGES");
  if (choice != nullptr && std::strcmp(choice, "0") == 0) return;
  const char* found = std::getenv("GLIBC_TUNABLES");
  const std::string tunables = found != nullptr ? found : "";
  // Set already: by the restart itself (so it happens once), or by the user, who wins.
  if (tunables.find("glibc.malloc.hugetlb") != std::string::npos) return;
  const std::string value = (tunables.empty() ? "" : tunables + ":") + "glibc.malloc.hugetlb=1";
  if (::setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  // No restart (no /proc, say): go on as we are, and pass no changed setting to children.
  if (found != nullptr) {
    ::setenv("GLIBC_TUNABLES", tunables.c_str(), 1);
  } else {
    ::unsetenv("GLIBC_TUNABLES");
  }
#else
  (void)argv;
#endif
}

}  // namespace vbnoise
