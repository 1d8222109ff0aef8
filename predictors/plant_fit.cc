#include "predictors/plant_fit.h"

#include <ceres/ceres.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

namespace pcid::predictors {
namespace {

// Residual of one transition triple, two coordinates:
//   r = x_{t+1} - x^_{t+1}(x_{t-1}, a_{t-1}, x_t, a_t; k_p, k_v)   (two-sample form above).
// Parameter blocks: k_p (1), k_v (1).
struct PlantTripleResidual {
  PlantTripleResidual(const PlantSample& s, const PdPlantOptions& o) : s_(s), o_(o) {}
  template <typename T>
  bool operator()(const T* kp, const T* kv, T* r) const {
    const PeriodMap<T> m = ComputePeriodMap<T>(kp[0], kv[0], o_);
    for (int c = 0; c < 2; ++c) {
      r[c] = T(s_.x_next[c]) -
             PredictNextPosition<T, T>(m, T(s_.x_prev[c]), T(s_.a_prev[c]), T(s_.x[c]), T(s_.a[c]));
    }
    return true;
  }
  PlantSample s_;
  PdPlantOptions o_;
};

}  // namespace

PlantFitResult FitPlant(const std::vector<PlantSample>& samples, const PlantFitOptions& options) {
  if (samples.size() < 2) throw std::invalid_argument("FitPlant: need at least two samples");
  const auto t0 = std::chrono::steady_clock::now();
  PlantFitResult out;
  double kp = options.kp_init, kv = options.kv_init;
  ceres::Problem problem;
  for (const PlantSample& s : samples) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlantTripleResidual, 2, 1, 1>(
                                 new PlantTripleResidual(s, options.plant)),
                             nullptr, &kp, &kv);
  }
  problem.SetParameterLowerBound(&kp, 0, 1e-6);
  problem.SetParameterLowerBound(&kv, 0, 0.0);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-16;
  so.gradient_tolerance = 1e-20;
  so.parameter_tolerance = 1e-14;
  so.num_threads = options.num_threads;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.kp = kp;
  out.kv = kv;
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.termination = ceres::TerminationTypeToString(summary.termination_type);
  out.num_residuals = summary.num_residuals;
  out.rms = std::sqrt(2.0 * summary.final_cost / static_cast<double>(summary.num_residuals));

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = options.num_threads;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{&kp, &kp}, {&kv, &kv}};
  if (cov.Compute(blocks, &problem)) {
    double ckp = 0, ckv = 0;
    cov.GetCovarianceBlock(&kp, &kp, &ckp);
    cov.GetCovarianceBlock(&kv, &kv, &ckv);
    const double s2 =
        2.0 * summary.final_cost / std::max<double>(1.0, double(summary.num_residuals) - 2.0);
    out.kp_se = std::sqrt(ckp * s2);
    out.kv_se = std::sqrt(ckv * s2);
  } else {
    out.kp_se = out.kv_se = std::nan("");
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace pcid::predictors
