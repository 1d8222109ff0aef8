#include "eval/config/config.h"

#include <ceres/types.h>
#include <toml++/toml.h>

#include <cctype>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "eval/config/default_config.h"

namespace pcid::eval {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& key, const std::string& what) {
  throw ConfigError(where + ": " + key + ": " + what);
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---- typed TOML values ----------------------------------------------------------------------

template <typename T>
void Read(const toml::node& node, T& out, const std::string& where, const std::string& key) {
  if constexpr (std::is_same_v<T, std::string>) {
    auto v = node.value<std::string>();
    if (!v) Fail(where, key, "expected a string");
    out = *v;
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!node.is_boolean()) Fail(where, key, "expected true or false");
    out = *node.value<bool>();
  } else if constexpr (std::is_same_v<T, double>) {
    auto v = node.value<double>();  // integers are accepted and widened
    if (!v) Fail(where, key, "expected a number");
    out = *v;
  } else if constexpr (std::is_integral_v<T>) {
    if (!node.is_integer()) Fail(where, key, "expected an integer");
    const std::int64_t v = *node.value<std::int64_t>();
    if (std::is_unsigned_v<T> && v < 0) Fail(where, key, "must be >= 0");
    if (!std::is_same_v<T, std::int64_t> && !std::is_same_v<T, std::uint64_t> &&
        (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())) {
      Fail(where, key, "out of range");
    }
    out = static_cast<T>(v);
  } else {  // std::vector<E>
    using E = typename T::value_type;
    const toml::array* arr = node.as_array();
    if (!arr) Fail(where, key, "expected an array");
    T values;
    for (const toml::node& item : *arr) {
      E e{};
      Read(item, e, where, key + " (element)");
      values.push_back(std::move(e));
    }
    out = std::move(values);
  }
}

template <typename T>
void Write(const T& value, const std::string& name, toml::table& t) {
  if constexpr (std::is_same_v<T, std::uint64_t>) {
    t.insert_or_assign(name, static_cast<std::int64_t>(value));  // seeds are <= 2^63 - 1
  } else if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    t.insert_or_assign(name, static_cast<std::int64_t>(value));
  } else if constexpr (std::is_same_v<T, std::vector<std::vector<int>>>) {
    toml::array outer;  // e.g. consistency.splits = [[8, 8], [16, 16]]
    for (const std::vector<int>& row : value) {
      toml::array inner;
      for (int x : row) inner.push_back(static_cast<std::int64_t>(x));
      outer.push_back(std::move(inner));
    }
    t.insert_or_assign(name, std::move(outer));
  } else if constexpr (std::is_same_v<T, std::vector<int>> ||
                       std::is_same_v<T, std::vector<double>> ||
                       std::is_same_v<T, std::vector<std::string>>) {
    toml::array a;
    for (const auto& x : value) {
      if constexpr (std::is_same_v<T, std::vector<int>>) {
        a.push_back(static_cast<std::int64_t>(x));
      } else {
        a.push_back(x);
      }
    }
    t.insert_or_assign(name, std::move(a));
  } else {
    t.insert_or_assign(name, value);
  }
}

// An option enum (Ceres' or pcid's) as its lower-case name, through its own string conversions.
template <typename E>
struct OptionEnum {
  bool (*from)(std::string, E*);
  const char* (*to)(E);
  const char* choices;
};

template <typename E>
void ReadEnum(const OptionEnum<E>& conv, const toml::node& node, E& out, const std::string& where,
              const std::string& key) {
  std::string text;
  Read(node, text, where, key);
  if (!conv.from(text, &out)) Fail(where, key, "must be one of " + std::string(conv.choices));
}

// ---- the key table --------------------------------------------------------------------------

struct Key {
  std::string section;  // "" for top-level keys
  std::string name;
  std::function<void(const toml::node&, Config&, const std::string& where)> read;
  std::function<void(const Config&, toml::table&)> write;
  std::string path() const { return section.empty() ? name : section + "." + name; }
};

// `field` is a generic lambda returning a reference to the field of a (const) Config.
template <typename F>
Key Field(const std::string& section, const std::string& name, F field) {
  Key k{section, name, {}, {}};
  const std::string path = k.path();
  k.read = [field, path](const toml::node& n, Config& c, const std::string& where) {
    Read(n, field(c), where, path);
  };
  k.write = [field, name](const Config& c, toml::table& t) { Write(field(c), name, t); };
  return k;
}

template <typename E, typename F>
Key EnumField(const std::string& section, const std::string& name, const OptionEnum<E>& conv,
              F field) {
  Key k{section, name, {}, {}};
  const std::string path = k.path();
  k.read = [conv, field, path](const toml::node& n, Config& c, const std::string& where) {
    ReadEnum(conv, n, field(c), where, path);
  };
  k.write = [conv, field, name](const Config& c, toml::table& t) {
    t.insert_or_assign(name, Lower(conv.to(field(c))));
  };
  return k;
}

const OptionEnum<ceres::MinimizerType> kMinimizer{
    ceres::StringToMinimizerType, ceres::MinimizerTypeToString, "trust_region, line_search"};
const OptionEnum<ceres::TrustRegionStrategyType> kTrustRegion{
    ceres::StringToTrustRegionStrategyType, ceres::TrustRegionStrategyTypeToString,
    "levenberg_marquardt, dogleg"};
const OptionEnum<ceres::LineSearchDirectionType> kLineSearch{
    ceres::StringToLineSearchDirectionType, ceres::LineSearchDirectionTypeToString,
    "lbfgs, bfgs, nonlinear_conjugate_gradient, steepest_descent"};
const OptionEnum<ceres::LinearSolverType> kLinearSolver{ceres::StringToLinearSolverType,
                                                        ceres::LinearSolverTypeToString,
                                                        "dense_normal_cholesky, dense_qr, cgnr"};

// `minimizer` takes Ceres' minimizer types, and also the names of pcid's two usual choices,
// "levenberg_marquardt" (the trust region with LM) and "lbfgs" (line search with L-BFGS).
template <typename F>
Key MinimizerField(const std::string& section, F fit) {
  Key k = EnumField(
      section, "minimizer", kMinimizer, [fit](auto& c) -> auto& { return fit(c).minimizer_type; });
  const std::string path = k.path();
  k.read = [fit, path](const toml::node& n, Config& c, const std::string& where) {
    predictors::FitOptions& f = fit(c);
    const std::optional<std::string> v = n.value<std::string>();
    if (v && Lower(*v) == "levenberg_marquardt") {
      f.minimizer_type = ceres::TRUST_REGION;
      f.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    } else if (v && Lower(*v) == "lbfgs") {
      f.minimizer_type = ceres::LINE_SEARCH;
      f.line_search_direction_type = ceres::LBFGS;
    } else {
      ReadEnum(kMinimizer, n, f.minimizer_type, where, path);
    }
  };
  return k;
}

template <typename F>
void AddPredictor(std::vector<Key>& keys, const std::string& s, F get) {
  auto fit = [get](auto& c) -> auto& { return get(c).fit; };
  keys.push_back(Field(
      s, "samples", [get](auto& c) -> auto& { return get(c).samples; }));
  keys.push_back(Field(
      s, "hidden", [get](auto& c) -> auto& { return get(c).hidden; }));
  keys.push_back(Field(
      s, "activation", [get](auto& c) -> auto& { return get(c).activation; }));
  keys.push_back(Field(
      s, "linear_skip", [get](auto& c) -> auto& { return get(c).linear_skip; }));
  keys.push_back(MinimizerField(s, fit));  // before the strategy keys, which refine it
  keys.push_back(EnumField(
      s, "trust_region_strategy",
      kTrustRegion, [fit](auto& c) -> auto& { return fit(c).trust_region_strategy_type; }));
  keys.push_back(EnumField(
      s, "line_search_direction",
      kLineSearch, [fit](auto& c) -> auto& { return fit(c).line_search_direction_type; }));
  keys.push_back(EnumField(
      s, "linear_solver",
      kLinearSolver, [fit](auto& c) -> auto& { return fit(c).linear_solver_type; }));
#define PCID_FIT_KEY(name) \
  keys.push_back(Field(    \
      s, #name, [fit](auto& c) -> auto& { return fit(c).name; }))
  PCID_FIT_KEY(trust_region_solver);
  PCID_FIT_KEY(max_iterations);
  PCID_FIT_KEY(batch_size);
  PCID_FIT_KEY(function_tolerance);
  PCID_FIT_KEY(gradient_tolerance);
  PCID_FIT_KEY(parameter_tolerance);
  PCID_FIT_KEY(l2);
  PCID_FIT_KEY(linear_init);
  PCID_FIT_KEY(ridge);
  PCID_FIT_KEY(output_init_scale);
  PCID_FIT_KEY(lbfgs_rank);
  PCID_FIT_KEY(single_precision);
#undef PCID_FIT_KEY
}

#define PCID_KEY(section, name, expr) \
  keys.push_back(Field(               \
      section, name, [](auto& c) -> auto& { return c.expr; }))

void AddTopKeys(std::vector<Key>& keys) {
  PCID_KEY("", "seed", seed);
  PCID_KEY("", "db", db);
  PCID_KEY("", "num_threads", num_threads);
  PCID_KEY("", "model_out", model_out);
  PCID_KEY("", "label", label);
}

void AddDataKeys(std::vector<Key>& keys) {
  PCID_KEY("data", "path", data);
  PCID_KEY("data", "max_frames", load.max_frames);
  PCID_KEY("data", "zarr_state_array", load.zarr_state_array);
  PCID_KEY("data", "zarr_action_array", load.zarr_action_array);
  PCID_KEY("data", "zarr_episode_ends", load.zarr_episode_ends);
  PCID_KEY("data", "zarr_state_columns", load.zarr_state_columns);
  PCID_KEY("data", "zarr_action_columns", load.zarr_action_columns);
  PCID_KEY("data", "csv_episode_column", load.csv_episode_column);
  PCID_KEY("data", "csv_frame_column", load.csv_frame_column);
  PCID_KEY("data", "csv_state_columns", load.csv_state_columns);
  PCID_KEY("data", "csv_action_columns", load.csv_action_columns);
  PCID_KEY("data", "hdf5_state_keys", load.hdf5_state_keys);
  PCID_KEY("data", "hdf5_action_key", load.hdf5_action_key);
  PCID_KEY("data", "hdf5_action_columns", load.hdf5_action_columns);
  PCID_KEY("data", "lerobot_state_features", load.lerobot_state_features);
  PCID_KEY("data", "lerobot_state_columns", load.lerobot_state_columns);
  PCID_KEY("data", "lerobot_action_feature", load.lerobot_action_feature);
  PCID_KEY("data", "lerobot_action_columns", load.lerobot_action_columns);
  PCID_KEY("data", "angle_columns", load.angle_columns);
  PCID_KEY("data", "repeat", load.repeat);
  PCID_KEY("data", "repeat_noise", load.repeat_noise);
}

void AddSimulatorKeys(std::vector<Key>& keys) {
  PCID_KEY("simulator", "seed", simulator_seed);
  PCID_KEY("simulator", "episodes", simulator.episodes);
  PCID_KEY("simulator", "min_frames", simulator.min_frames);
  PCID_KEY("simulator", "max_frames", simulator.max_frames);
  PCID_KEY("simulator", "dims", simulator.dims);
  PCID_KEY("simulator", "kp", simulator.kp);
  PCID_KEY("simulator", "kv", simulator.kv);
  PCID_KEY("simulator", "kp_per_coordinate", simulator.kp_per_coordinate);
  PCID_KEY("simulator", "kv_per_coordinate", simulator.kv_per_coordinate);
  PCID_KEY("simulator", "control_hz", simulator.control_hz);
  PCID_KEY("simulator", "substeps", simulator.substeps);
  PCID_KEY("simulator", "workspace", simulator.workspace);
  PCID_KEY("simulator", "margin", simulator.margin);
  PCID_KEY("simulator", "waypoint_sigma", simulator.waypoint_sigma);
  PCID_KEY("simulator", "min_segment", simulator.min_segment);
  PCID_KEY("simulator", "max_segment", simulator.max_segment);
}

void AddSplitKeys(std::vector<Key>& keys) {
  PCID_KEY("split", "order", split.order);
  PCID_KEY("split", "train", split.train);
  PCID_KEY("split", "calibration", split.calibration);
}

void AddScoresKeys(std::vector<Key>& keys) {
  PCID_KEY("scores", "epsilon", scores.epsilon);
  PCID_KEY("scores", "margin", scores.margin);
  PCID_KEY("scores", "quantile", scores.quantile);
  PCID_KEY("scores", "pair_eta", scores.pair_eta);
}

void AddProtocolKeys(std::vector<Key>& keys) {
  PCID_KEY("protocol", "name", protocol.name);
  PCID_KEY("protocol", "horizon", protocol.horizon);
  PCID_KEY("protocol", "calibration_windows", protocol.calibration_windows);
  PCID_KEY("protocol", "nominal_windows", protocol.nominal_windows);
  PCID_KEY("protocol", "windows_per_cell", protocol.windows_per_cell);
  PCID_KEY("protocol", "rho", protocol.rho);
  PCID_KEY("protocol", "families", protocol.families);
}

void AddPredictorKeys(std::vector<Key>& keys) {
  PCID_KEY("ensemble", "members", ensemble_members);
  AddPredictor(
      keys, "ensemble", [](auto& c) -> auto& { return c.ensemble; });
  PCID_KEY("history", "length", history_length);
  AddPredictor(
      keys, "history", [](auto& c) -> auto& { return c.history; });
  AddPredictor(
      keys, "direct", [](auto& c) -> auto& { return c.direct; });
  AddPredictor(
      keys, "variable_horizon", [](auto& c) -> auto& { return c.variable_horizon; });
}

void AddConsistencyKeys(std::vector<Key>& keys) {
  PCID_KEY("consistency", "enabled", consistency.enabled);
  PCID_KEY("consistency", "splits", consistency.splits);
  PCID_KEY("consistency", "margin", consistency.margin);
  PCID_KEY("consistency", "quantile", consistency.quantile);
}

void AddLimitKeys(std::vector<Key>& keys) {
  PCID_KEY("limits", "state_lower", limits.state_lower);
  PCID_KEY("limits", "state_upper", limits.state_upper);
  PCID_KEY("limits", "command_lower", limits.command_lower);
  PCID_KEY("limits", "command_upper", limits.command_upper);
  PCID_KEY("limits", "max_step", limits.max_step);
}

void AddPlantKeys(std::vector<Key>& keys) {
  PCID_KEY("plant", "mode", plant.mode);
  PCID_KEY("plant", "per_coordinate", plant.fit.per_coordinate);
  PCID_KEY("plant", "control_hz", plant.fit.plant.control_hz);
  PCID_KEY("plant", "substeps", plant.fit.plant.substeps);
  PCID_KEY("plant", "kp_init", plant.fit.kp_init);
  PCID_KEY("plant", "kv_init", plant.fit.kv_init);
  PCID_KEY("plant", "max_iterations", plant.fit.solver.max_iterations);
}

void AddPhysicsKeys(std::vector<Key>& keys) {
  PCID_KEY("physics", "mode", physics.mode);
  PCID_KEY("physics", "initial_state", physics.initial_state);
}

void AddChannelKeys(std::vector<Key>& keys) {
  PCID_KEY("channels", "lambda", channels.lambda);
  PCID_KEY("channels", "spread_margin", channels.spread_margin);
  PCID_KEY("channels", "spread_quantile", channels.spread_quantile);
  PCID_KEY("channels", "spread_calibration_windows", channels.spread_calibration_windows);
}

void AddTriggerKeys(std::vector<Key>& keys) {
  PCID_KEY("trigger", "score", trigger.score);
  PCID_KEY("trigger", "level", trigger.level);
}

void AddRolloutKeys(std::vector<Key>& keys) { PCID_KEY("rollout", "windows", rollout_windows); }

const OptionEnum<ScaleDifferences> kScaleDifferences{
    StringToScaleDifferences, ScaleDifferencesToString, "per_episode, concatenated"};
const OptionEnum<TrainingTransitions> kTrainingTransitions{
    StringToTrainingTransitions, TrainingTransitionsToString, "within_episodes, concatenated"};
const OptionEnum<CommandFrames> kCommandFrames{StringToCommandFrames, CommandFramesToString,
                                               "transitions, all_frames"};
const OptionEnum<DelayRounding> kDelayRounding{StringToDelayRounding, DelayRoundingToString,
                                               "half_away, half_even"};
const OptionEnum<RerunDelayStart> kRerunDelayStart{StringToRerunDelayStart, RerunDelayStartToString,
                                                   "operator_seed, common_start"};

void AddCompatKeys(std::vector<Key>& keys) {
  keys.push_back(EnumField(
      "compat", "scale_differences", kScaleDifferences,
      [](auto& c) -> auto& { return c.compat.scale_differences; }));
  keys.push_back(EnumField(
      "compat", "training_transitions", kTrainingTransitions,
      [](auto& c) -> auto& { return c.compat.training_transitions; }));
  keys.push_back(EnumField(
      "compat", "command_frames", kCommandFrames,
      [](auto& c) -> auto& { return c.compat.command_frames; }));
  keys.push_back(EnumField(
      "compat", "delay_rounding", kDelayRounding,
      [](auto& c) -> auto& { return c.compat.delay_rounding; }));
  keys.push_back(EnumField(
      "compat", "rerun_delay_start", kRerunDelayStart,
      [](auto& c) -> auto& { return c.compat.rerun_delay_start; }));
}

void AddIntervalKeys(std::vector<Key>& keys) {
  PCID_KEY("intervals", "replicates", intervals.replicates);
  PCID_KEY("intervals", "level", intervals.level);
}

const OptionEnum<ClosedLoopPolicyKind> kClosedLoopPolicy{
    StringToClosedLoopPolicyKind, ClosedLoopPolicyKindToString, "nearest_chunk, flow_matching"};
const OptionEnum<predictors::FlowFitMethod> kFlowFitMethod{
    predictors::StringToFlowFitMethod, predictors::FlowFitMethodToString, "adam, ceres"};

const OptionEnum<FlowPolicyMode> kFlowPolicyMode{StringToFlowPolicyMode, FlowPolicyModeToString,
                                                 "action, joint"};

void AddClosedLoopKeys(std::vector<Key>& keys) {
  PCID_KEY("closed_loop", "episodes", closed_loop.episodes);
  PCID_KEY("closed_loop", "calibration_episodes", closed_loop.calibration_episodes);
  PCID_KEY("closed_loop", "shifts", closed_loop.shifts);
  PCID_KEY("closed_loop", "levels", closed_loop.levels);
  PCID_KEY("closed_loop", "onset_step", closed_loop.onset_step);
  PCID_KEY("closed_loop", "max_steps", closed_loop.episode.max_steps);
  PCID_KEY("closed_loop", "n_exec", closed_loop.episode.n_exec);
  PCID_KEY("closed_loop", "tolerance", closed_loop.episode.tolerance);
  PCID_KEY("closed_loop", "last_proposals", closed_loop.episode.last_proposals);
  PCID_KEY("closed_loop", "executed_transitions", closed_loop.episode.executed_transitions);
  PCID_KEY("closed_loop", "detector_frames", closed_loop.detectors.frames);
  PCID_KEY("closed_loop", "detector_iterations", closed_loop.detectors.max_iterations);
  PCID_KEY("closed_loop", "detector_draws", closed_loop.detectors.draws);
  PCID_KEY("closed_loop", "threshold_level", closed_loop.threshold_level);
  PCID_KEY("closed_loop", "mirror", closed_loop.mirror);
  keys.push_back(EnumField(
      "closed_loop", "policy", kClosedLoopPolicy,
      [](auto& c) -> auto& { return c.closed_loop.policy; }));
}

void AddFlowPolicyKeys(std::vector<Key>& keys) {
  keys.push_back(EnumField(
      "flow_policy", "mode", kFlowPolicyMode,
      [](auto& c) -> auto& { return c.closed_loop.flow.mode; }));
  PCID_KEY("flow_policy", "hidden", closed_loop.flow.hidden);
  PCID_KEY("flow_policy", "activation", closed_loop.flow.activation);
  PCID_KEY("flow_policy", "frames", closed_loop.flow.frames);
  PCID_KEY("flow_policy", "mirror", closed_loop.flow.mirror);
  PCID_KEY("flow_policy", "coefficients", closed_loop.flow.coefficients);
  PCID_KEY("flow_policy", "draws", closed_loop.flow.fit.draws);
  keys.push_back(EnumField(
      "flow_policy", "minimizer", kFlowFitMethod,
      [](auto& c) -> auto& { return c.closed_loop.flow.fit.method; }));
  PCID_KEY("flow_policy", "epochs", closed_loop.flow.fit.adam.epochs);
  PCID_KEY("flow_policy", "learning_rate", closed_loop.flow.fit.adam.learning_rate);
  PCID_KEY("flow_policy", "batch_size", closed_loop.flow.fit.adam.batch_size);
  PCID_KEY("flow_policy", "ema", closed_loop.flow.fit.adam.ema);
  PCID_KEY("flow_policy", "weight_decay", closed_loop.flow.fit.adam.weight_decay);
  PCID_KEY("flow_policy", "max_iterations", closed_loop.flow.fit.fit.max_iterations);
  PCID_KEY("flow_policy", "steps", closed_loop.flow.steps);
  PCID_KEY("flow_policy", "samples", closed_loop.flow.samples);
  PCID_KEY("flow_policy", "noise_scale", closed_loop.flow.noise_scale);
}

std::vector<Key> BuildKeys() {
  std::vector<Key> keys;
  AddTopKeys(keys);
  AddDataKeys(keys);
  AddSimulatorKeys(keys);
  AddSplitKeys(keys);
  AddScoresKeys(keys);
  AddProtocolKeys(keys);
  AddPredictorKeys(keys);
  AddConsistencyKeys(keys);
  AddPlantKeys(keys);
  AddPhysicsKeys(keys);
  AddLimitKeys(keys);
  AddChannelKeys(keys);
  AddTriggerKeys(keys);
  AddRolloutKeys(keys);
  AddIntervalKeys(keys);
  AddCompatKeys(keys);
  AddClosedLoopKeys(keys);
  AddFlowPolicyKeys(keys);
  return keys;
}

#undef PCID_KEY

const std::vector<Key>& Keys() {
  static const std::vector<Key> k = BuildKeys();
  return k;
}

// Every key of one TOML table must be in the key table.
void RejectUnknown(const toml::table& table, const std::string& section,
                   const std::set<std::string>& known, const std::string& where) {
  for (const auto& [k, node] : table) {
    const std::string name(k.str());
    if (section.empty() && node.is_table()) continue;  // a section, checked on its own
    if (!known.count(name))
      Fail(where, section.empty() ? name : section + "." + name, "unknown key");
  }
}

toml::table ParseToml(const std::string& text, const std::string& where) {
  try {
    return toml::parse(text, where);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << where << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
        << e.description();
    throw ConfigError(msg.str());
  }
}

}  // namespace

std::vector<std::string> ConfigKeys() {
  std::vector<std::string> out;
  for (const Key& k : Keys()) out.push_back(k.path());
  return out;
}

Config ParseConfig(const std::string& toml_text, const std::string& where) {
  const toml::table root = ParseToml(toml_text, where);
  std::map<std::string, std::set<std::string>> known;  // section -> key names
  for (const Key& k : Keys()) known[k.section].insert(k.name);
  for (const auto& [k, node] : root) {
    const std::string name(k.str());
    if (node.is_table() && !known.count(name)) Fail(where, name, "unknown key");
    if (!node.is_table() && known.count(name) && name != "") {
      Fail(where, name, "expected a table [" + name + "]");
    }
  }
  RejectUnknown(root, "", known[""], where);
  for (const auto& [section, names] : known) {
    if (section.empty()) continue;
    if (const toml::table* t = root[section].as_table()) RejectUnknown(*t, section, names, where);
  }
  Config c;
  for (const Key& k : Keys()) {
    const toml::table* table = k.section.empty() ? &root : root[k.section].as_table();
    if (!table) continue;
    if (const toml::node* node = table->get(k.name)) k.read(*node, c, where);
  }
  ValidateConfig(c, where);
  return c;
}

Config LoadConfigFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open config file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseConfig(text, path);
}

void ValidateConfig(const Config& c, const std::string& where) {
  std::string error;
  auto check = [&](bool ok) {
    if (!ok) throw ConfigError(where + ": " + error);
  };
  if (c.db.empty()) Fail(where, "db", "must not be empty");
  check(c.IsValid(&error));
  check(c.load.IsValid(&error));
  check(c.simulator.IsValid(&error));
  if (c.load.max_frames < c.protocol.horizon + 1) {
    Fail(where, "data.max_frames", "must be >= protocol.horizon + 1 (one window)");
  }
  if (c.simulator.min_frames < c.protocol.horizon + 1) {
    Fail(where, "simulator.min_frames", "must be >= protocol.horizon + 1 (one window)");
  }
  if (c.simulator_seed > kMaxSeed) Fail(where, "simulator.seed", "must lie in [0, 2^63 - 1]");
}

Config ApplyOverrides(const Config& base, const ConfigOverrides& overrides,
                      const std::string& where) {
  toml::table root = toml::parse(ToToml(base));
  for (const auto& [dotted, value_text] : overrides) {
    toml::table parsed;
    try {
      parsed = toml::parse("value = " + value_text);
    } catch (const toml::parse_error& e) {
      throw ConfigError(where + ": " + dotted + ": not a TOML value: " + value_text);
    }
    const std::size_t dot = dotted.find('.');
    toml::table* table = &root;
    std::string name = dotted;
    if (dot != std::string::npos) {
      const std::string section = dotted.substr(0, dot);
      name = dotted.substr(dot + 1);
      if (section.empty() || name.empty()) Fail(where, dotted, "empty key part");
      if (!root.contains(section)) {
        Fail(where, dotted, "unknown key (there is no section [" + section + "])");
      }
      table = root[section].as_table();
      if (!table) Fail(where, dotted, "'" + section + "' is not a section");
    }
    table->insert_or_assign(name, *parsed.get("value"));
  }
  std::ostringstream text;
  text << root;
  return ParseConfig(text.str(), where);
}

std::string ToToml(const Config& c) {
  toml::table root;
  for (const Key& k : Keys()) {
    if (k.section.empty()) {
      k.write(c, root);
      continue;
    }
    if (!root.contains(k.section)) root.insert(k.section, toml::table{});
    k.write(c, *root[k.section].as_table());
  }
  std::ostringstream out;
  out << root << "\n";
  return out.str();
}

const char* DefaultConfigText() { return kDefaultConfigToml; }

Config DefaultConfig() { return ParseConfig(kDefaultConfigToml, "configs/pusht.toml (built in)"); }

}  // namespace pcid::eval
