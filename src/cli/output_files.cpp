#include "output_files.hpp"

#include <unistd.h>

#include <fstream>
#include <string>

#include "vbnoise/io/point_io.hpp"

namespace vbnoise::cli {

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  std::string name = path.filename().string();
  name.insert(0, 1, '.');  // (not "." + name: GCC 12 warns falsely with -Wrestrict there)
  name.append(".tmp-").append(std::to_string(::getpid()));
  const std::filesystem::path temporary = folder / name;
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw io::IoError(path.string() + ": cannot create the file");
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw io::IoError(path.string() + ": write failed");
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw io::IoError(path.string() + ": cannot replace the file");
  }
}

}  // namespace vbnoise::cli
