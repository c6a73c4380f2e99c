// Helpers for the I/O tests: catching IoError messages and writing binary fixtures by hand.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>

#include "test_support.hpp"
#include "vbnoise/io/point_io.hpp"

namespace vbnoise::test {

/// The IoError message that `action` throws, or "" (with a test failure) if it throws none.
inline std::string io_error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const io::IoError& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected an IoError";
  return "";
}

/// Checks the message shape every reader promises: "<path>: ...", one line, with `phrase`.
inline void expect_io_message(const std::string& message, const std::filesystem::path& path,
                              const std::string& phrase) {
  EXPECT_TRUE(message.starts_with(path.string() + ": ")) << message;
  EXPECT_THAT(message, ::testing::HasSubstr(phrase));
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

inline void expect_read_error(const std::filesystem::path& path, const std::string& phrase) {
  SCOPED_TRACE(path.filename().string());
  expect_io_message(io_error_of([&] { io::read_point_cloud(path); }), path, phrase);
}

inline void expect_mesh_error(const std::filesystem::path& path, const std::string& phrase) {
  SCOPED_TRACE(path.filename().string());
  expect_io_message(io_error_of([&] { io::read_mesh(path); }), path, phrase);
}

/// Appends `value` in the requested byte order.
template <typename T>
void append_bytes(std::string& out, T value, bool big_endian = false) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(raw, raw + sizeof(T));
  out.append(raw, sizeof(T));
}

/// The shared data folder's file, or "" when the data (or that file) is absent.
inline std::filesystem::path shared_file(const std::string& relative) {
  const std::filesystem::path root = shared_data_dir();
  if (root.empty() || !std::filesystem::exists(root / relative)) return {};
  return root / relative;
}

}  // namespace vbnoise::test
