#include "eval/data/hdf5.h"

#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "eval/data/sha256.h"

namespace pcid::eval {
namespace {

namespace fs = std::filesystem;

constexpr hsize_t kMaxColumns = 64;  // per dataset; the monitors' kMaxDim

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Owns one HDF5 identifier and closes it with the matching H5?close, on every path out.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(Handle&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), close_(other.close_) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  Closer close_;
};

// Switches off HDF5's printing of its error stack (pcid reports errors itself) while alive.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// The innermost message on HDF5's error stack (e.g. "truncated file: eof = ..."), as a suffix.
std::string Hdf5Reason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* err, void* out) -> herr_t {
        if (n == 0 && err->desc) *static_cast<std::string*>(out) = err->desc;
        return 0;
      },
      &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason.empty() ? "" : " (HDF5: " + reason + ")";
}

std::string KindName(H5I_type_t type) {
  switch (type) {
    case H5I_GROUP:
      return "group";
    case H5I_DATASET:
      return "dataset";
    case H5I_DATATYPE:
      return "named datatype";
    default:
      return "object of another kind";
  }
}

// "64-bit integer", "32-bit float", "string", ... for error messages.
std::string TypeName(H5T_class_t cls, std::size_t size) {
  const std::string bits = std::to_string(size * 8) + "-bit ";
  switch (cls) {
    case H5T_INTEGER:
      return bits + "integer";
    case H5T_FLOAT:
      return bits + "float";
    case H5T_STRING:
      return "string";
    case H5T_BITFIELD:
      return "bitfield";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_COMPOUND:
      return "compound";
    case H5T_REFERENCE:
      return "reference";
    case H5T_ENUM:
      return "enum";
    case H5T_VLEN:
      return "variable-length";
    case H5T_ARRAY:
      return "array";
    default:
      return "unknown-type";
  }
}

// The <i> of "demo_<i>": digits only, no leading zeros (so ids are unique), fitting 64 bits.
std::optional<std::int64_t> ParseDemoId(std::string_view name) {
  constexpr std::string_view kPrefix = "demo_";
  if (!name.starts_with(kPrefix)) return std::nullopt;
  const std::string_view digits = name.substr(kPrefix.size());
  if (digits.empty() || (digits.size() > 1 && digits.front() == '0')) return std::nullopt;
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return std::nullopt;
  }
  std::int64_t id = 0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), id);
  if (ec != std::errc() || ptr != digits.data() + digits.size()) return std::nullopt;
  return id;
}

std::string HashFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot open file");
  Sha256 hash;
  std::vector<char> buf(std::size_t{1} << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    hash.Update(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw DataError(path + ": read error");
  return hash.HexDigest();
}

struct DemoName {
  std::int64_t id = 0;
  std::string name;  // "demo_<id>"
};

struct Shape {
  int rank = 0;
  hsize_t frames = 0;
  hsize_t cols = 0;
};

// One dataset: its stored shape and its first rows (at most the frame budget) as doubles.
struct Block {
  Shape shape;
  Trajectory values;
};

// Reads one file. Every error goes through Fail, as "<file>: <path inside it>: <problem>".
class Hdf5Reader {
 public:
  Hdf5Reader(const std::string& file, const LoadOptions& options)
      : file_(file), options_(options) {}

  Dataset Load() {
    const Handle file = OpenFile();
    const Handle data = OpenMember(file.get(), "", "data", H5I_GROUP);
    std::vector<Episode> raw;
    std::int64_t budget = options_.max_frames;
    for (const DemoName& demo : ListDemos(data.get())) {
      if (budget <= 0) break;
      raw.push_back(ReadDemo(data.get(), demo, static_cast<hsize_t>(budget)));
      budget -= raw.back().frames();
    }
    Dataset out;
    FinishDataset(std::move(raw), options_, file_, out);
    return out;
  }

 private:
  [[noreturn]] void Fail(const std::string& where, const std::string& what) const {
    throw DataError(file_ + ": " + (where.empty() ? what : where + ": " + what));
  }

  Handle OpenFile() const {
    const htri_t is_hdf5 = H5Fis_hdf5(file_.c_str());
    if (is_hdf5 == 0) Fail("", "not an HDF5 file");
    if (is_hdf5 < 0) Fail("", "cannot open file");
    Handle file(H5Fopen(file_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!file.ok()) Fail("", "cannot open as HDF5" + Hdf5Reason());
    return file;
  }

  // Opens member `name` of `loc` (which is at `where` in the file); it must be of kind `want`.
  Handle OpenMember(hid_t loc, const std::string& where, const std::string& name,
                    H5I_type_t want) const {
    const std::string path = where.empty() ? name : where + "/" + name;
    if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0) {
      Fail(where, "no " + KindName(want) + " '" + name + "'");
    }
    Handle object(H5Oopen(loc, name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!object.ok()) Fail(path, "cannot open" + Hdf5Reason());
    const H5I_type_t type = H5Iget_type(object.get());
    if (type != want) Fail(path, KindName(want) + " expected, found a " + KindName(type));
    return object;
  }

  std::string MemberName(hid_t group, hsize_t index) const {
    const ssize_t size =
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, index, nullptr, 0, H5P_DEFAULT);
    if (size < 0) Fail("data", "cannot read the member names");
    std::string name(static_cast<std::size_t>(size) + 1, '\0');
    if (H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, index, name.data(), name.size(),
                           H5P_DEFAULT) < 0) {
      Fail("data", "cannot read the member names");
    }
    name.resize(static_cast<std::size_t>(size));
    return name;
  }

  // Every member of `data`, each checked to be a demo_<i> group, in numeric order of <i>.
  std::vector<DemoName> ListDemos(hid_t data) const {
    H5G_info_t info;
    if (H5Gget_info(data, &info) < 0) Fail("data", "cannot list the members");
    std::vector<DemoName> demos;
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      std::string name = MemberName(data, i);
      const std::optional<std::int64_t> id = ParseDemoId(name);
      if (!id) {
        Fail("data/" + name, "not a demo_<i> group (i a non-negative integer, no leading zeros)");
      }
      OpenMember(data, "data", name, H5I_GROUP);
      demos.push_back({*id, std::move(name)});
    }
    if (demos.empty()) Fail("data", "no demo_<i> groups");
    std::sort(demos.begin(), demos.end(),
              [](const DemoName& a, const DemoName& b) { return a.id < b.id; });
    return demos;
  }

  void CheckFloat(hid_t dataset, const std::string& where) const {
    const Handle type(H5Dget_type(dataset), H5Tclose);
    if (!type.ok()) Fail(where, "cannot read the datatype");
    const H5T_class_t cls = H5Tget_class(type.get());
    const std::size_t size = H5Tget_size(type.get());
    if (cls != H5T_FLOAT || (size != 4 && size != 8)) {
      Fail(where, "float32 or float64 values expected, found " + TypeName(cls, size) + " ones");
    }
  }

  // The stored shape: 1-D (one column) or 2-D with 1 to kMaxColumns columns; frames unlimited.
  Shape DatasetShape(hid_t dataset, const std::string& where) const {
    const Handle space(H5Dget_space(dataset), H5Sclose);
    const int rank = space.ok() ? H5Sget_simple_extent_ndims(space.get()) : -1;
    if (rank < 0) Fail(where, "cannot read the dataspace");
    if (rank != 1 && rank != 2) {
      Fail(where, "2-D float dataset expected, found a " + std::to_string(rank) + "-D one");
    }
    hsize_t dims[2] = {0, 1};
    if (H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0) {
      Fail(where, "cannot read the dataspace");
    }
    if (dims[1] < 1 || dims[1] > kMaxColumns) {
      Fail(where,
           std::to_string(dims[1]) + " columns (need 1 to " + std::to_string(kMaxColumns) + ")");
    }
    return {rank, dims[0], dims[1]};
  }

  // The first `rows` rows (rows <= shape.frames), converted to double by H5Dread.
  Trajectory ReadRows(hid_t dataset, const Shape& shape, hsize_t rows,
                      const std::string& where) const {
    RowMajor buffer(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(shape.cols));
    if (rows == 0) return buffer;
    const hsize_t start[2] = {0, 0};
    const hsize_t count[2] = {rows, shape.cols};
    const Handle file_space(H5Dget_space(dataset), H5Sclose);
    const Handle memory_space(H5Screate_simple(shape.rank, count, nullptr), H5Sclose);
    if (!file_space.ok() || !memory_space.ok() ||
        H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0) {
      Fail(where, "cannot select the rows to read");
    }
    if (H5Dread(dataset, H5T_NATIVE_DOUBLE, memory_space.get(), file_space.get(), H5P_DEFAULT,
                buffer.data()) < 0) {
      Fail(where, "cannot read the values" + Hdf5Reason());
    }
    return buffer;
  }

  Block ReadDataset(hid_t parent, const std::string& parent_where, const std::string& name,
                    hsize_t max_rows) const {
    const std::string where = parent_where + "/" + name;
    const Handle dataset = OpenMember(parent, parent_where, name, H5I_DATASET);
    CheckFloat(dataset.get(), where);
    const Shape shape = DatasetShape(dataset.get(), where);
    return {shape, ReadRows(dataset.get(), shape, std::min(shape.frames, max_rows), where)};
  }

  // Names dataset `i` of a demo: the state keys in order, then the action dataset.
  std::string DatasetName(std::size_t i) const {
    const std::vector<std::string>& keys = options_.hdf5_state_keys;
    return i < keys.size() ? "obs/" + keys[i] : options_.hdf5_action_key;
  }

  // Every dataset of a demo has the action's frame count and the first demo's column count.
  void CheckShapes(const std::string& demo, const std::vector<Block>& blocks) {
    const hsize_t frames = blocks.back().shape.frames;
    for (std::size_t i = 0; i + 1 < blocks.size(); ++i) {
      if (blocks[i].shape.frames != frames) {
        Fail(demo, DatasetName(i) + " has " + std::to_string(blocks[i].shape.frames) + " frames, " +
                       DatasetName(blocks.size() - 1) + " has " + std::to_string(frames));
      }
    }
    if (first_demo_.empty()) {
      first_demo_ = demo;
      for (const Block& b : blocks) first_columns_.push_back(b.shape.cols);
      return;
    }
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      if (blocks[i].shape.cols != first_columns_[i]) {
        Fail(demo + "/" + DatasetName(i), std::to_string(blocks[i].shape.cols) + " columns where " +
                                              first_demo_ + " has " +
                                              std::to_string(first_columns_[i]));
      }
    }
  }

  Trajectory SelectActionColumns(const Trajectory& all, const std::string& where) const {
    const std::vector<int>& selected = options_.hdf5_action_columns;
    if (selected.empty()) return all;
    Trajectory out(all.rows(), static_cast<Eigen::Index>(selected.size()));
    for (std::size_t k = 0; k < selected.size(); ++k) {
      if (selected[k] < 0 || selected[k] >= all.cols()) {
        Fail(where, "action column " + std::to_string(selected[k]) + " out of range (" +
                        std::to_string(all.cols()) + " columns)");
      }
      out.col(static_cast<Eigen::Index>(k)) = all.col(selected[k]);
    }
    return out;
  }

  // The episode: the state blocks side by side, then the selected action columns.
  Episode Assemble(const DemoName& demo, const std::string& where,
                   const std::vector<Block>& blocks) const {
    Episode e;
    e.id = demo.id;
    const Eigen::Index rows = blocks.back().values.rows();
    Eigen::Index state_cols = 0;
    for (std::size_t i = 0; i + 1 < blocks.size(); ++i) state_cols += blocks[i].values.cols();
    e.z.resize(rows, state_cols);
    Eigen::Index offset = 0;
    for (std::size_t i = 0; i + 1 < blocks.size(); ++i) {
      e.z.middleCols(offset, blocks[i].values.cols()) = blocks[i].values;
      offset += blocks[i].values.cols();
    }
    e.a = SelectActionColumns(blocks.back().values, where + "/" + options_.hdf5_action_key);
    return e;
  }

  Episode ReadDemo(hid_t data, const DemoName& demo, hsize_t budget) {
    const std::string where = "data/" + demo.name;
    const Handle group = OpenMember(data, "data", demo.name, H5I_GROUP);
    const Handle obs = OpenMember(group.get(), where, "obs", H5I_GROUP);
    std::vector<Block> blocks;
    for (const std::string& key : options_.hdf5_state_keys) {
      blocks.push_back(ReadDataset(obs.get(), where + "/obs", key, budget));
    }
    blocks.push_back(ReadDataset(group.get(), where, options_.hdf5_action_key, budget));
    CheckShapes(where, blocks);
    return Assemble(demo, where, blocks);
  }

  const std::string& file_;
  const LoadOptions& options_;
  std::string first_demo_;  // the first demo read, whose column counts the others must match
  std::vector<hsize_t> first_columns_;
};

}  // namespace

Dataset LoadHdf5(const std::string& path, const LoadOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw DataError(path + ": " + error);
  if (!fs::is_regular_file(path)) throw DataError(path + ": no such file");
  Dataset out;
  {
    const QuietErrors quiet;
    out = Hdf5Reader(path, options).Load();
  }
  out.source = fs::absolute(path).lexically_normal().string();
  out.sha256 = HashFile(path);
  return out;
}

}  // namespace pcid::eval
