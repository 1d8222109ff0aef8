#include "tests/common/zarr_writer.h"

#include <blosc.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "tests/common/test_util.h"

namespace pcid::testing {
namespace fs = std::filesystem;

void WriteZarrArray(const std::string& root, const std::string& name,
                    const std::vector<double>& values, const std::vector<std::int64_t>& shape,
                    const std::vector<std::int64_t>& chunks, const std::string& dtype,
                    bool compress) {
  const fs::path dir = fs::path(root) / name;
  fs::create_directories(dir);
  auto list = [](const std::vector<std::int64_t>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
    return s + "]";
  };
  const std::string comp =
      compress ? R"({"blocksize": 0, "clevel": 5, "cname": "zstd", "id": "blosc", "shuffle": 2})"
               : "null";
  WriteText((dir / ".zarray").string(),
            "{\"chunks\": " + list(chunks) + ", \"compressor\": " + comp + ", \"dtype\": \"" +
                dtype + "\", \"fill_value\": 0, \"filters\": null, \"order\": \"C\", \"shape\": " +
                list(shape) + ", \"zarr_format\": 2}");
  const int item = dtype == "<f4" ? 4 : 8;
  const std::int64_t cols = shape.size() > 1 ? shape[1] : 1;
  const std::int64_t ccols = chunks.size() > 1 ? chunks[1] : 1;
  const std::int64_t crows = chunks[0];
  for (std::int64_t ci = 0; ci * crows < shape[0]; ++ci) {
    for (std::int64_t cj = 0; cj * ccols < cols; ++cj) {
      std::vector<std::uint8_t> raw(static_cast<std::size_t>(crows * ccols * item), 0);
      for (std::int64_t r = 0; r < crows; ++r) {
        for (std::int64_t c = 0; c < ccols; ++c) {
          const std::int64_t row = ci * crows + r, col = cj * ccols + c;
          if (row >= shape[0] || col >= cols) continue;
          const double v = values[static_cast<std::size_t>(row * cols + col)];
          std::uint8_t* p = raw.data() + (r * ccols + c) * item;
          if (dtype == "<f4") {
            const float f = static_cast<float>(v);
            std::memcpy(p, &f, 4);
          } else if (dtype == "<f8") {
            std::memcpy(p, &v, 8);
          } else {
            const auto i = static_cast<std::int64_t>(v);
            std::memcpy(p, &i, 8);
          }
        }
      }
      std::string bytes;
      if (compress) {
        std::vector<char> out(raw.size() + BLOSC_MAX_OVERHEAD);
        const int n =
            blosc_compress_ctx(5, BLOSC_BITSHUFFLE, static_cast<std::size_t>(item), raw.size(),
                               raw.data(), out.data(), out.size(), "zstd", 0, 1);
        if (n <= 0) throw std::runtime_error("blosc_compress_ctx failed");
        bytes.assign(out.data(), static_cast<std::size_t>(n));
      } else {
        bytes.assign(reinterpret_cast<const char*>(raw.data()), raw.size());
      }
      const std::string key =
          shape.size() > 1 ? std::to_string(ci) + "." + std::to_string(cj) : std::to_string(ci);
      WriteText((dir / key).string(), bytes);
    }
  }
}

void WriteReplay(const std::string& root, const std::vector<std::vector<double>>& states,
                 const std::vector<std::vector<double>>& actions) {
  std::vector<double> s, a, ends;
  for (std::size_t e = 0; e < states.size(); ++e) {
    s.insert(s.end(), states[e].begin(), states[e].end());
    a.insert(a.end(), actions[e].begin(), actions[e].end());
    ends.push_back(static_cast<double>(s.size() / 2));
  }
  const auto frames = static_cast<std::int64_t>(s.size() / 2);
  WriteText(root + "/.zgroup", "{\"zarr_format\": 2}");
  WriteZarrArray(root, "data/state", s, {frames, 2}, {7, 2}, "<f4");
  WriteZarrArray(root, "data/action", a, {frames, 2}, {7, 2}, "<f4");
  WriteZarrArray(root, "meta/episode_ends", ends, {static_cast<std::int64_t>(ends.size())}, {4},
                 "<i8");
}

}  // namespace pcid::testing
