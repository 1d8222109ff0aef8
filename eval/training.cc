#include "eval/training.h"

#include <cmath>
#include <mutex>

#include "eval/interrupt.h"
#include "eval/parallel.h"
#include "eval/random.h"

namespace pcid::eval {

predictors::MlpArchitecture Architecture(const PredictorConfig& p, int inputs, int outputs) {
  predictors::MlpArchitecture a;
  a.inputs = inputs;
  a.outputs = outputs;
  a.hidden = p.hidden;
  a.activation = *predictors::ParseActivation(p.activation);
  a.linear_skip = p.linear_skip;
  return a;
}

namespace {

const Episode& Pick(const std::vector<const Episode*>& pool, Rng& rng) {
  return *pool[static_cast<std::size_t>(rng.UniformInt(0, std::int64_t(pool.size()) - 1))];
}

void EnsembleData(const std::vector<const Episode*>& train, std::int64_t n, Rng& rng,
                  Eigen::MatrixXd& x, Eigen::MatrixXd& t) {
  x.resize(4, n);
  t.resize(2, n);
  for (std::int64_t k = 0; k < n; ++k) {
    const Episode& e = Pick(train, rng);
    const std::int64_t i = rng.UniformInt(0, e.frames() - 2);
    x.col(k) << e.z.row(i).transpose(), e.a.row(i).transpose();
    t.col(k) = (e.z.row(i + 1) - e.z.row(i)).transpose();
  }
}

void HistoryData(const std::vector<const Episode*>& train, std::int64_t n, Rng& rng,
                 Eigen::MatrixXd& x, Eigen::MatrixXd& t) {
  x.resize(kHistoryInputs, n);
  t.resize(2, n);
  for (std::int64_t k = 0; k < n; ++k) {
    const Episode& e = Pick(train, rng);
    const std::int64_t i = rng.UniformInt(kHistory, e.frames() - 2);
    for (int h = 0; h < kHistory; ++h) {
      x.col(k).segment<2>(2 * h) = e.z.row(i - kHistory + 1 + h).transpose();
      x.col(k).segment<2>(2 * kHistory + 2 * h) = e.a.row(i - kHistory + h).transpose();
    }
    x.col(k).segment<2>(4 * kHistory) = e.a.row(i).transpose();
    t.col(k) = (e.z.row(i + 1) - e.z.row(i)).transpose();
  }
}

void DirectData(const std::vector<const Episode*>& train, std::int64_t n, Rng& rng,
                Eigen::MatrixXd& x, Eigen::MatrixXd& t) {
  x.resize(kDirectInputs, n);
  t.resize(kDirectOutputs, n);
  for (std::int64_t k = 0; k < n; ++k) {
    const Episode& e = Pick(train, rng);
    const std::int64_t s = rng.UniformInt(0, e.frames() - (kHorizon + 1));
    x.col(k).head<2>() = e.z.row(s).transpose();
    for (int i = 0; i < kHorizon; ++i) {
      x.col(k).segment<2>(2 + 2 * i) = e.a.row(s + i).transpose();
      t.col(k).segment<2>(2 * i) = (e.z.row(s + i + 1) - e.z.row(s)).transpose();
    }
  }
}

}  // namespace

TrainingResult TrainModels(const Config& config, const PreparedData& data, FitProgress* progress) {
  TrainingResult result;
  ModelSet& m = result.models;
  m.standardizer = data.standardizer;
  m.scales = data.scales;
  m.lambda = config.channels.lambda;
  m.trigger_score = config.trigger.score;
  m.plant_options = config.plant.plant;

  const int members = static_cast<int>(config.ensemble_members);
  // Task slots: 0..M-1 ensemble members, M history, M+1 direct, M+2 plant.
  const int n_tasks = members + 3;
  m.ensemble.resize(static_cast<std::size_t>(members));
  result.fits.resize(static_cast<std::size_t>(n_tasks));
  const std::uint64_t seed = config.seed;

  auto fit_net = [&](int slot, const std::string& name, int member, const PredictorConfig& pc,
                     int inputs, int outputs, const Eigen::VectorXd& weights,
                     void (*make)(const std::vector<const Episode*>&, std::int64_t, Rng&,
                                  Eigen::MatrixXd&, Eigen::MatrixXd&),
                     NetModel& out) {
    const std::string label =
        members > 1 && name == "ensemble"
            ? name + " " + std::to_string(member + 1) + "/" + std::to_string(members)
            : name;
    if (progress) progress->Start(slot, label);
    Rng data_rng(DeriveSeed(
        seed, {Tag("train-data"), Tag(name.c_str()), static_cast<std::uint64_t>(member)}));
    Eigen::MatrixXd x, t;
    make(data.train, pc.samples, data_rng, x, t);
    out.mlp = predictors::Mlp(Architecture(pc, inputs, outputs));
    predictors::FitOptions fo = pc.fit;
    fo.num_threads = 1;
    FitRecord rec;
    rec.predictor = name;
    rec.member = member;
    rec.summary = predictors::FitMlp(out.mlp, x, t, weights, fo,
                                     DeriveSeed(seed, {Tag("train-init"), Tag(name.c_str()),
                                                       static_cast<std::uint64_t>(member)}),
                                     out.theta, [&](int it, double cost) {
                                       if (progress) progress->Iteration(slot, it, cost);
                                       return !Interrupted();  // stop the fit on Ctrl-C
                                     });
    ThrowIfInterrupted();
    result.fits[static_cast<std::size_t>(slot)] = rec;
    if (progress) progress->Finish(slot, rec);
  };

  Eigen::VectorXd direct_weights(kDirectOutputs);
  for (int k = 0; k < kHorizon; ++k) {
    direct_weights.segment<2>(2 * k).setConstant(1.0 + 0.5 * k / double(kHorizon - 1));
  }

  ParallelFor(n_tasks, config.num_threads, [&](std::int64_t task) {
    const int slot = static_cast<int>(task);
    if (slot < members) {
      fit_net(slot, "ensemble", slot, config.ensemble, 4, 2, Eigen::VectorXd(), EnsembleData,
              m.ensemble[static_cast<std::size_t>(slot)]);
    } else if (slot == members) {
      fit_net(slot, "history", 0, config.history, kHistoryInputs, 2, Eigen::VectorXd(), HistoryData,
              m.history);
    } else if (slot == members + 1) {
      fit_net(slot, "direct", 0, config.direct, kDirectInputs, kDirectOutputs, direct_weights,
              DirectData, m.direct);
    } else {
      if (progress) progress->Start(slot, "plant");
      // Raw (unstandardized) train transitions: de-standardize the prepared episodes.
      const Standardizer& s = data.standardizer;
      std::vector<predictors::PlantSample> samples;
      for (const Episode* e : data.train) {
        const Trajectory z =
            (e->z.array().rowwise() * (s.z_std.array() + s.epsilon)).rowwise() + s.z_mean.array();
        const Trajectory a =
            (e->a.array().rowwise() * (s.a_std.array() + s.epsilon)).rowwise() + s.a_mean.array();
        for (Eigen::Index i = 1; i + 1 < e->frames(); ++i) {
          samples.push_back({z.row(i - 1).transpose(), z.row(i).transpose(),
                             z.row(i + 1).transpose(), a.row(i - 1).transpose(),
                             a.row(i).transpose()});
        }
      }
      predictors::PlantFitOptions po = config.plant;
      po.num_threads = 1;
      result.plant = predictors::FitPlant(samples, po);
      // RMS in standardized units: residuals divided coordinate-wise by (std + eps).
      const predictors::PeriodMap<double> pm =
          predictors::ComputePeriodMap<double>(result.plant.kp, result.plant.kv, po.plant);
      double ss = 0.0;
      for (const auto& smp : samples) {
        const Eigen::Array2d pred = predictors::PredictNextPosition<double, Eigen::Array2d>(
            pm, smp.x_prev.array(), smp.a_prev.array(), smp.x.array(), smp.a.array());
        ss += ((smp.x_next.array() - pred) / (s.z_std.transpose().array() + s.epsilon))
                  .square()
                  .sum();
      }
      result.plant_rms_standardized = std::sqrt(ss / (2.0 * double(samples.size())));
      m.plant_kp = result.plant.kp;
      m.plant_kv = result.plant.kv;
      FitRecord rec;
      rec.predictor = "plant";
      rec.summary.minimizer = "levenberg_marquardt";
      rec.summary.iterations = result.plant.iterations;
      rec.summary.initial_cost = result.plant.initial_cost;
      rec.summary.final_cost = result.plant.final_cost;
      rec.summary.termination = result.plant.termination;
      rec.summary.seconds = result.plant.seconds;
      rec.summary.num_residuals = result.plant.num_residuals;
      rec.summary.num_parameters = 2;
      result.fits[static_cast<std::size_t>(slot)] = rec;
      if (progress) progress->Finish(slot, rec);
    }
  });
  return result;
}

}  // namespace pcid::eval
