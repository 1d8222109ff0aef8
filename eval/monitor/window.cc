#include "eval/monitor/window.h"

#include <charconv>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace pcid::eval {

bool ProposalShape::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (state_dim < 1 || state_dim > kMaxDim) {
    return fail("state dimension must lie in [1, " + std::to_string(kMaxDim) + "]");
  }
  if (command_dim < 1 || command_dim > kMaxDim) {
    return fail("command dimension must lie in [1, " + std::to_string(kMaxDim) + "]");
  }
  if (horizon < 14 || horizon > 4096) {
    return fail("horizon K must lie in [14, 4096] (the compress operator needs K >= 14)");
  }
  if (history < 1 || history > 64) return fail("history H must lie in [1, 64]");
  return true;
}

std::string MatrixJson(const Eigen::MatrixXd& m) {
  std::string out;
  out.reserve(static_cast<std::size_t>(m.size()) * 24 + 8);
  out.push_back('[');
  char buf[32];
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    if (i) out.push_back(',');
    out.push_back('[');
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      if (j) out.push_back(',');
      const auto res = std::to_chars(buf, buf + sizeof buf, m(i, j));
      out.append(buf, res.ptr);
    }
    out.push_back(']');
  }
  out.push_back(']');
  return out;
}

Eigen::MatrixXd ParseMatrixJson(const std::string& text, Eigen::Index rows, Eigen::Index cols) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_array() || j.size() != static_cast<std::size_t>(rows)) {
    throw std::invalid_argument("expected a JSON array of " + std::to_string(rows) + " rows");
  }
  Eigen::MatrixXd m(rows, cols);
  for (std::size_t i = 0; i < j.size(); ++i) {
    const nlohmann::json& row = j[i];
    if (!row.is_array() || row.size() != static_cast<std::size_t>(cols)) {
      throw std::invalid_argument("row " + std::to_string(i) + " is not an array of " +
                                  std::to_string(cols) + " numbers");
    }
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (!row[k].is_number()) {
        throw std::invalid_argument("row " + std::to_string(i) + " has a non-numeric entry");
      }
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = row[k].get<double>();
    }
  }
  return m;
}

}  // namespace pcid::eval
