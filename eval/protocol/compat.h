// The paper-compatibility switches: where the paper's text admits two readings (or its code and
// its text differ), each switch names the two, the first being the text's and pcid's default.
// Ceres' idiom for option enums: XToString gives a value's name as config files and run_params
// spell it; StringToX reads a name (case-insensitively) and returns false for any other text.
#pragma once

#include <string>

namespace pcid::eval {

// Forward differences behind the reference scales c^z_p, c^a_p (eqs. 6-7): "per_episode",
// within each train episode (the text: all valid indices of every episode), or "concatenated",
// over the train frames joined across episodes in id order, so that every boundary contributes a
// jump.
enum class ScaleDifferences { kPerEpisode, kConcatenated };
// Training pairs of the predictors: "within_episodes" (an episode uniformly, then an index; the
// text) or "concatenated" (an index uniformly over the train frames joined in id order, so pairs
// that straddle two episodes enter).
enum class TrainingTransitions { kWithinEpisodes, kConcatenated };
// Which goals are commands: "transitions", the T_e goals of an episode's transitions, as eq. 7
// indexes V^a_p (0 <= i <= T_e - 1 - p) and as the command standardization's training transitions
// hold them; or "all_frames", every frame's goal, the final frame's included.
enum class CommandFrames { kTransitions, kAllFrames };
// How round(1 + rho) rounds halves in the delay l = max(1, round(1 + rho)) (eq. 28): "half_away"
// from zero (C's round) or "half_even" (Python's and NumPy's round). They differ at rho = 1.5,
// 3.5, ...
enum class DelayRounding { kHalfAway, kHalfEven };
// Rerun protocol, delay family: "operator_seed", the same operator seed at every rho (the text;
// the start j is drawn on a range that depends on rho, so j can differ across rho), or
// "common_start", one j for every rho, drawn on the range every rho of the grid admits.
enum class RerunDelayStart { kOperatorSeed, kCommonStart };

const char* ScaleDifferencesToString(ScaleDifferences value);
bool StringToScaleDifferences(std::string text, ScaleDifferences* value);
const char* TrainingTransitionsToString(TrainingTransitions value);
bool StringToTrainingTransitions(std::string text, TrainingTransitions* value);
const char* CommandFramesToString(CommandFrames value);
bool StringToCommandFrames(std::string text, CommandFrames* value);
const char* DelayRoundingToString(DelayRounding value);
bool StringToDelayRounding(std::string text, DelayRounding* value);
const char* RerunDelayStartToString(RerunDelayStart value);
bool StringToRerunDelayStart(std::string text, RerunDelayStart* value);

}  // namespace pcid::eval
