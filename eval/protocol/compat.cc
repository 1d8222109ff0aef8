#include "eval/protocol/compat.h"

#include <array>
#include <cctype>

namespace pcid::eval {
namespace {

// Every switch has two values, named in enumerator order.
using Names = std::array<const char*, 2>;
constexpr Names kScaleDifferences = {"per_episode", "concatenated"};
constexpr Names kTrainingTransitions = {"within_episodes", "concatenated"};
constexpr Names kCommandFrames = {"transitions", "all_frames"};
constexpr Names kDelayRounding = {"half_away", "half_even"};
constexpr Names kRerunDelayStart = {"operator_seed", "common_start"};

template <typename E>
const char* Name(E value, const Names& names) {
  return names[static_cast<std::size_t>(value)];
}

template <typename E>
bool Parse(std::string text, E* value, const Names& names) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (text == names[i]) {
      *value = static_cast<E>(i);
      return true;
    }
  }
  return false;
}

}  // namespace

const char* ScaleDifferencesToString(ScaleDifferences v) { return Name(v, kScaleDifferences); }
bool StringToScaleDifferences(std::string text, ScaleDifferences* v) {
  return Parse(std::move(text), v, kScaleDifferences);
}
const char* TrainingTransitionsToString(TrainingTransitions v) {
  return Name(v, kTrainingTransitions);
}
bool StringToTrainingTransitions(std::string text, TrainingTransitions* v) {
  return Parse(std::move(text), v, kTrainingTransitions);
}
const char* CommandFramesToString(CommandFrames v) { return Name(v, kCommandFrames); }
bool StringToCommandFrames(std::string text, CommandFrames* v) {
  return Parse(std::move(text), v, kCommandFrames);
}
const char* DelayRoundingToString(DelayRounding v) { return Name(v, kDelayRounding); }
bool StringToDelayRounding(std::string text, DelayRounding* v) {
  return Parse(std::move(text), v, kDelayRounding);
}
const char* RerunDelayStartToString(RerunDelayStart v) { return Name(v, kRerunDelayStart); }
bool StringToRerunDelayStart(std::string text, RerunDelayStart* v) {
  return Parse(std::move(text), v, kRerunDelayStart);
}

}  // namespace pcid::eval
