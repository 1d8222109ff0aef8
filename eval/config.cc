#include "eval/config.h"

#include <toml++/toml.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include "eval/perturb.h"

namespace pcid::eval {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& key, const std::string& what) {
  throw ConfigError(where + ": " + key + ": " + what);
}

// Reads typed values from one TOML table and remembers which keys were consumed, so that any key
// left over can be reported as unknown.
class Section {
 public:
  Section(const toml::table* table, std::string prefix, std::string where)
      : table_(table), prefix_(std::move(prefix)), where_(std::move(where)) {}

  std::string Key(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }

  template <typename T>
  void Get(const std::string& key, T& out) {
    seen_.insert(key);
    if (!table_) return;
    const toml::node* node = table_->get(key);
    if (!node) return;
    if constexpr (std::is_same_v<T, std::string>) {
      auto v = node->value<std::string>();
      if (!v) Fail(where_, Key(key), "expected a string");
      out = *v;
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!node->is_boolean()) Fail(where_, Key(key), "expected true or false");
      out = *node->value<bool>();
    } else if constexpr (std::is_same_v<T, double>) {
      auto v = node->value<double>();  // integers are accepted and widened
      if (!v) Fail(where_, Key(key), "expected a number");
      out = *v;
    } else if constexpr (std::is_same_v<T, std::int64_t> || std::is_same_v<T, std::uint64_t> ||
                         std::is_same_v<T, int>) {
      if (!node->is_integer()) Fail(where_, Key(key), "expected an integer");
      const std::int64_t v = *node->value<std::int64_t>();
      if (std::is_same_v<T, std::uint64_t> && v < 0) Fail(where_, Key(key), "must be >= 0");
      out = static_cast<T>(v);
    } else if constexpr (std::is_same_v<T, std::vector<double>> ||
                         std::is_same_v<T, std::vector<std::string>> ||
                         std::is_same_v<T, std::vector<int>>) {
      const toml::array* arr = node->as_array();
      if (!arr) Fail(where_, Key(key), "expected an array");
      T values;
      for (const toml::node& item : *arr) {
        using E = typename T::value_type;
        if constexpr (std::is_same_v<E, int>) {
          if (!item.is_integer()) Fail(where_, Key(key), "expected an array of integers");
          values.push_back(static_cast<int>(*item.value<std::int64_t>()));
        } else {
          auto v = item.value<E>();
          if (!v) Fail(where_, Key(key), "array has an element of the wrong type");
          values.push_back(*v);
        }
      }
      out = std::move(values);
    }
  }

  void Mark(const std::string& key) { seen_.insert(key); }

  void RejectUnknown() const {
    if (!table_) return;
    for (const auto& [k, node] : *table_) {
      const std::string name(k.str());
      if (!seen_.count(name)) Fail(where_, Key(name), "unknown key");
    }
  }

 private:
  const toml::table* table_;
  std::string prefix_, where_;
  std::set<std::string> seen_;
};

const toml::table* Sub(const toml::table& root, const std::string& name, const std::string& where) {
  const toml::node* n = root.get(name);
  if (!n) return nullptr;
  if (!n->is_table()) Fail(where, name, "expected a table [" + name + "]");
  return n->as_table();
}

void ReadPredictor(const toml::table& root, const std::string& name, const std::string& where,
                   PredictorConfig& p, std::int64_t* members) {
  Section sec(Sub(root, name, where), name, where);
  if (members) sec.Get("members", *members);
  sec.Get("samples", p.samples);
  sec.Get("hidden", p.hidden);
  sec.Get("activation", p.activation);
  sec.Get("linear_skip", p.linear_skip);
  sec.Get("minimizer", p.fit.minimizer);
  sec.Get("linear_solver", p.fit.linear_solver);
  sec.Get("max_iterations", p.fit.max_iterations);
  sec.Get("batch_size", p.fit.batch_size);
  sec.Get("function_tolerance", p.fit.function_tolerance);
  sec.Get("gradient_tolerance", p.fit.gradient_tolerance);
  sec.Get("parameter_tolerance", p.fit.parameter_tolerance);
  sec.Get("l2", p.fit.l2);
  sec.Get("linear_init", p.fit.linear_init);
  sec.Get("ridge", p.fit.ridge);
  sec.Get("output_init_scale", p.fit.output_init_scale);
  sec.Get("lbfgs_rank", p.fit.lbfgs_rank);
  sec.RejectUnknown();
}

toml::table PredictorTable(const PredictorConfig& p, const std::int64_t* members) {
  toml::array hidden;
  for (int h : p.hidden) hidden.push_back(h);
  toml::table t{{"samples", p.samples},
                {"hidden", hidden},
                {"activation", p.activation},
                {"linear_skip", p.linear_skip},
                {"minimizer", p.fit.minimizer},
                {"linear_solver", p.fit.linear_solver},
                {"max_iterations", p.fit.max_iterations},
                {"batch_size", p.fit.batch_size},
                {"function_tolerance", p.fit.function_tolerance},
                {"gradient_tolerance", p.fit.gradient_tolerance},
                {"parameter_tolerance", p.fit.parameter_tolerance},
                {"l2", p.fit.l2},
                {"linear_init", p.fit.linear_init},
                {"ridge", p.fit.ridge},
                {"output_init_scale", p.fit.output_init_scale},
                {"lbfgs_rank", p.fit.lbfgs_rank}};
  if (members) t.insert("members", *members);
  return t;
}

void ValidatePredictor(const PredictorConfig& p, const std::string& name, const std::string& w) {
  auto key = [&](const char* k) { return name + "." + k; };
  if (p.samples < 16) Fail(w, key("samples"), "must be >= 16");
  for (int h : p.hidden) {
    if (h < 1 || h > 4096) Fail(w, key("hidden"), "widths must lie in [1, 4096]");
  }
  if (!predictors::ParseActivation(p.activation)) {
    Fail(w, key("activation"), "must be \"tanh\" or \"silu\", not \"" + p.activation + "\"");
  }
  if (p.fit.minimizer != "levenberg_marquardt" && p.fit.minimizer != "lbfgs") {
    Fail(w, key("minimizer"), "must be \"levenberg_marquardt\" or \"lbfgs\"");
  }
  if (p.fit.linear_solver != "dense_normal_cholesky" && p.fit.linear_solver != "dense_qr" &&
      p.fit.linear_solver != "cgnr") {
    Fail(w, key("linear_solver"), "must be dense_normal_cholesky, dense_qr or cgnr");
  }
  if (p.fit.max_iterations < 0) Fail(w, key("max_iterations"), "must be >= 0");
  if (p.fit.batch_size < 1) Fail(w, key("batch_size"), "must be >= 1");
  if (p.fit.l2 < 0) Fail(w, key("l2"), "must be >= 0");
  if (p.fit.ridge < 0) Fail(w, key("ridge"), "must be >= 0");
  if (p.fit.lbfgs_rank < 1) Fail(w, key("lbfgs_rank"), "must be >= 1");
}

}  // namespace

const std::vector<std::string>& ChannelNames() {
  static const std::vector<std::string> kNames = {
      "u",       "d_rms", "r_spread", "r_state", "d_max", "r_cmd", "d_plant",
      "trigger", "rz1",   "rz2",      "rz3",     "ra1",   "ra2",   "r_pair"};
  return kNames;
}

Config ParseConfig(const std::string& toml_text, const std::string& where) {
  toml::table root;
  try {
    root = toml::parse(toml_text, where);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << where << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
        << e.description();
    throw ConfigError(msg.str());
  }
  Config c;
  Section top(&root, "", where);
  top.Get("seed", c.seed);
  top.Get("db", c.db);
  top.Get("num_threads", c.num_threads);
  top.Get("model_out", c.model_out);
  for (const char* t : {"data", "simulator", "split", "scores", "protocol", "ensemble", "history",
                        "direct", "plant", "channels", "trigger", "rollout", "intervals"}) {
    top.Mark(t);
  }
  top.RejectUnknown();

  Section data(Sub(root, "data", where), "data", where);
  data.Get("path", c.data);
  data.Get("max_frames", c.load.max_frames);
  data.Get("zarr_state_array", c.load.zarr_state_array);
  data.Get("zarr_action_array", c.load.zarr_action_array);
  data.Get("zarr_episode_ends", c.load.zarr_episode_ends);
  data.Get("zarr_state_columns", c.load.zarr_state_columns);
  data.Get("csv_episode_column", c.load.csv_episode_column);
  data.Get("csv_frame_column", c.load.csv_frame_column);
  data.Get("csv_state_columns", c.load.csv_state_columns);
  data.Get("csv_action_columns", c.load.csv_action_columns);
  data.RejectUnknown();

  Section sim(Sub(root, "simulator", where), "simulator", where);
  sim.Get("seed", c.simulator_seed);
  sim.Get("episodes", c.simulator.episodes);
  sim.Get("min_frames", c.simulator.min_frames);
  sim.Get("max_frames", c.simulator.max_frames);
  sim.Get("kp", c.simulator.kp);
  sim.Get("kv", c.simulator.kv);
  sim.Get("control_hz", c.simulator.plant.control_hz);
  sim.Get("substeps", c.simulator.plant.substeps);
  sim.Get("waypoint_sigma", c.simulator.waypoint_sigma);
  sim.Get("min_segment", c.simulator.min_segment);
  sim.Get("max_segment", c.simulator.max_segment);
  sim.RejectUnknown();

  Section split(Sub(root, "split", where), "split", where);
  split.Get("order", c.split.order);
  split.Get("train", c.split.train);
  split.Get("calibration", c.split.calibration);
  split.RejectUnknown();

  Section scores(Sub(root, "scores", where), "scores", where);
  scores.Get("epsilon", c.scores.epsilon);
  scores.Get("margin", c.scores.margin);
  scores.Get("quantile", c.scores.quantile);
  scores.Get("pair_eta", c.scores.pair_eta);
  scores.RejectUnknown();

  Section protocol(Sub(root, "protocol", where), "protocol", where);
  protocol.Get("name", c.protocol.name);
  protocol.Get("calibration_windows", c.protocol.calibration_windows);
  protocol.Get("nominal_windows", c.protocol.nominal_windows);
  protocol.Get("windows_per_cell", c.protocol.windows_per_cell);
  protocol.Get("rho", c.protocol.rho);
  protocol.Get("families", c.protocol.families);
  protocol.RejectUnknown();

  ReadPredictor(root, "ensemble", where, c.ensemble, &c.ensemble_members);
  ReadPredictor(root, "history", where, c.history, nullptr);
  ReadPredictor(root, "direct", where, c.direct, nullptr);

  Section plant(Sub(root, "plant", where), "plant", where);
  plant.Get("control_hz", c.plant.plant.control_hz);
  plant.Get("substeps", c.plant.plant.substeps);
  plant.Get("kp_init", c.plant.kp_init);
  plant.Get("kv_init", c.plant.kv_init);
  plant.Get("max_iterations", c.plant.max_iterations);
  plant.RejectUnknown();

  Section channels(Sub(root, "channels", where), "channels", where);
  channels.Get("lambda", c.channels.lambda);
  channels.Get("spread_margin", c.channels.spread_margin);
  channels.Get("spread_quantile", c.channels.spread_quantile);
  channels.Get("spread_calibration_windows", c.channels.spread_calibration_windows);
  channels.RejectUnknown();

  Section trigger(Sub(root, "trigger", where), "trigger", where);
  trigger.Get("score", c.trigger.score);
  trigger.Get("level", c.trigger.level);
  trigger.RejectUnknown();

  Section rollout(Sub(root, "rollout", where), "rollout", where);
  rollout.Get("windows", c.rollout_windows);
  rollout.RejectUnknown();

  Section intervals(Sub(root, "intervals", where), "intervals", where);
  intervals.Get("replicates", c.intervals.replicates);
  intervals.Get("level", c.intervals.level);
  intervals.RejectUnknown();

  ValidateConfig(c, where);
  return c;
}

Config LoadConfigFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseConfig(text, path);
}

void ValidateConfig(const Config& c, const std::string& w) {
  auto require = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) Fail(w, key, what);
  };
  require(!c.db.empty(), "db", "must not be empty");
  require(c.load.max_frames >= 33, "data.max_frames", "must be >= 33 (one window)");
  require(c.load.zarr_state_columns.size() == 2, "data.zarr_state_columns",
          "must name exactly two columns");
  for (int col : c.load.zarr_state_columns) {
    require(col >= 0, "data.zarr_state_columns", "column indices must be >= 0");
  }
  require(c.load.csv_state_columns.size() == 2, "data.csv_state_columns",
          "must name exactly two columns");
  require(c.load.csv_action_columns.size() == 2, "data.csv_action_columns",
          "must name exactly two columns");
  require(c.simulator.episodes >= 7, "simulator.episodes", "must be >= 7 (one test episode)");
  require(c.simulator.min_frames >= 33, "simulator.min_frames", "must be >= 33");
  require(c.simulator.max_frames >= c.simulator.min_frames, "simulator.max_frames",
          "must be >= simulator.min_frames");
  require(c.simulator.kp > 0, "simulator.kp", "must be > 0");
  require(c.simulator.kv >= 0, "simulator.kv", "must be >= 0");
  require(c.simulator.plant.control_hz > 0, "simulator.control_hz", "must be > 0");
  require(c.simulator.plant.substeps >= 1, "simulator.substeps", "must be >= 1");
  require(c.simulator.waypoint_sigma >= 0, "simulator.waypoint_sigma", "must be >= 0");
  require(c.simulator.min_segment >= 1, "simulator.min_segment", "must be >= 1");
  require(c.simulator.max_segment >= c.simulator.min_segment, "simulator.max_segment",
          "must be >= simulator.min_segment");
  require(c.split.order == "shuffle" || c.split.order == "index", "split.order",
          "must be \"shuffle\" or \"index\", not \"" + c.split.order + "\"");
  require(c.split.train > 0 && c.split.calibration > 0 && c.split.train + c.split.calibration < 1,
          "split.train", "train and calibration fractions must be > 0 and sum to < 1");
  require(c.scores.epsilon > 0, "scores.epsilon", "must be > 0");
  require(c.scores.margin > 0, "scores.margin", "must be > 0");
  require(c.scores.quantile > 0 && c.scores.quantile <= 1, "scores.quantile", "must be in (0, 1]");
  require(c.scores.pair_eta >= 0, "scores.pair_eta", "must be >= 0");
  require(c.protocol.name == "fixed" || c.protocol.name == "rerun", "protocol.name",
          "must be \"fixed\" or \"rerun\", not \"" + c.protocol.name + "\"");
  require(c.protocol.calibration_windows >= 1, "protocol.calibration_windows", "must be >= 1");
  require(c.protocol.nominal_windows >= 1, "protocol.nominal_windows", "must be >= 1");
  require(c.protocol.windows_per_cell >= 1, "protocol.windows_per_cell", "must be >= 1");
  require(!c.protocol.rho.empty(), "protocol.rho", "must not be empty");
  std::set<double> seen_rho;
  for (double r : c.protocol.rho) {
    require(r > 0 && r <= kMaxRho, "protocol.rho",
            "values must lie in (0, " + std::to_string(kMaxRho) +
                "] (the delay operator needs round(1 + rho) <= 25)");
    require(seen_rho.insert(r).second, "protocol.rho", "values must be distinct");
  }
  require(c.num_threads >= 1 && c.num_threads <= 256, "num_threads", "must lie in [1, 256]");
  require(c.ensemble_members >= 2, "ensemble.members", "must be >= 2 (sigma needs M - 1 > 0)");
  ValidatePredictor(c.ensemble, "ensemble", w);
  ValidatePredictor(c.history, "history", w);
  ValidatePredictor(c.direct, "direct", w);
  require(c.plant.plant.control_hz > 0, "plant.control_hz", "must be > 0");
  require(c.plant.plant.substeps >= 1, "plant.substeps", "must be >= 1");
  require(c.plant.kp_init > 0, "plant.kp_init", "must be > 0");
  require(c.plant.kv_init >= 0, "plant.kv_init", "must be >= 0");
  require(c.plant.max_iterations >= 1, "plant.max_iterations", "must be >= 1");
  require(c.channels.lambda > 0, "channels.lambda", "must be > 0");
  require(c.channels.spread_margin > 0, "channels.spread_margin", "must be > 0");
  require(c.channels.spread_quantile > 0 && c.channels.spread_quantile <= 1,
          "channels.spread_quantile", "must be in (0, 1]");
  require(c.channels.spread_calibration_windows >= 1, "channels.spread_calibration_windows",
          "must be >= 1");
  require(std::find(ChannelNames().begin(), ChannelNames().end(), c.trigger.score) !=
                  ChannelNames().end() &&
              c.trigger.score != "trigger",
          "trigger.score", "unknown channel \"" + c.trigger.score + "\"");
  require(c.trigger.level > 0 && c.trigger.level < 1, "trigger.level", "must be in (0, 1)");
  require(c.rollout_windows >= 1, "rollout.windows", "must be >= 1");
  require(c.intervals.replicates >= 2 && c.intervals.replicates <= 10000000, "intervals.replicates",
          "must lie in [2, 10000000]");
  require(c.intervals.level > 0 && c.intervals.level < 1, "intervals.level", "must be in (0, 1)");
  require(!c.protocol.families.empty(), "protocol.families", "must not be empty");
  std::set<std::string> seen_family;
  for (const std::string& f : c.protocol.families) {
    require(ParseFamily(f).has_value(), "protocol.families",
            "unknown family \"" + f + "\" (known: pulse delay compress rotate reorder shift)");
    require(seen_family.insert(f).second, "protocol.families", "families must be distinct");
  }
}

std::string ToToml(const Config& c) {
  auto ints = [](const std::vector<int>& v) {
    toml::array a;
    for (int x : v) a.push_back(x);
    return a;
  };
  auto strs = [](const std::vector<std::string>& v) {
    toml::array a;
    for (const auto& x : v) a.push_back(x);
    return a;
  };
  toml::array rho;
  for (double r : c.protocol.rho) rho.push_back(r);
  toml::table t{
      {"seed", static_cast<std::int64_t>(c.seed)},
      {"db", c.db},
      {"num_threads", c.num_threads},
      {"model_out", c.model_out},
      {"data", toml::table{{"path", c.data},
                           {"max_frames", c.load.max_frames},
                           {"zarr_state_array", c.load.zarr_state_array},
                           {"zarr_action_array", c.load.zarr_action_array},
                           {"zarr_episode_ends", c.load.zarr_episode_ends},
                           {"zarr_state_columns", ints(c.load.zarr_state_columns)},
                           {"csv_episode_column", c.load.csv_episode_column},
                           {"csv_frame_column", c.load.csv_frame_column},
                           {"csv_state_columns", strs(c.load.csv_state_columns)},
                           {"csv_action_columns", strs(c.load.csv_action_columns)}}},
      {"simulator", toml::table{{"seed", static_cast<std::int64_t>(c.simulator_seed)},
                                {"episodes", c.simulator.episodes},
                                {"min_frames", c.simulator.min_frames},
                                {"max_frames", c.simulator.max_frames},
                                {"kp", c.simulator.kp},
                                {"kv", c.simulator.kv},
                                {"control_hz", c.simulator.plant.control_hz},
                                {"substeps", c.simulator.plant.substeps},
                                {"waypoint_sigma", c.simulator.waypoint_sigma},
                                {"min_segment", c.simulator.min_segment},
                                {"max_segment", c.simulator.max_segment}}},
      {"split", toml::table{{"order", c.split.order},
                            {"train", c.split.train},
                            {"calibration", c.split.calibration}}},
      {"scores", toml::table{{"epsilon", c.scores.epsilon},
                             {"margin", c.scores.margin},
                             {"quantile", c.scores.quantile},
                             {"pair_eta", c.scores.pair_eta}}},
      {"protocol", toml::table{{"name", c.protocol.name},
                               {"calibration_windows", c.protocol.calibration_windows},
                               {"nominal_windows", c.protocol.nominal_windows},
                               {"windows_per_cell", c.protocol.windows_per_cell},
                               {"rho", rho},
                               {"families", strs(c.protocol.families)}}},
      {"ensemble", PredictorTable(c.ensemble, &c.ensemble_members)},
      {"history", PredictorTable(c.history, nullptr)},
      {"direct", PredictorTable(c.direct, nullptr)},
      {"plant", toml::table{{"control_hz", c.plant.plant.control_hz},
                            {"substeps", c.plant.plant.substeps},
                            {"kp_init", c.plant.kp_init},
                            {"kv_init", c.plant.kv_init},
                            {"max_iterations", c.plant.max_iterations}}},
      {"channels",
       toml::table{{"lambda", c.channels.lambda},
                   {"spread_margin", c.channels.spread_margin},
                   {"spread_quantile", c.channels.spread_quantile},
                   {"spread_calibration_windows", c.channels.spread_calibration_windows}}},
      {"trigger", toml::table{{"score", c.trigger.score}, {"level", c.trigger.level}}},
      {"rollout", toml::table{{"windows", c.rollout_windows}}},
      {"intervals",
       toml::table{{"replicates", c.intervals.replicates}, {"level", c.intervals.level}}},
  };
  std::ostringstream out;
  out << t << "\n";
  return out.str();
}

}  // namespace pcid::eval
