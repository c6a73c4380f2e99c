// The reader's options as every command that reads a point cloud takes them (io::ReadOptions),
// under one name and one description.
#pragma once

#include <CLI/CLI.hpp>

#include "vbnoise/io/point_io.hpp"

namespace vbnoise::cli {

/// Registers --columns (ReadOptions::columns: the names of a text input's columns) on `cmd`.
void add_read_options(CLI::App& cmd, io::ReadOptions& read);

}  // namespace vbnoise::cli
