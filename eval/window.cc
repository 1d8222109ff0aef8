#include "eval/window.h"

#include <charconv>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace pcid::eval {
namespace {

template <typename M>
std::string ToJson(const M& m) {
  std::string out;
  out.reserve(static_cast<std::size_t>(m.rows()) * 48);
  out.push_back('[');
  char buf[32];
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    if (i) out.push_back(',');
    out.push_back('[');
    for (Eigen::Index j = 0; j < 2; ++j) {
      if (j) out.push_back(',');
      const auto res = std::to_chars(buf, buf + sizeof buf, m(i, j));
      out.append(buf, res.ptr);
    }
    out.push_back(']');
  }
  out.push_back(']');
  return out;
}

template <typename M>
M FromJson(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_array() || j.size() != static_cast<std::size_t>(M::RowsAtCompileTime)) {
    throw std::invalid_argument("expected a JSON array of " + std::to_string(M::RowsAtCompileTime) +
                                " [x, y] pairs");
  }
  M m;
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_array() || j[i].size() != 2 || !j[i][0].is_number() || !j[i][1].is_number()) {
      throw std::invalid_argument("entry " + std::to_string(i) + " is not an [x, y] number pair");
    }
    m(static_cast<Eigen::Index>(i), 0) = j[i][0].get<double>();
    m(static_cast<Eigen::Index>(i), 1) = j[i][1].get<double>();
  }
  return m;
}

}  // namespace

std::string StatesJson(const States& z) { return ToJson(z); }
std::string CommandsJson(const Commands& a) { return ToJson(a); }
States ParseStatesJson(const std::string& json) { return FromJson<States>(json); }
Commands ParseCommandsJson(const std::string& json) { return FromJson<Commands>(json); }

}  // namespace pcid::eval
