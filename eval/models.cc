#include "eval/models.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace pcid::eval {
namespace {

using nlohmann::json;

json NetToJson(const NetModel& n) {
  const predictors::MlpArchitecture& a = n.mlp.architecture();
  return json{{"inputs", a.inputs},
              {"hidden", a.hidden},
              {"outputs", a.outputs},
              {"activation", std::string(predictors::ActivationName(a.activation))},
              {"linear_skip", a.linear_skip},
              {"theta", n.theta}};
}

NetModel NetFromJson(const json& j, const std::string& where) {
  predictors::MlpArchitecture a;
  a.inputs = j.at("inputs").get<int>();
  a.hidden = j.at("hidden").get<std::vector<int>>();
  a.outputs = j.at("outputs").get<int>();
  const auto act = predictors::ParseActivation(j.at("activation").get<std::string>());
  if (!act) throw std::runtime_error(where + ": unknown activation");
  a.activation = *act;
  a.linear_skip = j.at("linear_skip").get<bool>();
  NetModel n{predictors::Mlp(a), j.at("theta").get<std::vector<double>>()};
  if (static_cast<int>(n.theta.size()) != n.mlp.num_parameters()) {
    throw std::runtime_error(where + ": " + std::to_string(n.theta.size()) +
                             " parameters stored, architecture needs " +
                             std::to_string(n.mlp.num_parameters()));
  }
  return n;
}

json Row2(const Eigen::RowVector2d& v) { return json::array({v[0], v[1]}); }
Eigen::RowVector2d FromRow2(const json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>()};
}

}  // namespace

void SaveModelSet(const ModelSet& m, const std::string& path) {
  json ensemble = json::array();
  for (const NetModel& n : m.ensemble) ensemble.push_back(NetToJson(n));
  const Standardizer& s = m.standardizer;
  json j{{"format", "pcid-model"},
         {"version", kModelFormatVersion},
         {"code_version", m.code_version},
         {"standardizer",
          {{"z_mean", Row2(s.z_mean)},
           {"z_std", Row2(s.z_std)},
           {"a_mean", Row2(s.a_mean)},
           {"a_std", Row2(s.a_std)},
           {"epsilon", s.epsilon}}},
         {"reference_scales", {{"c_z", m.scales.cz}, {"c_a", m.scales.ca}, {"eta", m.scales.eta}}},
         {"ensemble", ensemble},
         {"history", NetToJson(m.history)},
         {"direct", NetToJson(m.direct)},
         {"plant",
          {{"kp", m.plant_kp},
           {"kv", m.plant_kv},
           {"control_hz", m.plant_options.control_hz},
           {"substeps", m.plant_options.substeps}}},
         {"channels", {{"lambda", m.lambda}, {"c_sr", m.c_sr}}},
         {"trigger", {{"score", m.trigger_score}, {"tau", m.tau}}}};
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw std::runtime_error(path + ": cannot write model file");
    out << j.dump(1) << "\n";
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw std::runtime_error(path + ": cannot move model file into place");
  }
}

ModelSet LoadModelSet(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open model file");
  json j;
  try {
    j = json::parse(in);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not a pcid model file (bad JSON: " + e.what() + ")");
  }
  try {
    if (j.value("format", "") != "pcid-model")
      throw std::runtime_error(path + ": not a pcid model file");
    if (j.at("version").get<int>() != kModelFormatVersion) {
      throw std::runtime_error(path + ": model format version " +
                               std::to_string(j.at("version").get<int>()) + ", this pcid reads " +
                               std::to_string(kModelFormatVersion));
    }
    ModelSet m;
    m.code_version = j.value("code_version", "");
    const json& s = j.at("standardizer");
    m.standardizer.z_mean = FromRow2(s.at("z_mean"));
    m.standardizer.z_std = FromRow2(s.at("z_std"));
    m.standardizer.a_mean = FromRow2(s.at("a_mean"));
    m.standardizer.a_std = FromRow2(s.at("a_std"));
    m.standardizer.epsilon = s.at("epsilon").get<double>();
    const json& r = j.at("reference_scales");
    m.scales.cz = r.at("c_z").get<std::array<double, 3>>();
    m.scales.ca = r.at("c_a").get<std::array<double, 2>>();
    m.scales.eta = r.at("eta").get<double>();
    for (const json& n : j.at("ensemble")) m.ensemble.push_back(NetFromJson(n, path));
    if (m.ensemble.size() < 2) throw std::runtime_error(path + ": ensemble needs two members");
    m.history = NetFromJson(j.at("history"), path);
    m.direct = NetFromJson(j.at("direct"), path);
    const json& p = j.at("plant");
    m.plant_kp = p.at("kp").get<double>();
    m.plant_kv = p.at("kv").get<double>();
    m.plant_options.control_hz = p.at("control_hz").get<double>();
    m.plant_options.substeps = p.at("substeps").get<int>();
    m.lambda = j.at("channels").at("lambda").get<double>();
    m.c_sr = j.at("channels").at("c_sr").get<double>();
    m.trigger_score = j.at("trigger").at("score").get<std::string>();
    m.tau = j.at("trigger").at("tau").get<double>();
    return m;
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": malformed model file: " + e.what());
  }
}

}  // namespace pcid::eval
