// K-step rollouts of the fitted predictors and their RMSE (paper appendix A: RMSE eq. 20, the
// history and direct predictors eq. 21, the ensemble rollout eq. 22), in standardized
// coordinates:
//
//   RMSE_K = sqrt(1/(K d_z) sum_{k=1..K} ||z~^pred_k - z~^obs_k||^2)                   (eq. 20)
//
//   ensemble  z~^ens_{k+1} = 1/M sum_m [z~^ens_k + f_m(z~^ens_k, a~_k)], the mean fed back (eq. 22)
//   history   z~_{i+1} = z~_i + h(z~_{i-H+1..i}, a~_{i-H..i-1}, a~_i), predictions fed back into
//             the state history; the H - 1 states and H commands before z~_0 come from the
//             recorded episode, so rollout windows start at frame H or later (eq. 21)
//   direct    z~_{1..K} = z~_0 + g(z~_0, a~_{0..K-1}), one call (eq. 21)
//   variable_horizon  z~_l = phi_l(z~_0, a~_{0:l-1}), l = 1..K, one call of the horizon-causal
//             network (the direct/composed family of eq. 1; models.h ConsistencyModel): its
//             RMSE_K is that of its K-step output set, beside the fixed-horizon direct
//             predictor's
//
// A predictive-error measure; not a workspace distance or a task-success metric.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <string_view>
#include <vector>

#include "eval/monitor/models.h"
#include "eval/monitor/window.h"

namespace pcid::eval {

enum class Predictor { kEnsemble, kHistory, kDirect, kVariableHorizon };
inline constexpr std::array<Predictor, 4> kRolloutPredictors = {
    Predictor::kEnsemble, Predictor::kHistory, Predictor::kDirect, Predictor::kVariableHorizon};
// "ensemble" | "history" | "direct" | "variable_horizon"
std::string_view PredictorName(Predictor p);
// The predictors a model set rolls out: every one, but the variable-horizon predictor only when
// it is fitted.
std::vector<Predictor> RolloutPredictors(const ModelSet& models);

// The predictors' input vectors (appendix A). `zi` and `ai` are the rows of z~_i and a~_i in z and
// a; the history input needs rows zi - H + 1 .. zi of z and ai - H .. ai of a.
void HistoryInput(const Eigen::Ref<const Eigen::MatrixXd>& z,
                  const Eigen::Ref<const Eigen::MatrixXd>& a, Eigen::Index zi, Eigen::Index ai,
                  int history, Eigen::Ref<Eigen::VectorXd> out);
// [z~_0, a~_0, .., a~_{K-1}] from row s of z and rows s .. s + K - 1 of a.
void DirectInput(const Eigen::Ref<const Eigen::MatrixXd>& z,
                 const Eigen::Ref<const Eigen::MatrixXd>& a, Eigen::Index s, int horizon,
                 Eigen::Ref<Eigen::VectorXd> out);

// A window with the recorded context the history predictor needs.
struct RolloutWindow {
  Window window;
  Eigen::MatrixXd z_before;  // (H - 1) x d_z: z~_{-H+1} .. z~_{-1}
  Eigen::MatrixXd a_before;  // H x d_a: a~_{-H} .. a~_{-1}
};

struct RolloutErrors {
  double ensemble = 0.0, history = 0.0, direct = 0.0;
  double variable_horizon = std::numeric_limits<double>::quiet_NaN();  // NaN when not fitted
  double& operator[](Predictor p);
};

class RolloutEvaluator {
 public:
  explicit RolloutEvaluator(std::shared_ptr<const ModelSet> models);
  // The predicted states z~_{0..K} ((K + 1) x d_z, z~_0 the recorded one).
  const Eigen::MatrixXd& Predict(const RolloutWindow& w, Predictor p);
  // RMSE_K of a prediction against the window's recorded states (eq. 20).
  static double Rmse(const Eigen::MatrixXd& predicted, const Window& recorded);
  RolloutErrors Evaluate(const RolloutWindow& w);

 private:
  void PredictEnsemble(const Window& w);
  void PredictHistory(const RolloutWindow& w);
  void PredictDirect(const Window& w);
  void PredictVariableHorizon(const Window& w);

  std::shared_ptr<const ModelSet> m_;
  std::vector<Predictor> predictors_;
  predictors::Mlp::Workspace ws_;
  Eigen::MatrixXd x_, y_, pred_, z_all_, a_all_;
  Eigen::RowVectorXd mean_;
};

}  // namespace pcid::eval
