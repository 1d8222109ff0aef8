#include "eval/protocol/training.h"

#include <cmath>
#include <stdexcept>

#include "eval/monitor/rollout.h"
#include "eval/protocol/interrupt.h"
#include "eval/protocol/simulation_scoring.h"
#include "predictors/causal_fit.h"
#include "stats/parallel.h"
#include "stats/random.h"

namespace pcid::eval {

predictors::MlpArchitecture Architecture(const PredictorOptions& p, int inputs, int outputs) {
  predictors::MlpArchitecture a;
  a.inputs = inputs;
  a.outputs = outputs;
  a.hidden = p.hidden;
  a.activation = *predictors::ParseActivation(p.activation);
  a.linear_skip = p.linear_skip;
  return a;
}

std::string PlantOffReason(const ProposalShape& shape, const PlantOptions& options) {
  if (options.mode == "off") return "plant.mode = \"off\"";
  if (PlantDims(shape) == 0) {
    return "commands (d_a = " + std::to_string(shape.command_dim) +
           ") are not position goals of the states (d_z = " + std::to_string(shape.state_dim) + ")";
  }
  return "";
}

namespace {

using stats::DeriveSeed;
using stats::Rng;
using stats::Tag;

const Episode& Pick(const std::vector<const Episode*>& pool, Rng& rng) {
  return *pool[static_cast<std::size_t>(rng.UniformInt(0, std::int64_t(pool.size()) - 1))];
}

// Training pairs of each network, drawn episode-uniformly, then index-uniformly.
using DataFn = void (*)(const std::vector<const Episode*>&, const ProposalShape&, std::int64_t,
                        Rng&, Eigen::MatrixXd&, Eigen::MatrixXd&);

void EnsembleData(const std::vector<const Episode*>& train, const ProposalShape& s, std::int64_t n,
                  Rng& rng, Eigen::MatrixXd& x, Eigen::MatrixXd& t) {
  x.resize(s.one_step_inputs(), n);
  t.resize(s.state_dim, n);
  for (std::int64_t k = 0; k < n; ++k) {
    const Episode& e = Pick(train, rng);
    const std::int64_t i = rng.UniformInt(0, e.frames() - 2);
    x.col(k).head(s.state_dim) = e.z.row(i).transpose();
    x.col(k).tail(s.command_dim) = e.a.row(i).transpose();
    t.col(k) = (e.z.row(i + 1) - e.z.row(i)).transpose();
  }
}

void HistoryData(const std::vector<const Episode*>& train, const ProposalShape& s, std::int64_t n,
                 Rng& rng, Eigen::MatrixXd& x, Eigen::MatrixXd& t) {
  x.resize(s.history_inputs(), n);
  t.resize(s.state_dim, n);
  for (std::int64_t k = 0; k < n; ++k) {
    const Episode& e = Pick(train, rng);
    const std::int64_t i = rng.UniformInt(s.history, e.frames() - 2);
    HistoryInput(e.z, e.a, i, i, s.history, x.col(k));
    t.col(k) = (e.z.row(i + 1) - e.z.row(i)).transpose();
  }
}

void DirectData(const std::vector<const Episode*>& train, const ProposalShape& s, std::int64_t n,
                Rng& rng, Eigen::MatrixXd& x, Eigen::MatrixXd& t) {
  x.resize(s.direct_inputs(), n);
  t.resize(s.direct_outputs(), n);
  for (std::int64_t k = 0; k < n; ++k) {
    const Episode& e = Pick(train, rng);
    const std::int64_t st = rng.UniformInt(0, e.frames() - s.states());
    DirectInput(e.z, e.a, st, s.horizon, x.col(k));
    for (int i = 0; i < s.horizon; ++i) {
      t.col(k).segment(s.state_dim * i, s.state_dim) =
          (e.z.row(st + i + 1) - e.z.row(st)).transpose();
    }
  }
}

// The direct predictor's horizon weights, rising linearly from 1.0 to 1.5 (section 4).
Eigen::VectorXd DirectWeights(const ProposalShape& s) {
  Eigen::VectorXd w(s.direct_outputs());
  for (int k = 0; k < s.horizon; ++k) {
    w.segment(s.state_dim * k, s.state_dim).setConstant(1.0 + 0.5 * k / double(s.horizon - 1));
  }
  return w;
}

struct NetTask {
  std::string name;  // 'ensemble' | 'history' | 'direct' | 'variable_horizon'
  int member = 0;
  const PredictorOptions* options = nullptr;
  int inputs = 0, outputs = 0;
  Eigen::VectorXd weights;
  DataFn data;
  NetModel* out = nullptr;
  bool horizon_causal = false;  // the variable-horizon predictor (predictors/causal_fit.h)
};

// Draws a network's training data and fits it with Ceres.
FitRecord FitNet(const NetTask& task, const RunOptions& o, const PreparedData& data, int slot,
                 const std::string& label, FitProgress* progress) {
  if (progress) progress->Start(slot, label);
  const auto member = static_cast<std::uint64_t>(task.member);
  Rng data_rng(DeriveSeed(o.seed, {Tag("train-data"), Tag(task.name.c_str()), member}));
  Eigen::MatrixXd x, t;
  task.data(data.TrainingPool(), data.shape, task.options->samples, data_rng, x, t);
  task.out->mlp = predictors::Mlp(Architecture(*task.options, task.inputs, task.outputs));
  predictors::FitOptions fo = task.options->fit;
  // A fit runs on one thread; a single-precision one shares its batches over the run's threads,
  // with a result that does not depend on their number.
  fo.num_threads = fo.single_precision ? o.num_threads : 1;
  FitRecord rec{task.name, task.member, {}};
  const std::uint64_t init =
      DeriveSeed(o.seed, {Tag("train-init"), Tag(task.name.c_str()), member});
  const predictors::IterationFn on_iteration = [&](int it, double cost) {
    if (progress) progress->Iteration(slot, it, cost);
    return !Interrupted();  // stop the fit on Ctrl-C
  };
  if (task.horizon_causal) {
    const predictors::HorizonLayout layout{data.shape.state_dim, data.shape.command_dim,
                                           data.shape.horizon};
    rec.summary = predictors::FitHorizonCausalMlp(task.out->mlp, layout, x, t, task.weights, fo,
                                                  init, task.out->theta, on_iteration);
  } else {
    rec.summary = predictors::FitMlp(task.out->mlp, x, t, task.weights, fo, init, task.out->theta,
                                     on_iteration);
  }
  ThrowIfInterrupted();
  if (progress) progress->Finish(slot, rec);
  return rec;
}

// Raw (unstandardized) train transition triples: the prepared episodes, de-standardized.
std::vector<predictors::PlantSample> PlantSamples(const PreparedData& data) {
  std::vector<predictors::PlantSample> samples;
  const int dp = PlantDims(data.shape);  // the coordinates the goals drive
  for (const Episode* e : data.train) {
    const Eigen::MatrixXd z = data.standardizer.RestoreStates(e->z).leftCols(dp);
    const Eigen::MatrixXd a = data.standardizer.RestoreCommands(e->a);
    for (Eigen::Index i = 1; i + 1 < e->frames(); ++i) {
      samples.push_back({z.row(i - 1).transpose(), z.row(i).transpose(), z.row(i + 1).transpose(),
                         a.row(i - 1).transpose(), a.row(i).transpose()});
    }
  }
  return samples;
}

// The plant's one-step residual RMS in standardized units: residuals divided coordinate-wise by
// (std + eps).
double StandardizedPlantRms(const std::vector<predictors::PlantSample>& samples,
                            const predictors::PlantFitResult& fit,
                            const predictors::PdPlantOptions& options, const Standardizer& s) {
  const auto d = static_cast<int>(samples.empty() ? 0 : samples.front().x.size());
  std::vector<predictors::PeriodMap<double>> maps;
  for (int c = 0; c < d; ++c) {
    const std::size_t g = fit.kp.size() == 1 ? 0 : static_cast<std::size_t>(c);
    maps.push_back(predictors::ComputePeriodMap<double>(fit.kp[g], fit.kv[g], options));
  }
  double ss = 0.0;
  Eigen::ArrayXd term(d);
  for (const auto& smp : samples) {
    for (int c = 0; c < d; ++c) {
      const double pred = predictors::PredictNextPosition<double, double>(
          maps[std::size_t(c)], smp.x_prev[c], smp.a_prev[c], smp.x[c], smp.a[c]);
      term[c] = (smp.x_next[c] - pred) / (s.z_std[c] + s.epsilon);
    }
    ss += term.square().sum();
  }
  return std::sqrt(ss / (static_cast<double>(d) * double(samples.size())));
}

FitRecord FitPlantStage(const RunOptions& o, const PreparedData& data, int slot,
                        FitProgress* progress, TrainingResult& result) {
  if (progress) progress->Start(slot, "plant");
  const std::vector<predictors::PlantSample> samples = PlantSamples(data);
  predictors::PlantFitOptions po = o.plant.fit;
  po.solver.num_threads = 1;
  result.plant = predictors::FitPlant(samples, po);
  result.plant_rms_standardized =
      StandardizedPlantRms(samples, result.plant, po.plant, data.standardizer);
  PlantModel& plant = result.models.plant;
  plant.kp = result.plant.kp;
  plant.kv = result.plant.kv;
  FitRecord rec;
  rec.predictor = "plant";
  rec.summary = result.plant.summary;
  if (progress) progress->Finish(slot, rec);
  return rec;
}

std::vector<NetTask> NetTasks(const RunOptions& o, const ProposalShape& s, ModelSet& m) {
  std::vector<NetTask> tasks;
  const int members = static_cast<int>(o.ensemble_members);
  m.ensemble.resize(static_cast<std::size_t>(members));
  for (int k = 0; k < members; ++k) {
    tasks.push_back({"ensemble",
                     k,
                     &o.ensemble,
                     s.one_step_inputs(),
                     s.state_dim,
                     {},
                     EnsembleData,
                     &m.ensemble[std::size_t(k)]});
  }
  tasks.push_back(
      {"history", 0, &o.history, s.history_inputs(), s.state_dim, {}, HistoryData, &m.history});
  tasks.push_back({"direct", 0, &o.direct, s.direct_inputs(), s.direct_outputs(), DirectWeights(s),
                   DirectData, &m.direct});
  if (o.consistency.enabled) {  // the same windows' pairs, every horizon weighted equally
    tasks.push_back({"variable_horizon",
                     0,
                     &o.variable_horizon,
                     s.direct_inputs(),
                     s.direct_outputs(),
                     {},
                     DirectData,
                     &m.consistency.net,
                     true});
  }
  return tasks;
}

// The order in which the fits start: the single networks (history, direct, variable_horizon),
// each a long fit, before the plant and the ensemble members, which are many short ones and fill
// the threads' ends, so that the stage's wall time is close to half its thread time. Each fit
// has its own seeds and slot, so the order changes no result.
std::vector<std::int64_t> LongestFirst(const std::vector<NetTask>& tasks, std::int64_t n_tasks) {
  std::vector<std::int64_t> order;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i].name != "ensemble") order.push_back(static_cast<std::int64_t>(i));
  }
  for (std::int64_t slot = 0; slot < n_tasks; ++slot) {
    const auto i = static_cast<std::size_t>(slot);
    if (i >= tasks.size() || tasks[i].name == "ensemble") order.push_back(slot);
  }
  return order;
}

}  // namespace

TrainingResult TrainModels(const RunOptions& o, const PreparedData& data, const FittedNets& done,
                           FitProgress* progress, const NetFittedFn& on_fitted) {
  TrainingResult result;
  ModelSet& m = result.models;
  m.shape = data.shape;
  m.standardizer = data.standardizer;
  m.scales = data.scales;
  m.lambda = o.channels.lambda;
  m.trigger_score = o.trigger.score;
  m.plant.options = o.plant.fit.plant;
  m.plant.off_reason = PlantOffReason(data.shape, o.plant);
  m.plant.enabled = m.plant.off_reason.empty();
  m.physics.off_reason = PhysicsOffReason(data.shape, o.physics);
  m.physics.enabled = m.physics.off_reason.empty();
  m.limits = o.limits;
  std::string error;
  if (!m.limits.IsValid(data.shape.state_dim, data.shape.command_dim, &error)) {
    throw std::invalid_argument(error + " (d_z = " + std::to_string(data.shape.state_dim) +
                                ", d_a = " + std::to_string(data.shape.command_dim) + ")");
  }
  m.consistency.enabled = o.consistency.enabled;
  for (const std::vector<int>& split : o.consistency.splits) {
    if (o.consistency.enabled) m.consistency.splits.push_back({split[0], split[1]});
  }

  std::vector<NetTask> tasks = NetTasks(o, data.shape, m);
  const int members = static_cast<int>(o.ensemble_members);
  // Slots: the networks in task order, then the plant.
  const auto n_tasks = static_cast<std::int64_t>(tasks.size()) + (m.plant.enabled ? 1 : 0);
  std::vector<std::optional<FitRecord>> records(static_cast<std::size_t>(n_tasks));
  const std::vector<std::int64_t> order = LongestFirst(tasks, n_tasks);
  stats::ParallelFor(n_tasks, o.num_threads, [&](std::int64_t k) {
    const std::int64_t slot = order[static_cast<std::size_t>(k)];
    const auto i = static_cast<std::size_t>(slot);
    if (i == tasks.size()) {
      records[i] = FitPlantStage(o, data, static_cast<int>(slot), progress, result);
      return;
    }
    const NetTask& task = tasks[i];
    if (const auto it = done.find({task.name, task.member}); it != done.end()) {
      *task.out = it->second;
      return;
    }
    const std::string label =
        members > 1 && task.name == "ensemble"
            ? task.name + " " + std::to_string(task.member + 1) + "/" + std::to_string(members)
            : task.name;
    records[i] = FitNet(task, o, data, static_cast<int>(slot), label, progress);
    if (on_fitted) on_fitted(*records[i], *task.out);
  });
  for (auto& r : records) {
    if (r) result.fits.push_back(std::move(*r));
  }
  return result;
}

db::FitRow ToFitRow(std::int64_t run, const FitRecord& f) {
  return {run,
          f.predictor,
          f.member,
          f.summary.minimizer,
          f.summary.iterations,
          f.summary.initial_cost,
          f.summary.final_cost,
          f.summary.termination,
          f.summary.seconds,
          f.summary.num_residuals,
          f.summary.num_parameters,
          f.summary.message};
}

}  // namespace pcid::eval
