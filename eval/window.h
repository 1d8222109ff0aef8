// A proposal window: K + 1 = 33 standardized pusher positions and K = 32 standardized position
// goals (paper eq. 1, with K = 32 as in the PushT study). Fixed-size Eigen storage: no allocation.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace pcid::eval {

inline constexpr int kHorizon = 32;  // K, transitions per window
using States = Eigen::Matrix<double, kHorizon + 1, 2>;
using Commands = Eigen::Matrix<double, kHorizon, 2>;

struct Window {
  States z;                   // z~_0 .. z~_K
  Commands a;                 // a~_0 .. a~_{K-1}
  std::int64_t episode = -1;  // source episode id
  std::int64_t start = -1;    // frame index of z~_0 in that episode
};

// The standardized proposal as JSON arrays [[x, y], ...], every double printed in its shortest
// form that parses back to the same bits.
std::string StatesJson(const States& z);
std::string CommandsJson(const Commands& a);
// Parses JSON produced above (or any JSON array of [x, y] pairs) into the fixed-size matrices;
// throws std::invalid_argument on a wrong length or a non-numeric entry.
States ParseStatesJson(const std::string& json);
Commands ParseCommandsJson(const std::string& json);

}  // namespace pcid::eval
