// Fitting every predictor of a run from the train split (paper section 4, "Predictors"; appendix
// A):
//
//   ensemble  M members f_m(z~_i, a~_i) -> z~_{i+1} - z~_i, each on its own draw of train
//             transitions (episode uniformly, then transition index uniformly, with replacement)
//             and its own initial weights;
//   history   h(z~_{i-3..i}, a~_{i-4..i-1}, a~_i) -> z~_{i+1} - z~_i (H = 4), rolled forward;
//   direct    g(z~_0, a~_{0..31}) -> z~_{1..32} - z~_0 in one call, horizon weights 1.0 .. 1.5;
//   plant     (k_p, k_v) of the PD pusher on raw train transitions (two-sample form).
//
// Fits run in parallel (config num_threads), each single-threaded inside Ceres, so the fitted
// parameters are bit-identical whatever the thread count.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "eval/config.h"
#include "eval/models.h"
#include "eval/protocol.h"
#include "predictors/fit.h"
#include "predictors/plant_fit.h"

namespace pcid::eval {

struct FitRecord {
  std::string predictor;  // 'ensemble' | 'history' | 'direct' | 'plant'
  int member = 0;
  predictors::FitSummary summary;
};

// Progress of fits: start, per-iteration and finish events (called from worker threads,
// serialized by the caller's implementation).
struct FitProgress {
  virtual ~FitProgress() = default;
  virtual void Start(int slot, const std::string& name) = 0;
  virtual void Iteration(int slot, int iteration, double cost) = 0;
  virtual void Finish(int slot, const FitRecord& record) = 0;
};

struct TrainingResult {
  ModelSet models;  // c_sr and tau are filled in later by the protocol
  std::vector<FitRecord> fits;
  predictors::PlantFitResult plant;
  double plant_rms_standardized = 0.0;  // plant one-step residual RMS in standardized units
};

TrainingResult TrainModels(const Config& config, const PreparedData& data, FitProgress* progress);

// Input vector layouts, shared with rollouts and online scoring.
// history: [z~_{i-3}, z~_{i-2}, z~_{i-1}, z~_i, a~_{i-4}, .., a~_{i-1}, a~_i] (x, y each) = 18.
inline constexpr int kHistory = 4;
inline constexpr int kHistoryInputs = 4 * kHistory + 2;
// direct: [z~_0, a~_0, .., a~_31] = 66 inputs; outputs [z~_1 - z~_0, .., z~_32 - z~_0] = 64.
inline constexpr int kDirectInputs = 2 + 2 * kHorizon;
inline constexpr int kDirectOutputs = 2 * kHorizon;

predictors::MlpArchitecture Architecture(const PredictorConfig& p, int inputs, int outputs);

}  // namespace pcid::eval
