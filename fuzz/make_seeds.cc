// Writes the generated part of the seed corpus: zarr inputs (a .zarray, a NUL byte, one chunk)
// with raw and blosc chunks of several codecs, dtypes and byte orders, and small HDF5 files in
// robomimic's layout (as tests/data/hdf5_test.cc writes them) with contiguous, chunked, compressed
// and compact storage. Usage: fuzz_make_seeds OUT_DIR (writes OUT_DIR/zarr/gen_* and
// OUT_DIR/hdf5/gen_*). The corpus in fuzz/corpus was made with it; it is not built by default
// (cmake --build BUILD --target fuzz_make_seeds).
#include <blosc.h>
#include <hdf5.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// Element i of an array as `item_size` bytes, little-endian unless big_endian.
template <typename T>
std::string Elements(int n, bool big_endian, T (*value)(int)) {
  std::string out;
  for (int i = 0; i < n; ++i) {
    const T v = value(i);
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian) {
      for (std::size_t k = 0; k < sizeof(T) / 2; ++k) std::swap(b[k], b[sizeof(T) - 1 - k]);
    }
    out.append(b, sizeof(T));
  }
  return out;
}

std::string Blosc(const std::string& raw, int typesize, const char* codec, int clevel,
                  int shuffle) {
  std::string out(raw.size() + BLOSC_MAX_OVERHEAD, '\0');
  const int n = blosc_compress_ctx(clevel, shuffle, static_cast<std::size_t>(typesize), raw.size(),
                                   raw.data(), out.data(), out.size(), codec, 0, 1);
  if (n <= 0) throw std::runtime_error(std::string("blosc_compress_ctx failed for ") + codec);
  out.resize(static_cast<std::size_t>(n));
  return out;
}

std::string Zarray(const std::string& shape, const std::string& chunks, const std::string& dtype,
                   const std::string& compressor, const std::string& extra = "") {
  return "{\"chunks\": " + chunks + ", \"compressor\": " + compressor + ", \"dtype\": \"" + dtype +
         "\", \"fill_value\": 0, \"filters\": null, \"order\": \"C\", \"shape\": " + shape + extra +
         ", \"zarr_format\": 2}";
}

std::string BloscMeta(const char* codec, int clevel, int shuffle) {
  return "{\"blocksize\": 0, \"clevel\": " + std::to_string(clevel) + ", \"cname\": \"" + codec +
         "\", \"id\": \"blosc\", \"shuffle\": " + std::to_string(shuffle) + "}";
}

void WriteZarrSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  auto seed = [&](const std::string& name, const std::string& zarray, const std::string& chunk) {
    WriteBytes(dir / ("gen_" + name), zarray + std::string(1, '\0') + chunk);
  };
  const std::string f8 = Elements<double>(8, false, [](int i) { return 0.5 * i - 1.0; });
  seed("raw_f8_2d", Zarray("[6, 2]", "[4, 2]", "<f8", "null"), f8);
  seed("raw_u1_1d", Zarray("[5]", "[5]", "|u1", "null"),
       Elements<std::uint8_t>(5, false, [](int i) { return std::uint8_t(250 + i); }));
  seed("raw_i1_sep", Zarray("[3, 2]", "[3, 2]", "|i1", "null", ", \"dimension_separator\": \"/\""),
       Elements<std::int8_t>(6, false, [](int i) { return std::int8_t(-3 + i); }));
  const std::string i8 =
      Elements<std::int64_t>(8, false, [](int i) { return std::int64_t(7 * i); });
  seed("blosc_lz4_i8", Zarray("[5]", "[8]", "<i8", BloscMeta("lz4", 5, 1)),
       Blosc(i8, 8, "lz4", 5, 1));
  const std::string be4 = Elements<std::int32_t>(6, true, [](int i) { return -100 * i; });
  seed("blosc_blosclz_be_i4",
       Zarray("[3, 3]", "[2, 3]", ">i4", BloscMeta("blosclz", 9, 2),
              ", \"dimension_separator\": \"/\""),
       Blosc(be4, 4, "blosclz", 9, 2));
  const std::string u2 = Elements<std::uint16_t>(10, false, [](int i) { return std::uint16_t(i); });
  seed("blosc_zlib_u2", Zarray("[10]", "[10]", "<u2", BloscMeta("zlib", 1, 0)),
       Blosc(u2, 2, "zlib", 1, 0));
  const std::string f4 = Elements<float>(20, false, [](int i) { return 0.25f * float(i); });
  seed("blosc_zstd_f4_stored", Zarray("[7, 5]", "[4, 5]", "<f4", BloscMeta("zstd", 0, 1)),
       Blosc(f4, 4, "zstd", 0, 1));
  const std::string be8 = Elements<double>(6, true, [](int i) { return 1e3 * i; });
  seed("blosc_lz4hc_be_f8", Zarray("[6, 1]", "[3, 2]", ">f8", BloscMeta("lz4hc", 4, 1)),
       Blosc(be8, 8, "lz4hc", 4, 1));
  const std::string u4 = Elements<std::uint32_t>(4, true, [](int i) { return 0xfffffff0u + i; });
  seed("blosc_zstd_be_u4", Zarray("[4]", "[4]", ">u4", BloscMeta("zstd", 3, 1)),
       Blosc(u4, 4, "zstd", 3, 1));
}

// Writes an HDF5 file with the C API; datasets are created with their intermediate groups.
class H5Writer {
 public:
  H5Writer(const std::string& path, bool latest_format) {
    const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (latest_format) H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    H5Pclose(fapl);
    if (file_ < 0) throw std::runtime_error("H5Fcreate failed: " + path);
  }
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;
  ~H5Writer() { H5Fclose(file_); }

  enum class Layout { kContiguous, kChunked, kDeflate, kCompact };

  // A frames x cols dataset (1-D when cols == 0) of `type` holding t + c / 8 + offset.
  void Write(const std::string& name, int frames, int cols, hid_t type, double offset,
             Layout layout = Layout::kContiguous) {
    std::vector<double> values;
    for (int t = 0; t < frames; ++t) {
      for (int c = 0; c < (cols == 0 ? 1 : cols); ++c) values.push_back(offset + t + c / 8.0);
    }
    const hsize_t dims[2] = {static_cast<hsize_t>(frames), static_cast<hsize_t>(cols)};
    const int rank = cols == 0 ? 1 : 2;
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunks[2] = {2, dims[1] == 0 ? 1 : dims[1]};
    if (layout == Layout::kChunked || layout == Layout::kDeflate) {
      H5Pset_chunk(dcpl, rank, chunks);
      if (layout == Layout::kDeflate) {
        H5Pset_shuffle(dcpl);
        H5Pset_deflate(dcpl, 6);
        H5Pset_fletcher32(dcpl);
      }
    } else if (layout == Layout::kCompact) {
      H5Pset_layout(dcpl, H5D_COMPACT);
    }
    const hid_t space = H5Screate_simple(rank, dims, nullptr);
    const hid_t ds = H5Dcreate2(file_, name.c_str(), type, space, lcpl, dcpl, H5P_DEFAULT);
    const bool ok = ds >= 0 && H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                        values.data()) >= 0;
    if (ds >= 0) H5Dclose(ds);
    H5Sclose(space);
    H5Pclose(dcpl);
    H5Pclose(lcpl);
    if (!ok) throw std::runtime_error("cannot write dataset " + name);
  }
  void Attribute(const std::string& object, const std::string& name, long long value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate_by_name(file_, object.c_str(), name.c_str(), H5T_STD_I64LE, space,
                                         H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const bool ok = attr >= 0 && H5Awrite(attr, H5T_NATIVE_LLONG, &value) >= 0;
    if (attr >= 0) H5Aclose(attr);
    H5Sclose(space);
    if (!ok) throw std::runtime_error("cannot write attribute " + name);
  }

 private:
  hid_t file_ = H5I_INVALID_HID;
};

// One robomimic demo as the fuzz target reads it: obs/robot0_eef_pos (frames x 3),
// obs/robot0_gripper_qpos (frames x 2) and actions (frames x 7).
void Demo(H5Writer& w, int i, int frames, hid_t type, H5Writer::Layout layout) {
  const std::string g = "data/demo_" + std::to_string(i);
  w.Write(g + "/obs/robot0_eef_pos", frames, 3, type, 1000.0 * i, layout);
  w.Write(g + "/obs/robot0_gripper_qpos", frames, 2, type, 1000.0 * i + 500, layout);
  w.Write(g + "/actions", frames, 7, H5T_IEEE_F64LE, 1000.0 * i + 100, layout);
}

void WriteHdf5Seeds(const fs::path& dir) {
  fs::create_directories(dir);
  using Layout = H5Writer::Layout;
  {
    H5Writer w((dir / "gen_two_demos").string(), false);
    Demo(w, 0, 4, H5T_IEEE_F64LE, Layout::kContiguous);
    Demo(w, 1, 3, H5T_IEEE_F64LE, Layout::kContiguous);
    w.Attribute("data", "total", 7);
  }
  {
    H5Writer w((dir / "gen_latest_format_f32").string(), true);
    Demo(w, 10, 3, H5T_IEEE_F32LE, Layout::kContiguous);
    Demo(w, 2, 3, H5T_IEEE_F32BE, Layout::kContiguous);
  }
  {
    H5Writer w((dir / "gen_chunked_deflate").string(), false);
    Demo(w, 0, 5, H5T_IEEE_F32LE, Layout::kDeflate);
  }
  {
    H5Writer w((dir / "gen_chunked").string(), true);
    Demo(w, 3, 4, H5T_IEEE_F64LE, Layout::kChunked);
  }
  {
    H5Writer w((dir / "gen_compact_1d").string(), true);
    const std::string g = "data/demo_0";
    w.Write(g + "/obs/robot0_eef_pos", 4, 0, H5T_IEEE_F64LE, 0.0, Layout::kCompact);
    w.Write(g + "/obs/robot0_gripper_qpos", 4, 2, H5T_IEEE_F64LE, 5.0, Layout::kCompact);
    w.Write(g + "/actions", 4, 3, H5T_IEEE_F64LE, 9.0, Layout::kCompact);
    w.Write(g + "/rewards", 4, 0, H5T_IEEE_F64LE, 0.0, Layout::kCompact);  // not read
  }
  {
    H5Writer w((dir / "gen_int_obs").string(), true);  // rejected: integer observations
    const std::string g = "data/demo_0";
    w.Write(g + "/obs/robot0_eef_pos", 3, 3, H5T_STD_I32LE, 0.0);
    w.Write(g + "/obs/robot0_gripper_qpos", 3, 2, H5T_IEEE_F64LE, 0.0);
    w.Write(g + "/actions", 3, 7, H5T_IEEE_F64LE, 0.0);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  try {
    const fs::path out(argv[1]);
    WriteZarrSeeds(out / "zarr");
    WriteHdf5Seeds(out / "hdf5");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
