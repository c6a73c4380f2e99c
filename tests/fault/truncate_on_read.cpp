// A test shim, loaded with LD_PRELOAD into the vbnoise CLI: on the process's first fread() it
// truncates the file named by $VBNOISE_TRUNCATE_ON_READ to half its size, then reads on. This
// is what another process truncating the input under the reader does, made deterministic.
#include <dlfcn.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace {

using Fread = std::size_t (*)(void*, std::size_t, std::size_t, std::FILE*);

void truncate_once() {
  static bool done = false;
  if (done) return;
  done = true;
  const char* path = std::getenv("VBNOISE_TRUNCATE_ON_READ");
  struct stat info {};
  if (path != nullptr && ::stat(path, &info) == 0) ::truncate(path, info.st_size / 2);
}

}  // namespace

extern "C" std::size_t fread(void* buffer, std::size_t size, std::size_t count, std::FILE* file) {
  static const auto real = reinterpret_cast<Fread>(dlsym(RTLD_NEXT, "fread"));
  truncate_once();
  return real(buffer, size, count, file);
}
