#include "db/npz.h"

#include <boost/crc.hpp>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace pcid::db {
namespace {

void Put16(std::string& s, std::uint16_t v) {
  s += static_cast<char>(v & 0xff);
  s += static_cast<char>(v >> 8);
}
void Put32(std::string& s, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s += static_cast<char>((v >> (8 * k)) & 0xff);
}

// The .npy v1.0 header: magic, version, header length, then the dict padded with spaces to a
// multiple of 64 bytes and ended by a newline.
std::string NpyHeader(const std::string& descr, const std::vector<std::size_t>& shape) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (";
  for (std::size_t d : shape) dict += std::to_string(d) + ",";
  if (shape.size() > 1) dict.pop_back();
  dict += "), }";
  const std::size_t preamble = 10;
  std::size_t total = preamble + dict.size() + 1;
  dict.append((64 - total % 64) % 64, ' ');
  dict += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  Put16(out, static_cast<std::uint16_t>(dict.size()));
  return out + dict;
}

std::size_t Count(const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  return n;
}

template <typename T>
std::string Bytes(const std::vector<T>& data) {
  static_assert(std::numeric_limits<double>::is_iec559);
  std::string out(data.size() * sizeof(T), '\0');  // little-endian host (x86-64, aarch64)
  if (!data.empty()) std::memcpy(out.data(), data.data(), out.size());
  return out;
}

}  // namespace

NpzWriter::NpzWriter(const std::string& path) : path_(path), file_(std::fopen(path.c_str(), "wb")) {
  if (!file_) throw std::runtime_error(path + ": cannot write");
}

NpzWriter::~NpzWriter() {
  try {
    Close();
  } catch (const std::exception&) {
    // Close() reports errors to callers that call it; a destructor cannot.
  }
}

void NpzWriter::AddRaw(const std::string& name, const std::string& descr,
                       const std::vector<std::size_t>& shape, const std::string& payload) {
  const std::string body = NpyHeader(descr, shape) + payload;
  const std::string file = name + ".npy";
  if (offset_ + body.size() + file.size() + 30 > std::numeric_limits<std::uint32_t>::max()) {
    throw std::runtime_error(path_ + ": larger than 4 GiB, which this writer (no zip64) refuses");
  }
  boost::crc_32_type crc;
  crc.process_bytes(body.data(), body.size());
  Entry e{file, crc.checksum(), static_cast<std::uint32_t>(body.size()), offset_};
  std::string local;
  Put32(local, 0x04034b50);
  Put16(local, 20);    // version needed
  Put16(local, 0);     // flags
  Put16(local, 0);     // stored
  Put16(local, 0);     // time
  Put16(local, 0x21);  // date: 1980-01-01
  Put32(local, e.crc);
  Put32(local, e.size);
  Put32(local, e.size);
  Put16(local, static_cast<std::uint16_t>(file.size()));
  Put16(local, 0);
  local += file;
  if (std::fwrite(local.data(), 1, local.size(), file_) != local.size() ||
      std::fwrite(body.data(), 1, body.size(), file_) != body.size()) {
    throw std::runtime_error(path_ + ": write failed");
  }
  offset_ += static_cast<std::uint32_t>(local.size() + body.size());
  entries_.push_back(std::move(e));
}

void NpzWriter::Add(const std::string& name, const std::vector<std::size_t>& shape,
                    const std::vector<double>& data) {
  if (Count(shape) != data.size()) throw std::invalid_argument(name + ": shape and size differ");
  AddRaw(name, "<f8", shape, Bytes(data));
}

void NpzWriter::Add(const std::string& name, const std::vector<std::size_t>& shape,
                    const std::vector<std::int64_t>& data) {
  if (Count(shape) != data.size()) throw std::invalid_argument(name + ": shape and size differ");
  AddRaw(name, "<i8", shape, Bytes(data));
}

void NpzWriter::Add(const std::string& name, const std::vector<std::size_t>& shape,
                    const std::vector<std::int8_t>& data) {
  if (Count(shape) != data.size()) throw std::invalid_argument(name + ": shape and size differ");
  AddRaw(name, "|i1", shape, Bytes(data));
}

void NpzWriter::Add(const std::string& name, const std::vector<std::string>& data) {
  std::size_t width = 1;
  for (const std::string& s : data) width = std::max(width, s.size());
  std::vector<std::uint32_t> ucs4(data.size() * width, 0);
  for (std::size_t i = 0; i < data.size(); ++i) {
    for (std::size_t k = 0; k < data[i].size(); ++k) {
      ucs4[i * width + k] = static_cast<unsigned char>(data[i][k]);
    }
  }
  AddRaw(name, "<U" + std::to_string(width), {data.size()}, Bytes(ucs4));
}

void NpzWriter::Close() {
  if (!file_) return;
  std::string central;
  for (const Entry& e : entries_) {
    Put32(central, 0x02014b50);
    Put16(central, 20);  // made by
    Put16(central, 20);  // needed
    Put16(central, 0);
    Put16(central, 0);
    Put16(central, 0);
    Put16(central, 0x21);
    Put32(central, e.crc);
    Put32(central, e.size);
    Put32(central, e.size);
    Put16(central, static_cast<std::uint16_t>(e.name.size()));
    Put16(central, 0);  // extra
    Put16(central, 0);  // comment
    Put16(central, 0);  // disk
    Put16(central, 0);  // internal attributes
    Put32(central, 0);  // external attributes
    Put32(central, e.offset);
    central += e.name;
  }
  std::string end;
  Put32(end, 0x06054b50);
  Put16(end, 0);
  Put16(end, 0);
  Put16(end, static_cast<std::uint16_t>(entries_.size()));
  Put16(end, static_cast<std::uint16_t>(entries_.size()));
  Put32(end, static_cast<std::uint32_t>(central.size()));
  Put32(end, offset_);
  Put16(end, 0);
  central += end;
  const bool ok = std::fwrite(central.data(), 1, central.size(), file_) == central.size();
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) throw std::runtime_error(path_ + ": write failed");
}

}  // namespace pcid::db
