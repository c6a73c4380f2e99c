#include "read_options.hpp"

namespace vbnoise::cli {

void add_read_options(CLI::App& cmd, io::ReadOptions& read) {
  cmd.add_option("--columns", read.columns,
                 "A text input's column names, as a header line would give them, for a file "
                 "without one: \"x y z intensity\", \"x y z r g b nx ny nz\" (every column, x y "
                 "z among them, or the normals or colours after the first three; the file's own "
                 "header line is skipped)");
}

}  // namespace vbnoise::cli
