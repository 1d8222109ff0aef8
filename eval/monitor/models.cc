#include "eval/monitor/models.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "eval/monitor/channel_catalogue.h"
#include "predictors/causal_mlp.h"

namespace pcid::eval {
namespace {

using nlohmann::json;

json ArchitectureToJson(const predictors::MlpArchitecture& a) {
  return json{{"inputs", a.inputs},
              {"hidden", a.hidden},
              {"outputs", a.outputs},
              {"activation", std::string(predictors::ActivationName(a.activation))},
              {"linear_skip", a.linear_skip}};
}

json NetToJson(const NetModel& n) {
  json j = ArchitectureToJson(n.mlp.architecture());
  j["theta"] = n.theta;
  return j;
}

// A JSON integer within int's range. (nlohmann's get<int>() also converts a float, which is
// undefined behaviour beyond int's range, and wraps a wider integer.)
int Int(const json& j, const std::string& field) {
  bool fits = false;
  if (j.is_number_unsigned()) {
    fits = j.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<int>::max());
  } else if (j.is_number_integer()) {
    const auto v = j.get<std::int64_t>();
    fits = v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max();
  }
  if (!fits) throw std::invalid_argument(field + ": expected an integer in [-2^31, 2^31 - 1]");
  return static_cast<int>(j.get<std::int64_t>());
}

std::vector<int> Ints(const json& j, const std::string& field) {
  if (!j.is_array()) throw std::invalid_argument(field + ": expected an array of integers");
  std::vector<int> out;
  for (const json& e : j) out.push_back(Int(e, field));
  return out;
}

predictors::MlpArchitecture ArchitectureFromJson(const json& j, const std::string& field) {
  predictors::MlpArchitecture a;
  a.inputs = Int(j.at("inputs"), field + ".inputs");
  a.hidden = Ints(j.at("hidden"), field + ".hidden");
  a.outputs = Int(j.at("outputs"), field + ".outputs");
  const auto act = predictors::ParseActivation(j.at("activation").get<std::string>());
  if (!act) throw std::invalid_argument(field + ".activation: unknown activation");
  a.activation = *act;
  a.linear_skip = j.at("linear_skip").get<bool>();
  if (a.inputs < 1 || a.outputs < 1 || a.inputs > 1 << 20 || a.outputs > 1 << 20) {
    throw std::invalid_argument(field + ": inputs and outputs must lie in [1, 2^20]");
  }
  // Mlp counts parameters (and offsets into theta) in int: refuse a network whose count would
  // overflow it, before constructing it (e.g. hidden [65536, 65536] wraps to a small count).
  std::int64_t parameters = 0, in = a.inputs;
  for (int h : a.hidden) {
    if (h < 1 || h > 1 << 16) throw std::invalid_argument(field + ".hidden: widths in [1, 65536]");
    parameters += (in + 1) * h;
    in = h;
    if (parameters > std::numeric_limits<int>::max()) {
      throw std::invalid_argument(field + ": more than 2^31 - 1 parameters");
    }
  }
  parameters += (in + 1) * a.outputs + (a.linear_skip ? std::int64_t{a.inputs} * a.outputs : 0);
  if (parameters > std::numeric_limits<int>::max()) {
    throw std::invalid_argument(field + ": more than 2^31 - 1 parameters");
  }
  return a;
}

NetModel NetFromJson(const json& j, const std::string& field) {
  NetModel n{predictors::Mlp(ArchitectureFromJson(j, field)),
             j.at("theta").get<std::vector<double>>()};
  if (static_cast<int>(n.theta.size()) != n.mlp.num_parameters()) {
    throw std::invalid_argument(field + ".theta: " + std::to_string(n.theta.size()) +
                                " parameters stored, the architecture needs " +
                                std::to_string(n.mlp.num_parameters()));
  }
  return n;
}

json Row(const Eigen::RowVectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
Eigen::RowVectorXd FromRow(const json& j) {
  const std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::RowVectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

bool Fail(std::string* error, const std::string& what) {
  if (error) *error = what;
  return false;
}

// A network's inputs and outputs against what the shape requires.
bool NetFits(const NetModel& n, int inputs, int outputs, const std::string& field,
             std::string* error) {
  const predictors::MlpArchitecture& a = n.mlp.architecture();
  if (a.inputs != inputs || a.outputs != outputs) {
    return Fail(error, field + ": network maps " + std::to_string(a.inputs) + " -> " +
                           std::to_string(a.outputs) + " numbers, the proposal shape needs " +
                           std::to_string(inputs) + " -> " + std::to_string(outputs));
  }
  if (static_cast<int>(n.theta.size()) != n.mlp.num_parameters()) {
    return Fail(error, field + ".theta: wrong parameter count");
  }
  for (double t : n.theta) {
    if (!std::isfinite(t)) return Fail(error, field + ".theta: non-finite parameter");
  }
  return true;
}

bool FiniteRow(const Eigen::RowVectorXd& v, int size, bool positive) {
  if (v.size() != size || !v.allFinite()) return false;
  return !positive || (v.array() >= 0).all();
}

json LimitsToJson(const ConstraintLimits& l) {
  return json{{"state_lower", l.state_lower},
              {"state_upper", l.state_upper},
              {"command_lower", l.command_lower},
              {"command_upper", l.command_upper},
              {"max_step", l.max_step}};
}

json ConsistencyToJson(const ConsistencyModel& c) {
  json j{{"enabled", c.enabled}};
  if (!c.enabled) return j;
  json splits = json::array();
  for (const ConsistencySplit& s : c.splits) splits.push_back({s.h, s.k});
  j["network"] = NetToJson(c.net);
  j["splits"] = splits;
  j["tolerance"] = c.tolerance;
  return j;
}

json ToJson(const ModelSet& m) {
  json ensemble = json::array();
  for (const NetModel& n : m.ensemble) ensemble.push_back(NetToJson(n));
  const Standardizer& s = m.standardizer;
  return json{
      {"format", "pcid-model"},
      {"version", kModelFormatVersion},
      {"code_version", m.code_version},
      {"shape",
       {{"state_dim", m.shape.state_dim},
        {"command_dim", m.shape.command_dim},
        {"horizon", m.shape.horizon},
        {"history", m.shape.history}}},
      {"standardizer",
       {{"z_mean", Row(s.z_mean)},
        {"z_std", Row(s.z_std)},
        {"a_mean", Row(s.a_mean)},
        {"a_std", Row(s.a_std)},
        {"epsilon", s.epsilon}}},
      {"reference_scales", {{"c_z", m.scales.cz}, {"c_a", m.scales.ca}, {"eta", m.scales.eta}}},
      {"ensemble", ensemble},
      {"history", NetToJson(m.history)},
      {"direct", NetToJson(m.direct)},
      {"plant",
       {{"enabled", m.plant.enabled},
        {"off_reason", m.plant.off_reason},
        {"kp", m.plant.kp},
        {"kv", m.plant.kv},
        {"control_hz", m.plant.options.control_hz},
        {"substeps", m.plant.options.substeps}}},
      {"limits", LimitsToJson(m.limits)},
      {"variable_horizon", ConsistencyToJson(m.consistency)},
      {"physics",
       {{"enabled", m.physics.enabled},
        {"off_reason", m.physics.off_reason},
        {"tolerance", m.physics.tolerance}}},
      {"channels", {{"lambda", m.lambda}, {"c_sr", m.c_sr}}},
      {"trigger", {{"score", m.trigger_score}, {"tau", m.tau}}}};
}

// Reads one field group, naming it in any JSON type error.
template <typename F>
void Field(const std::string& name, F&& read) {
  try {
    read();
  } catch (const json::exception& e) {
    throw std::invalid_argument(name + ": " + e.what());
  }
}

void ReadPlant(const json& p, int version, PlantModel& plant) {
  if (version == 1) {  // shared gains, always on
    plant.kp = {p.at("kp").get<double>()};
    plant.kv = {p.at("kv").get<double>()};
  } else {
    plant.enabled = p.at("enabled").get<bool>();
    plant.off_reason = p.value("off_reason", "");
    plant.kp = p.at("kp").get<std::vector<double>>();
    plant.kv = p.at("kv").get<std::vector<double>>();
  }
  plant.options.control_hz = p.at("control_hz").get<double>();
  plant.options.substeps = Int(p.at("substeps"), "plant.substeps");
}

void ReadLimits(const json& j, ConstraintLimits& l) {
  l.state_lower = j.at("state_lower").get<std::vector<double>>();
  l.state_upper = j.at("state_upper").get<std::vector<double>>();
  l.command_lower = j.at("command_lower").get<std::vector<double>>();
  l.command_upper = j.at("command_upper").get<std::vector<double>>();
  l.max_step = j.at("max_step").get<double>();
}

void ReadConsistency(const json& j, ConsistencyModel& c) {
  c.enabled = j.at("enabled").get<bool>();
  if (!c.enabled) return;
  c.net = NetFromJson(j.at("network"), "variable_horizon.network");
  const json& splits = j.at("splits");
  if (!splits.is_array()) throw std::invalid_argument("variable_horizon.splits: expected [[h, k]]");
  for (const json& s : splits) {
    if (!s.is_array() || s.size() != 2) {
      throw std::invalid_argument("variable_horizon.splits: each split is [h, k]");
    }
    c.splits.push_back(
        {Int(s[0], "variable_horizon.splits"), Int(s[1], "variable_horizon.splits")});
  }
  c.tolerance = j.at("tolerance").get<std::vector<double>>();
}

// d_sim's section; a tolerance is null for a group the layout lacks (NaN).
void ReadPhysics(const json& p, PhysicsModel& physics) {
  physics.enabled = p.at("enabled").get<bool>();
  physics.off_reason = p.value("off_reason", "");
  const json& tol = p.at("tolerance");
  if (!tol.is_array() || tol.size() != 3) {
    throw std::invalid_argument("physics.tolerance: three numbers or nulls");
  }
  for (std::size_t g = 0; g < 3; ++g) {
    physics.tolerance[g] =
        tol[g].is_null() ? std::numeric_limits<double>::quiet_NaN() : tol[g].get<double>();
  }
}

// The file's format version, checked against those this pcid reads.
int FormatVersion(const json& j) {
  if (!j.is_object() || j.value("format", "") != "pcid-model") {
    throw std::invalid_argument("not a pcid model file (no \"format\": \"pcid-model\")");
  }
  int version = 0;
  Field("version", [&] { version = Int(j.at("version"), "version"); });
  if (version < 1 || version > kModelFormatVersion) {
    throw std::invalid_argument("version: model format version " + std::to_string(version) +
                                ", this pcid reads versions 1 to " +
                                std::to_string(kModelFormatVersion));
  }
  return version;
}

ModelSet FromJson(const json& j) {
  const int version = FormatVersion(j);
  ModelSet m;
  m.code_version = j.value("code_version", "");
  if (version >= 2) {
    Field("shape", [&] {
      const json& s = j.at("shape");
      m.shape = {Int(s.at("state_dim"), "shape.state_dim"),
                 Int(s.at("command_dim"), "shape.command_dim"),
                 Int(s.at("horizon"), "shape.horizon"), Int(s.at("history"), "shape.history")};
    });
  }
  Field("standardizer", [&] {
    const json& s = j.at("standardizer");
    m.standardizer.z_mean = FromRow(s.at("z_mean"));
    m.standardizer.z_std = FromRow(s.at("z_std"));
    m.standardizer.a_mean = FromRow(s.at("a_mean"));
    m.standardizer.a_std = FromRow(s.at("a_std"));
    m.standardizer.epsilon = s.at("epsilon").get<double>();
  });
  Field("reference_scales", [&] {
    const json& r = j.at("reference_scales");
    m.scales.cz = r.at("c_z").get<std::array<double, 3>>();
    m.scales.ca = r.at("c_a").get<std::array<double, 2>>();
    m.scales.eta = r.at("eta").get<double>();
  });
  Field("ensemble", [&] {
    const json& e = j.at("ensemble");
    if (!e.is_array()) throw std::invalid_argument("ensemble: expected an array of networks");
    for (std::size_t k = 0; k < e.size(); ++k) {
      m.ensemble.push_back(NetFromJson(e[k], "ensemble[" + std::to_string(k) + "]"));
    }
  });
  Field("history", [&] { m.history = NetFromJson(j.at("history"), "history"); });
  Field("direct", [&] { m.direct = NetFromJson(j.at("direct"), "direct"); });
  Field("plant", [&] { ReadPlant(j.at("plant"), version, m.plant); });
  if (version >= 3) {  // versions 1 and 2: no declared limits, no variable-horizon predictor
    Field("limits", [&] { ReadLimits(j.at("limits"), m.limits); });
    Field("variable_horizon", [&] { ReadConsistency(j.at("variable_horizon"), m.consistency); });
  }
  // Versions 1 to 3: no d_sim.
  if (version >= 4) Field("physics", [&] { ReadPhysics(j.at("physics"), m.physics); });
  Field("channels", [&] {
    m.lambda = j.at("channels").at("lambda").get<double>();
    m.c_sr = j.at("channels").at("c_sr").get<double>();
  });
  Field("trigger", [&] {
    m.trigger_score = j.at("trigger").at("score").get<std::string>();
    m.tau = j.at("trigger").at("tau").get<double>();
  });
  return m;
}

}  // namespace

std::string ArchitectureJson(const predictors::MlpArchitecture& a) {
  return ArchitectureToJson(a).dump();
}

predictors::MlpArchitecture ParseArchitectureJson(const std::string& text) {
  try {
    return ArchitectureFromJson(json::parse(text), "architecture");
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("architecture: ") + e.what());
  }
}

namespace {

bool StandardizationIsValid(const ModelSet& m, std::string* error) {
  const int dz = m.shape.state_dim, da = m.shape.command_dim;
  const Standardizer& s = m.standardizer;
  if (!FiniteRow(s.z_mean, dz, false) || !FiniteRow(s.z_std, dz, true)) {
    return Fail(error, "standardizer: z_mean and z_std need " + std::to_string(dz) +
                           " finite entries (std >= 0)");
  }
  if (!FiniteRow(s.a_mean, da, false) || !FiniteRow(s.a_std, da, true)) {
    return Fail(error, "standardizer: a_mean and a_std need " + std::to_string(da) +
                           " finite entries (std >= 0)");
  }
  if (!(s.epsilon > 0) || !std::isfinite(s.epsilon)) {
    return Fail(error, "standardizer.epsilon: must be finite and > 0");
  }
  for (double c : m.scales.cz) {
    if (!(c > 0) || !std::isfinite(c)) return Fail(error, "reference_scales.c_z: finite, > 0");
  }
  for (double c : m.scales.ca) {
    if (!(c > 0) || !std::isfinite(c)) return Fail(error, "reference_scales.c_a: finite, > 0");
  }
  if (!(m.scales.eta >= 0) || !std::isfinite(m.scales.eta)) {
    return Fail(error, "reference_scales.eta: finite, >= 0");
  }
  return true;
}

bool NetworksAreValid(const ModelSet& m, std::string* error) {
  const ProposalShape& shape = m.shape;
  if (m.ensemble.size() < 2) return Fail(error, "ensemble: needs at least two members");
  for (std::size_t k = 0; k < m.ensemble.size(); ++k) {
    if (!NetFits(m.ensemble[k], shape.one_step_inputs(), shape.state_dim,
                 "ensemble[" + std::to_string(k) + "]", error)) {
      return false;
    }
  }
  return NetFits(m.history, shape.history_inputs(), shape.state_dim, "history", error) &&
         NetFits(m.direct, shape.direct_inputs(), shape.direct_outputs(), "direct", error);
}

bool PlantIsValid(const ModelSet& m, std::string* error) {
  const PlantModel& plant = m.plant;
  if (!plant.enabled) return true;
  const int dz = PlantDims(m.shape);
  if (dz == 0) return Fail(error, "plant: enabled, but commands are not goals of the states");
  const auto n = static_cast<std::size_t>(dz);
  if ((plant.kp.size() != 1 && plant.kp.size() != n) ||
      (plant.kv.size() != 1 && plant.kv.size() != n)) {
    return Fail(error, "plant: kp and kv need one gain or one per state coordinate");
  }
  for (int c = 0; c < dz; ++c) {
    if (!(plant.Kp(c) > 0) || !std::isfinite(plant.Kp(c)) || !(plant.Kv(c) >= 0) ||
        !std::isfinite(plant.Kv(c))) {
      return Fail(error, "plant: gains must be finite, kp > 0, kv >= 0");
    }
  }
  if (!(plant.options.control_hz > 0) || plant.options.substeps < 1 ||
      plant.options.substeps > 100000) {
    return Fail(error, "plant: control_hz > 0 and substeps in [1, 100000] required");
  }
  return true;
}

bool SplitsAreValid(const ModelSet& m, std::string* error) {
  const std::vector<ConsistencySplit>& splits = m.consistency.splits;
  if (splits.empty() || splits.size() > std::size_t(kMaxConsistencySplits)) {
    return Fail(error, "variable_horizon.splits: between 1 and " +
                           std::to_string(kMaxConsistencySplits) + " splits");
  }
  for (std::size_t q = 0; q < splits.size(); ++q) {
    const ConsistencySplit& s = splits[q];
    if (s.h < 1 || s.k < 1 || s.h > m.shape.horizon - s.k) {
      return Fail(error, "variable_horizon.splits: every [h, k] needs h, k >= 1 and h + k <= K = " +
                             std::to_string(m.shape.horizon));
    }
    for (std::size_t r = 0; r < q; ++r) {
      if (splits[r] == s) return Fail(error, "variable_horizon.splits: splits must be distinct");
    }
  }
  return true;
}

bool ConsistencyIsValid(const ModelSet& m, std::string* error, bool calibrated) {
  const ConsistencyModel& c = m.consistency;
  if (!c.enabled) return true;
  const ProposalShape& shape = m.shape;
  if (!NetFits(c.net, shape.direct_inputs(), shape.direct_outputs(), "variable_horizon.network",
               error)) {
    return false;
  }
  if (!predictors::IsHorizonCausal(c.net.mlp, c.net.theta,
                                   {shape.state_dim, shape.command_dim, shape.horizon})) {
    return Fail(error,
                "variable_horizon.network: not horizon-causal (a weight the causal mask holds at "
                "zero is nonzero: the l-step output would see commands after a~_{l-1})");
  }
  if (!SplitsAreValid(m, error)) return false;
  if (!calibrated) return true;
  if (c.tolerance.size() != c.splits.size()) {
    return Fail(error, "variable_horizon.tolerance: one tolerance per split");
  }
  for (double e : c.tolerance) {
    if (!(e > 0) || !std::isfinite(e))
      return Fail(error, "variable_horizon.tolerance: finite, > 0");
  }
  return true;
}

// d_sim needs PushT's layout (d_a = 2; d_z = 2 or 5) and, calibrated, finite tolerances > 0
// for its groups.
bool PhysicsIsValid(const ModelSet& m, std::string* error, bool calibrated) {
  if (!m.physics.enabled) return true;
  const int groups = m.shape.state_dim == 5 ? 3 : 1;
  if (m.shape.command_dim != 2 || (m.shape.state_dim != 2 && m.shape.state_dim != 5)) {
    return Fail(error, "physics: enabled, but the proposal is not PushT's (d_a = 2; d_z = 2 or 5)");
  }
  if (!calibrated) return true;
  for (int g = 0; g < groups; ++g) {
    const double t = m.physics.tolerance[std::size_t(g)];
    if (!(t > 0) || !std::isfinite(t)) return Fail(error, "physics.tolerance: finite, > 0");
  }
  return true;
}

bool ChannelsAreValid(const ModelSet& m, std::string* error, bool calibrated) {
  if (!(m.lambda > 0) || !std::isfinite(m.lambda)) {
    return Fail(error, "channels.lambda: finite, > 0");
  }
  const std::optional<ChannelId> trig = ChannelByName(m.trigger_score);
  if (!trig || *trig == ChannelId::kTrigger || (*trig == ChannelId::kDPlant && !m.plant.enabled) ||
      (*trig == ChannelId::kDConsist && !m.consistency.enabled)) {
    return Fail(error, "trigger.score: unknown channel \"" + m.trigger_score + "\"");
  }
  if (IsSimulationChannel(*trig)) {
    return Fail(error, "trigger.score: " + m.trigger_score +
                           " needs the physical state, which an online trigger does not have");
  }
  if (!calibrated) return true;
  if (!(m.c_sr > 0) || !std::isfinite(m.c_sr)) return Fail(error, "channels.c_sr: finite, > 0");
  if (!std::isfinite(m.tau)) return Fail(error, "trigger.tau: must be finite");
  return true;
}

}  // namespace

int PlantDims(const ProposalShape& shape) {
  if (shape.command_dim == shape.state_dim) return shape.state_dim;
  if (shape.state_dim == 5 && shape.command_dim == 2) return 2;  // PushT: the pusher's goals
  return 0;
}

bool ModelSet::IsValid(std::string* error, bool calibrated) const {
  std::string why;
  if (!shape.IsValid(&why)) return Fail(error, "shape: " + why);
  if (!limits.IsValid(shape.state_dim, shape.command_dim, &why)) return Fail(error, why);
  return StandardizationIsValid(*this, error) && NetworksAreValid(*this, error) &&
         PlantIsValid(*this, error) && ConsistencyIsValid(*this, error, calibrated) &&
         PhysicsIsValid(*this, error, calibrated) && ChannelsAreValid(*this, error, calibrated);
}

void SaveModelSet(const ModelSet& m, const std::string& path) {
  std::string error;
  if (!m.IsValid(&error)) throw std::invalid_argument(path + ": refusing to save: " + error);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw std::runtime_error(path + ": cannot write model file");
    out << ToJson(m).dump(1) << "\n";
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw std::runtime_error(path + ": cannot move model file into place");
  }
}

ModelSet ParseModelSet(const std::string& text, const std::string& where) {
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception& e) {
    throw std::runtime_error(where + ": not a pcid model file (bad JSON: " + e.what() + ")");
  }
  ModelSet m;
  try {
    m = FromJson(j);
  } catch (const std::exception& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
  std::string error;
  if (!m.IsValid(&error)) throw std::runtime_error(where + ": " + error);
  return m;
}

ModelSet LoadModelSet(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open model file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseModelSet(text, path);
}

}  // namespace pcid::eval
