// Flat byte buffers for the messages between ranks: values copied in and out as their bytes.
// Every rank runs the same executable on the same kind of machine, so no byte order or layout
// conversion is needed.
#pragma once

#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

namespace vbnoise::mpi {

/// Appends the bytes of trivially copyable values to a string.
class ByteWriter {
 public:
  explicit ByteWriter(std::string& out) : out_(out) {}
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <class T>
  void put_array(const T* values, std::size_t count) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (count == 0) return;  // `values` may be null
    out_.append(reinterpret_cast<const char*>(values), count * sizeof(T));
  }

 private:
  std::string& out_;
};

/// Reads back what a ByteWriter wrote, in the same order.
class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : bytes_(bytes) {}
  bool done() const { return at_ == bytes_.size(); }
  template <class T>
  T get() {
    T value;
    get_array(&value, 1);
    return value;
  }
  template <class T>
  void get_array(T* values, std::size_t count) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (count == 0) return;  // `values` may be null
    const std::size_t size = count * sizeof(T);
    if (bytes_.size() - at_ < size) throw std::logic_error("ByteReader: message too short");
    std::memcpy(values, bytes_.data() + at_, size);
    at_ += size;
  }

 private:
  std::string_view bytes_;
  std::size_t at_ = 0;
};

}  // namespace vbnoise::mpi
