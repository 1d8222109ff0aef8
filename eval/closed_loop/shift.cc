#include "eval/closed_loop/shift.h"

#include <algorithm>
#include <cctype>
#include <utility>

namespace pcid::eval {
namespace {

constexpr std::pair<ShiftKind, const char*> kShiftNames[] = {
    {ShiftKind::kNone, "none"},
    {ShiftKind::kBlockScale, "block_scale"},
    {ShiftKind::kMass, "mass"},
    {ShiftKind::kGainFault, "gain_fault"},
    {ShiftKind::kCommandDelay, "command_delay"},
    {ShiftKind::kObservationNoise, "observation_noise"},
};

}  // namespace

const char* ShiftKindToString(ShiftKind kind) {
  for (const auto& [k, name] : kShiftNames) {
    if (k == kind) return name;
  }
  return "unknown";
}

bool StringToShiftKind(std::string text, ShiftKind* kind) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const auto& [k, name] : kShiftNames) {
    if (text == name) {
      *kind = k;
      return true;
    }
  }
  return false;
}

bool ClosedLoopOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (max_steps < 1) return fail("closed_loop.max_steps must be >= 1");
  if (n_exec < 1) return fail("closed_loop.n_exec must be >= 1");
  if (!(tolerance > 0)) return fail("closed_loop.tolerance must be > 0");
  return true;
}

}  // namespace pcid::eval
