// The fitted model set a monitor needs: the proposal shape, standardization, reference scales,
// the ensemble, the history and direct predictors, the plant law, the declared engineering
// limits, the variable-horizon direct predictor with its consistency splits and tolerances, the
// spread reference c_sr and the trigger threshold. Saved as versioned JSON (doubles written to
// round-trip exactly), so monitoring never refits, and validated whole on load: a file that loads
// can be scored.
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "eval/monitor/empirical.h"
#include "eval/monitor/limits.h"
#include "eval/monitor/standardize.h"
#include "eval/monitor/window.h"
#include "predictors/mlp.h"
#include "predictors/pd_plant.h"

namespace pcid::eval {

// 1: PushT only (d_z = d_a = 2, K = 32, H = 4, shared plant gains); 2: any shape; 3: adds the
// declared limits of c_limit and the variable-horizon direct predictor of d_consist; 4: adds the
// physics channel d_sim's tolerances. Older files still load: no declared limits (c_limit = 0),
// no d_consist, no d_sim.
inline constexpr int kModelFormatVersion = 4;
// The most direct/composed splits (h, k) a model set may declare.
inline constexpr int kMaxConsistencySplits = 16;

struct NetModel {
  predictors::Mlp mlp{predictors::MlpArchitecture{1, {}, 1}};
  std::vector<double> theta;
};

// The PD position-goal law of the plant channel (predictors/pd_plant.h), per state coordinate.
// It applies only where commands are position goals of the states; otherwise it is off and
// `off_reason` says why.
//
// The state coordinates the law governs (PlantDims): all of them where d_a = d_z, the first two
// (the pusher) in PushT's full state (d_z = 5, d_a = 2: the block is not driven by the goals).
int PlantDims(const ProposalShape& shape);  // 0 where the law applies to none
struct PlantModel {
  bool enabled = true;
  std::string off_reason;
  std::vector<double> kp = {100.0}, kv = {20.0};  // one value (shared) or one per coordinate
  predictors::PdPlantOptions options;
  double Kp(int c) const { return kp.size() == 1 ? kp[0] : kp[std::size_t(c)]; }
  double Kv(int c) const { return kv.size() == 1 ? kv[0] : kv[std::size_t(c)]; }
};

// One split of the direct/composed check (eq. 1): phi_{h+k} against phi_k after phi_h, h, k >= 1,
// h + k <= K.
struct ConsistencySplit {
  int h = 0, k = 0;
  bool operator==(const ConsistencySplit&) const = default;
};

// The variable-horizon direct predictor phi_l (eq. 1): a horizon-causal network
// (predictors/causal_mlp.h) mapping (z~_0, a~_{0..K-1}) to z~_{1..K} - z~_0, block l - 1 depending
// on z~_0 and a~_{0:l-1} only; the declared splits and, after calibration, one tolerance
// eps_{h,k} per split (eval/monitor/consistency.h). Off (no d_consist channel) when not fitted.
struct ConsistencyModel {
  bool enabled = false;
  NetModel net;
  std::vector<ConsistencySplit> splits;
  std::vector<double> tolerance;  // eps_{h,k}, one per split
};

// The physics channel d_sim (eval/monitor/simulation.h): on for PushT-shaped proposals, d_a = 2
// and d_z = 2 (the pusher) or d_z = 5 (pusher and T-block); the per-group tolerances tol_g
// (pusher px, block px, block rad) are set by calibration. Off (no d_sim channels) otherwise, with
// the reason.
struct PhysicsModel {
  bool enabled = false;
  std::string off_reason;
  std::array<double, 3> tolerance = {std::numeric_limits<double>::quiet_NaN(),
                                     std::numeric_limits<double>::quiet_NaN(),
                                     std::numeric_limits<double>::quiet_NaN()};
};

struct ModelSet {
  ProposalShape shape;
  Standardizer standardizer;
  ReferenceScales scales;
  std::vector<NetModel> ensemble;  // M one-step delta members
  NetModel history;
  NetModel direct;
  PlantModel plant;
  ConstraintLimits limits;  // c_limit's declared limits, in data units
  ConsistencyModel consistency;
  PhysicsModel physics;
  double lambda = 0.03;  // spread floor of e^sr (eq. 11)
  // Calibration, fixed by the protocol after fitting: the spread reference (eq. 12) and the
  // trigger's score and threshold (eq. 17).
  double c_sr = std::numeric_limits<double>::quiet_NaN();
  std::string trigger_score = "d_max";
  double tau = std::numeric_limits<double>::quiet_NaN();
  std::string code_version;

  // Every shape against `shape`, a known trigger channel, finite scales and standardization,
  // usable limits, a horizon-causal variable-horizon network with valid splits; with
  // `calibrated`, also finite c_sr > 0, tau and consistency tolerances > 0. False with the reason
  // (naming the field) in *error otherwise.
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
