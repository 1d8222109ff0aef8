// A NumPy .npz writer: a zip archive (stored, not compressed; zip64 is not written) of .npy
// version 1.0 arrays, which numpy.load reads as a mapping of names to arrays. It writes
// little-endian float64, int64 and int8 arrays and fixed-width unicode ('<U') string arrays of
// any shape; it reads nothing.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pcid::db {

class NpzWriter {
 public:
  // Opens `path` for writing (std::runtime_error naming the path when it cannot).
  explicit NpzWriter(const std::string& path);
  ~NpzWriter();
  NpzWriter(const NpzWriter&) = delete;
  NpzWriter& operator=(const NpzWriter&) = delete;

  // Each adds `<name>.npy` with `shape` (row-major; the product of shape must equal data.size()).
  void Add(const std::string& name, const std::vector<std::size_t>& shape,
           const std::vector<double>& data);
  void Add(const std::string& name, const std::vector<std::size_t>& shape,
           const std::vector<std::int64_t>& data);
  void Add(const std::string& name, const std::vector<std::size_t>& shape,
           const std::vector<std::int8_t>& data);
  // A 1-d array of strings, as '<U<n>' with n the longest string's length (ASCII expected; each
  // byte becomes one code point).
  void Add(const std::string& name, const std::vector<std::string>& data);
  // Writes the central directory and closes the file; the destructor does it if not called.
  void Close();

 private:
  void AddRaw(const std::string& name, const std::string& descr,
              const std::vector<std::size_t>& shape, const std::string& payload);
  struct Entry {
    std::string name;
    std::uint32_t crc = 0, size = 0, offset = 0;
  };
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<Entry> entries_;
  std::uint32_t offset_ = 0;
};

}  // namespace pcid::db
