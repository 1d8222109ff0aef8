// The fitted model set a monitor needs: standardization, reference scales, the ensemble, the
// history and direct predictors, the plant, c_sr and the trigger threshold. Saved as versioned
// JSON (doubles written to round-trip exactly), so monitoring never refits.
#pragma once

#include <string>
#include <vector>

#include "eval/empirical.h"
#include "eval/standardize.h"
#include "predictors/mlp.h"
#include "predictors/pd_plant.h"

namespace pcid::eval {

inline constexpr int kModelFormatVersion = 1;

struct NetModel {
  predictors::Mlp mlp{predictors::MlpArchitecture{1, {}, 1}};
  std::vector<double> theta;
};

struct ModelSet {
  Standardizer standardizer;
  ReferenceScales scales;
  std::vector<NetModel> ensemble;  // M one-step delta members
  NetModel history;
  NetModel direct;
  double plant_kp = 100.0, plant_kv = 20.0;
  predictors::PdPlantOptions plant_options;
  double lambda = 0.03;  // spread floor of e^sr
  double c_sr = 1.0;     // spread-residual reference (eq. 13)
  std::string trigger_score = "d_max";
  double tau = 0.0;  // trigger threshold on trigger_score
  std::string code_version;
};

void SaveModelSet(const ModelSet& models, const std::string& path);
// Throws std::runtime_error naming the file on a missing file, bad JSON, a wrong format version
// or parameter counts that do not match the stored architectures.
ModelSet LoadModelSet(const std::string& path);

}  // namespace pcid::eval
