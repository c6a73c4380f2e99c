// Writing the CLI's side outputs (CSV, JSON) without ever leaving a partial file.
#pragma once

#include <filesystem>
#include <string_view>

namespace vbnoise::cli {

/// Writes `content` to a temporary file beside `path` and renames it over `path`.
/// Throws io::IoError naming `path` when the folder is missing or a write fails; the temporary
/// is removed then, so nothing partial is left.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace vbnoise::cli
