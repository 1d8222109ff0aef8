// The fitted model set a monitor needs: the proposal shape, standardization, reference scales,
// the ensemble, the history and direct predictors, the plant law, the spread reference c_sr and
// the trigger threshold. Saved as versioned JSON (doubles written to round-trip exactly), so
// monitoring never refits, and validated whole on load: a file that loads can be scored.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "eval/monitor/empirical.h"
#include "eval/monitor/standardize.h"
#include "eval/monitor/window.h"
#include "predictors/mlp.h"
#include "predictors/pd_plant.h"

namespace pcid::eval {

// 1: PushT only (d_z = d_a = 2, K = 32, H = 4, shared plant gains); 2: any shape.
inline constexpr int kModelFormatVersion = 2;

struct NetModel {
  predictors::Mlp mlp{predictors::MlpArchitecture{1, {}, 1}};
  std::vector<double> theta;
};

// The PD position-goal law of the plant channel (predictors/pd_plant.h), per state coordinate.
// It applies only where commands are position goals of the states; otherwise it is off and
// `off_reason` says why.
struct PlantModel {
  bool enabled = true;
  std::string off_reason;
  std::vector<double> kp = {100.0}, kv = {20.0};  // one value (shared) or one per coordinate
  predictors::PdPlantOptions options;
  double Kp(int c) const { return kp.size() == 1 ? kp[0] : kp[std::size_t(c)]; }
  double Kv(int c) const { return kv.size() == 1 ? kv[0] : kv[std::size_t(c)]; }
};

struct ModelSet {
  ProposalShape shape;
  Standardizer standardizer;
  ReferenceScales scales;
  std::vector<NetModel> ensemble;  // M one-step delta members
  NetModel history;
  NetModel direct;
  PlantModel plant;
  double lambda = 0.03;  // spread floor of e^sr (eq. 11)
  // Calibration, fixed by the protocol after fitting: the spread reference (eq. 12) and the
  // trigger's score and threshold (eq. 17).
  double c_sr = std::numeric_limits<double>::quiet_NaN();
  std::string trigger_score = "d_max";
  double tau = std::numeric_limits<double>::quiet_NaN();
  std::string code_version;

  // Every shape against `shape`, a known trigger channel, finite scales and standardization;
  // with `calibrated`, also finite c_sr > 0 and tau. False with the reason (naming the field) in
  // *error otherwise.
  bool IsValid(std::string* error, bool calibrated = true) const;
};

// A network's architecture as JSON ({"inputs", "hidden", "outputs", "activation", "linear_skip"}),
// and back (std::invalid_argument on a malformed one).
std::string ArchitectureJson(const predictors::MlpArchitecture& a);
predictors::MlpArchitecture ParseArchitectureJson(const std::string& text);

// Refuses an invalid model set (std::invalid_argument naming the field).
void SaveModelSet(const ModelSet& models, const std::string& path);
// Throws std::runtime_error naming the file and the field on a missing file, bad JSON, an
// unknown format version, or any field IsValid rejects.
ModelSet LoadModelSet(const std::string& path);
// The same from JSON text; `where` names the source in errors.
ModelSet ParseModelSet(const std::string& json_text, const std::string& where);

}  // namespace pcid::eval
