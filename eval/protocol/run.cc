#include "eval/protocol/run.h"

#include <mutex>
#include <set>
#include <stdexcept>

#include "db/queries.h"
#include "db/run_lifecycle.h"
#include "db/schema.h"
#include "db/vocabulary.h"
#include "eval/monitor/channel_catalogue.h"
#include "eval/monitor/channels.h"
#include "eval/monitor/simulation.h"
#include "eval/protocol/channel_rows.h"
#include "eval/protocol/closed_loop_metrics.h"
#include "eval/protocol/closed_loop_stage.h"
#include "eval/protocol/crash_point.h"
#include "eval/protocol/evaluation.h"
#include "eval/protocol/interrupt.h"
#include "eval/protocol/interval_writer.h"
#include "eval/protocol/metrics_writer.h"
#include "eval/protocol/prepare.h"
#include "eval/protocol/sampling.h"
#include "eval/protocol/scoring.h"
#include "eval/protocol/simulation_scoring.h"
#include "pcid_version.h"
#include "stats/random.h"
#include "stats/summary.h"

namespace pcid::eval {
namespace {

void Progress(const RunIo& io, const std::string& stage, std::int64_t done, std::int64_t total) {
  if (io.progress) io.progress(stage, done, total);
}

bool Done(const std::set<std::string>& stages, std::string_view stage) {
  return stages.count(std::string(stage)) > 0;
}

// Commits `write` and the stage's record together, with the stage's crash point just before the
// commit.
template <typename Write>
void CommitStage(const RunIo& io, std::string_view stage, Write&& write) {
  db::Transaction tx(io.store);
  write();
  db::MarkStage(io.store, io.run_id, std::string(stage));
  CrashPoint(stage);
  tx.Commit();
}

// ---- prepare --------------------------------------------------------------------------------

void WriteChannelCatalogue(const RunIo& io, const ModelSet& shape_only) {
  std::int64_t position = 0;
  for (ChannelId id : ActiveChannels(shape_only)) {
    io.store.InsertChannel(io.run_id, CatalogueChannelRow(id, position++));
  }
}

void WritePrepared(const RunIo& io, const Dataset& data, const PreparedData& p,
                   const RunOptions& o) {
  db::ResultsStore& store = io.store;
  const std::int64_t run = io.run_id;
  const Standardizer& s = p.standardizer;
  for (Eigen::Index k = 0; k < s.z_mean.size(); ++k) {
    const std::string i = std::to_string(k);
    store.SetParam(run, std::string(db::param::kStateMeanPrefix) + i, s.z_mean[k]);
    store.SetParam(run, std::string(db::param::kStateStdPrefix) + i, s.z_std[k]);
  }
  for (Eigen::Index k = 0; k < s.a_mean.size(); ++k) {
    const std::string i = std::to_string(k);
    store.SetParam(run, std::string(db::param::kCommandMeanPrefix) + i, s.a_mean[k]);
    store.SetParam(run, std::string(db::param::kCommandStdPrefix) + i, s.a_std[k]);
  }
  store.SetParam(run, std::string(db::param::kEpsilon), s.epsilon);
  for (int k = 0; k < 3; ++k) store.SetParam(run, "c_z" + std::to_string(k + 1), p.scales.cz[k]);
  for (int k = 0; k < 2; ++k) store.SetParam(run, "c_a" + std::to_string(k + 1), p.scales.ca[k]);
  store.SetParam(run, "eta_pair", p.scales.eta);
  store.SetParam(run, "frames_read", static_cast<double>(data.frames_read));
  store.SetParam(run, "episodes_read", static_cast<double>(data.episodes_read));
  store.SetParam(run, "episodes_dropped_short", static_cast<double>(data.episodes_dropped_short));
  if (!data.pictures_not_read.empty()) {
    store.SetTextParam(run, std::string(db::param::kPicturesNotRead), data.pictures_not_read);
  }
  store.SetParam(run, "episodes_train", static_cast<double>(p.train.size()));
  store.SetParam(run, "episodes_calibration", static_cast<double>(p.calibration.size()));
  store.SetParam(run, "episodes_test", static_cast<double>(p.test.size()));
  store.SetParam(run, std::string(db::param::kHorizon), p.shape.horizon);
  if (p.shape != ProposalShape{2, 2, 32, 4}) {  // PushT's shape is implied; others are recorded
    store.SetParam(run, std::string(db::param::kStateDim), p.shape.state_dim);
    store.SetParam(run, "command_dim", p.shape.command_dim);
    store.SetParam(run, "history", p.shape.history);
  }
  // The replication switches, so that reports can show which reading of the paper a run took.
  const std::pair<const char*, const char*> compat[] = {
      {"compat_scale_differences", ScaleDifferencesToString(o.compat.scale_differences)},
      {"compat_training_transitions", TrainingTransitionsToString(o.compat.training_transitions)},
      {"compat_command_frames", CommandFramesToString(o.compat.command_frames)},
      {"compat_delay_rounding", DelayRoundingToString(o.compat.delay_rounding)},
      {"compat_rerun_delay_start", RerunDelayStartToString(o.compat.rerun_delay_start)}};
  for (const auto& [name, value] : compat) store.SetTextParam(run, name, value);
  const std::string off = PlantOffReason(p.shape, o.plant);
  if (!off.empty()) store.SetTextParam(run, std::string(db::param::kPlantOffReason), off);
  const std::string physics_off = PhysicsOffReason(p.shape, o.physics);
  if (!physics_off.empty()) store.SetTextParam(run, "physics_off_reason", physics_off);
  for (std::size_t i = 0; i < data.episodes.size(); ++i) {
    store.InsertEpisode(run, data.episodes[i].id, p.split[i], data.episodes[i].frames());
  }
  ModelSet shape_only;
  shape_only.shape = p.shape;
  shape_only.plant.enabled = off.empty();
  shape_only.consistency.enabled = o.consistency.enabled;
  shape_only.physics.enabled = physics_off.empty();
  WriteChannelCatalogue(io, shape_only);
}

PreparedData PrepareStage(const RunOptions& o, const Dataset& data, const RunIo& io,
                          const std::set<std::string>& done) {
  Progress(io, "prepare", 0, 1);
  PreparedData p = PrepareData(data, o);
  if (!Done(done, db::stage::kPrepare)) {
    CommitStage(io, db::stage::kPrepare, [&] { WritePrepared(io, data, p, o); });
  }
  Progress(io, "prepare", 1, 1);
  return p;
}

// ---- fit ------------------------------------------------------------------------------------

FittedNets StoredNets(const RunIo& io) {
  FittedNets nets;
  for (const db::FittedModelRow& r : io.store.FittedModels(io.run_id)) {
    NetModel n{predictors::Mlp(ParseArchitectureJson(r.architecture)), r.theta};
    if (static_cast<int>(n.theta.size()) != n.mlp.num_parameters()) {
      throw std::runtime_error("run " + std::to_string(io.run_id) + ": stored " + r.predictor +
                               " network has the wrong number of parameters");
    }
    nets[{r.predictor, static_cast<int>(r.member)}] = std::move(n);
  }
  return nets;
}

void WritePlantParams(const RunIo& io, const TrainingResult& t, std::int64_t members) {
  db::ResultsStore& store = io.store;
  const std::int64_t run = io.run_id;
  if (t.models.plant.enabled) {
    const predictors::PlantFitResult& f = t.plant;
    if (f.kp.size() == 1) {
      store.SetParam(run, "plant_kp", f.kp[0]);
      store.SetParam(run, "plant_kv", f.kv[0]);
      store.SetParam(run, "plant_kp_se", f.kp_se[0]);
      store.SetParam(run, "plant_kv_se", f.kv_se[0]);
    } else {
      for (std::size_t c = 0; c < f.kp.size(); ++c) {
        const std::string i = std::to_string(c);
        store.SetParam(run, "plant_kp_" + i, f.kp[c]);
        store.SetParam(run, "plant_kv_" + i, f.kv[c]);
        store.SetParam(run, "plant_kp_se_" + i, f.kp_se[c]);
        store.SetParam(run, "plant_kv_se_" + i, f.kv_se[c]);
      }
    }
    store.SetParam(run, "plant_rms", t.plant_rms_standardized);
    store.SetParam(run, "plant_rms_raw", f.rms);
  }
  store.SetParam(run, "ensemble_members", static_cast<double>(members));
  store.SetParam(run, "lambda", t.models.lambda);
}

TrainingResult FitStage(const RunOptions& o, const PreparedData& p, const RunIo& io,
                        const std::set<std::string>& done) {
  ThrowIfInterrupted();
  Progress(io, "fit", 0, 1);
  const FittedNets stored = StoredNets(io);
  std::mutex db_mutex;  // networks finish on worker threads
  int stored_now = 0;
  TrainingResult t = TrainModels(o, p, stored, io.fits, [&](const FitRecord& f, const NetModel& n) {
    std::lock_guard<std::mutex> lock(db_mutex);
    db::Transaction tx(io.store);
    io.store.InsertFit(ToFitRow(io.run_id, f));
    io.store.InsertFittedModel(
        io.run_id, {f.predictor, f.member, ArchitectureJson(n.mlp.architecture()), n.theta});
    tx.Commit();
    CrashPoint("fit:" + std::to_string(++stored_now));
  });
  if (!Done(done, db::stage::kFit)) {
    CommitStage(io, db::stage::kFit, [&] {
      for (const FitRecord& f : t.fits) {
        if (f.predictor == "plant") io.store.InsertFit(ToFitRow(io.run_id, f));
      }
      WritePlantParams(io, t, o.ensemble_members);
    });
  }
  Progress(io, "fit", 1, 1);
  return t;
}

// ---- score ----------------------------------------------------------------------------------

db::WindowRow ToRow(std::int64_t run, const Window& w, std::string_view role) {
  db::WindowRow row;
  row.run_id = run;
  row.role = std::string(role);
  row.episode = w.episode;
  row.start = w.start;
  row.states_json = MatrixJson(w.z);
  row.commands_json = MatrixJson(w.a);
  return row;
}

// run_params names of d_sim's tolerances tol_g (pusher px, block px, block rad).
constexpr const std::array<std::string_view, 3>& kSimToleranceNames = db::kSimTolerances;

// run_params name of split (h, k)'s tolerance eps_{h,k}.
std::string ConsistencyParam(const ConsistencySplit& s) {
  return "consistency_eps_" + std::to_string(s.h) + "_" + std::to_string(s.k);
}

// Writes the windows and their scores, a channel at a time (each channel's rows are one range of
// score_values); returns the windows' ids, in order.
std::vector<std::int64_t> WriteScoredWindows(const RunIo& io, const ModelSet& models,
                                             const std::vector<PendingWindow>& pending,
                                             const std::vector<WindowScores>& scores) {
  std::vector<std::int64_t> ids(pending.size(), 0);
  for (std::size_t i = 0; i < pending.size(); ++i) {
    const PendingWindow& pw = pending[i];
    db::WindowRow row = ToRow(io.run_id, pw.window, pw.role);
    row.family = pw.family;
    row.rho = pw.rho;
    row.source = pw.source;
    if (pw.base_index >= 0) row.base_window_id = ids[static_cast<std::size_t>(pw.base_index)];
    ids[i] = io.store.InsertWindow(row);
  }
  std::vector<double> values(pending.size());
  for (ChannelId ch : ActiveChannels(models)) {
    const std::int64_t no = io.store.ScoreChannel(io.run_id, std::string(Info(ch).name));
    for (std::size_t i = 0; i < pending.size(); ++i) values[i] = scores[i][ch];
    io.store.InsertScores(io.run_id, no, ids, values);
  }
  return ids;
}

// The simulated states of the drawn windows (simulated_windows), for the report's pictures.
void WriteSimulations(const RunIo& io, const std::vector<std::size_t>& drawn,
                      const std::vector<Eigen::MatrixXd>& simulated,
                      const std::vector<std::int64_t>& ids) {
  for (std::size_t k = 0; k < simulated.size(); ++k) {
    if (simulated[k].size() > 0)
      io.store.InsertSimulatedWindow(ids[drawn[k]], MatrixJson(simulated[k]));
  }
}

// PushT's full state: the mean rollout RMSE_K of each predictor per coordinate group (pusher x, y;
// block x, y; block angle), in standardized units, as run_params rollout_rmse_mean_<p>_<group>.
void WriteGroupRollouts(const RunIo& io, const ModelSet& models,
                        const std::vector<RolloutWindow>& windows,
                        const std::vector<PendingWindow>& predicted) {
  if (models.shape.state_dim != 5 || windows.empty()) return;
  const std::pair<const char*, std::pair<int, int>> groups[] = {
      {"pusher", {0, 2}}, {"block", {2, 2}}, {"angle", {4, 1}}};
  const Eigen::Index K = models.shape.horizon;
  const std::vector<Predictor> predictors = RolloutPredictors(models);
  for (std::size_t k = 0; k < predictors.size(); ++k) {
    for (const auto& [name, cols] : groups) {
      std::vector<double> rmse(windows.size());
      for (std::size_t i = 0; i < windows.size(); ++i) {
        const Eigen::MatrixXd& pred = predicted[k * windows.size() + i].window.z;
        const Eigen::MatrixXd& rec = windows[i].window.z;
        rmse[i] = std::sqrt((pred.bottomRows(K).middleCols(cols.first, cols.second) -
                             rec.bottomRows(K).middleCols(cols.first, cols.second))
                                .squaredNorm() /
                            double(cols.second * K));
      }
      io.store.SetParam(io.run_id,
                        std::string(db::param::kRolloutRmseMeanPrefix) +
                            std::string(PredictorName(predictors[k])) + "_" + name,
                        stats::Summarize(rmse).mean);
    }
  }
}

void WriteRollouts(const RunIo& io, const ModelSet& models,
                   const std::vector<RolloutWindow>& windows, std::vector<RolloutErrors>& errors) {
  const std::vector<Predictor> predictors = RolloutPredictors(models);
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const std::int64_t id =
        io.store.InsertWindow(ToRow(io.run_id, windows[i].window, db::role::kRollout));
    for (Predictor p : predictors) {
      io.store.InsertRollout(io.run_id, std::string(PredictorName(p)), id, errors[i][p]);
    }
  }
  for (Predictor p : predictors) {
    const std::string name(PredictorName(p));
    const stats::Summary r = stats::Summarize(db::RolloutRmses(io.store, io.run_id, name));
    if (r.n > 1) {
      io.store.SetParam(io.run_id, std::string(db::param::kRolloutRmseMeanPrefix) + name, r.mean);
      io.store.SetParam(io.run_id, std::string(db::param::kRolloutRmseStdPrefix) + name, r.sd);
    }
  }
}

void WriteCalibration(const RunIo& io, const ModelSet& models, const Calibration& c,
                      double trigger_level) {
  db::ResultsStore& store = io.store;
  store.SetParam(io.run_id, std::string(db::param::kCSr), c.c_sr);
  store.SetParam(io.run_id, std::string(db::param::kTauK), static_cast<double>(c.k));
  store.SetParam(io.run_id, std::string(db::param::kTauB), static_cast<double>(c.B));
  store.SetParam(io.run_id, std::string(db::param::kTriggerLevel), trigger_level);
  for (const auto& [ch, value] : c.tau) {
    const std::string name(Info(ch).name);
    store.SetParam(io.run_id, db::param::Tau(name), value);
    store.SetParam(io.run_id, db::param::TauK(name), static_cast<double>(c.k));
    store.SetParam(io.run_id, db::param::TauB(name), static_cast<double>(c.B));
  }
  store.SetParam(io.run_id, std::string(db::param::kTau),
                 c.tau.at(*ChannelByName(models.trigger_score)));
  store.SetTextParam(io.run_id, std::string(db::param::kTriggerScore), models.trigger_score);
  for (std::size_t q = 0; q < c.consistency.size(); ++q) {
    store.SetParam(io.run_id, ConsistencyParam(models.consistency.splits[q]), c.consistency[q]);
  }
  for (std::size_t g = 0; g < kSimToleranceNames.size(); ++g) {
    if (!std::isnan(c.sim_tolerance[g])) {
      store.SetParam(io.run_id, std::string(kSimToleranceNames[g]), c.sim_tolerance[g]);
    }
  }
}

// The calibration a committed score stage stored, back into the model set.
void ReadCalibration(const RunIo& io, ModelSet& models) {
  models.c_sr = *io.store.Param(io.run_id, std::string(db::param::kCSr));
  models.tau = *io.store.Param(io.run_id, std::string(db::param::kTau));
  for (std::size_t g = 0; g < kSimToleranceNames.size(); ++g) {
    const std::optional<double> t = io.store.Param(io.run_id, std::string(kSimToleranceNames[g]));
    if (t) models.physics.tolerance[g] = *t;
  }
  models.consistency.tolerance.clear();
  for (const ConsistencySplit& s : models.consistency.splits) {
    const std::optional<double> eps = io.store.Param(io.run_id, ConsistencyParam(s));
    if (!eps) {
      throw std::runtime_error("run " + std::to_string(io.run_id) + ": no stored " +
                               ConsistencyParam(s) + " to resume with");
    }
    models.consistency.tolerance.push_back(*eps);
  }
}

// Samples, scores and calibrates, rolls the predictors out and scores their rollouts (the audit),
// then writes everything in one transaction: the scored windows, the rollout windows, the
// predicted windows (in that order, so window ids do not depend on the audit) and the
// calibration. Sets c_sr, the consistency tolerances and tau in `models`.
void ScoreStage(const RunOptions& o, const PreparedData& p, ModelSet& models, const RunIo& io,
                const std::set<std::string>& done, RunSummary& summary) {
  if (Done(done, db::stage::kScore)) {  // calibrated earlier: read it back
    ReadCalibration(io, models);
    return;
  }
  const std::vector<PendingWindow> pending = SampleScoredWindows(o, p);
  const auto shared = std::make_shared<const ModelSet>(models);
  CalibrationValues values;
  std::vector<WindowScores> scores =
      ScoreWindows(shared, pending, o.num_threads, io.progress, values);
  SimulationContext simulation;
  const std::vector<std::size_t> drawn = DrawnWindows(pending);
  std::vector<Eigen::MatrixXd> simulated, simulated_predicted;
  if (models.physics.enabled) {
    Progress(io, "simulate windows", 0, 1);
    simulation = PrepareSimulation(p, o.physics, o.num_threads);
    SimulateWindows(simulation, pending, o.num_threads, scores, drawn, &simulated);
    Progress(io, "simulate windows", 1, 1);
  }
  const Calibration c = Calibrate(o, models, pending, values, scores);
  models.c_sr = c.c_sr;
  models.consistency.tolerance = c.consistency;
  models.physics.tolerance = c.sim_tolerance;
  models.tau = c.tau.at(*ChannelByName(models.trigger_score));
  const std::vector<RolloutWindow> rollout_windows = SampleRolloutWindows(o, p);
  RolloutResults rollouts = EvaluateRollouts(shared, rollout_windows, o.num_threads);
  std::vector<WindowScores> predicted =
      ScoreCalibrated(std::make_shared<const ModelSet>(models), rollouts.predicted, o.num_threads);
  const std::vector<std::size_t> drawn_predicted = DrawnWindows(rollouts.predicted);
  if (models.physics.enabled) {  // the audit with physics: the forecasts against the simulation
    SimulateWindows(simulation, rollouts.predicted, o.num_threads, predicted, drawn_predicted,
                    &simulated_predicted);
    for (WindowScores& s : predicted) SetSimulationReference(models.physics.tolerance, s);
  }
  ThrowIfInterrupted();
  CommitStage(io, db::stage::kScore, [&] {
    const std::vector<std::int64_t> ids = WriteScoredWindows(io, models, pending, scores);
    WriteRollouts(io, models, rollout_windows, rollouts.errors);
    WriteGroupRollouts(io, models, rollout_windows, rollouts.predicted);
    const std::vector<std::int64_t> predicted_ids =
        WriteScoredWindows(io, models, rollouts.predicted, predicted);
    summary.score_rows = static_cast<std::int64_t>(ids.size() + predicted_ids.size()) *
                         static_cast<std::int64_t>(ActiveChannels(models).size());
    WriteSimulations(io, drawn, simulated, ids);
    WriteSimulations(io, drawn_predicted, simulated_predicted, predicted_ids);
    WriteCalibration(io, models, c, o.trigger.level);
    if (models.physics.enabled) {
      io.store.SetParam(io.run_id, "physics_seeded_episodes", double(simulation.seeded_episodes));
    }
  });
  summary.windows = static_cast<std::int64_t>(pending.size() + rollout_windows.size() +
                                              rollouts.predicted.size());
}

// ---- metrics and intervals ------------------------------------------------------------------

enum class Part { kMetrics, kIntervals, kClosedLoop };

// One part of every channel's evaluation (evaluation.h), as its stage writes it.
void Evaluate(const RunOptions& o, const RunIo& io, Part part) {
  ChannelEvaluation what;
  what.metrics = part == Part::kMetrics;
  what.intervals = part == Part::kIntervals;
  what.closed_loop = part == Part::kClosedLoop;
  EvaluateChannels(io.store, io.run_id, o, what);
}

void MetricsStage(const RunOptions& o, const RunIo& io, const std::set<std::string>& done) {
  ThrowIfInterrupted();
  Progress(io, "metrics", 0, 1);
  if (!Done(done, db::stage::kMetrics)) {
    CommitStage(io, db::stage::kMetrics, [&] { Evaluate(o, io, Part::kMetrics); });
  }
  Progress(io, "metrics", 1, 1);
}

void IntervalsStage(const RunOptions& o, const RunIo& io, const std::set<std::string>& done) {
  ThrowIfInterrupted();
  Progress(io, "intervals", 0, 1);
  if (!Done(done, db::stage::kIntervals)) {
    CommitStage(io, db::stage::kIntervals, [&] { Evaluate(o, io, Part::kIntervals); });
  }
  Progress(io, "intervals", 1, 1);
}

// ---- closed loop ----------------------------------------------------------------------------

void ClosedLoopStages(const RunOptions& o, const PreparedData& p, const ModelSet& models,
                      const RunIo& io, const std::set<std::string>& done) {
  if (o.closed_loop.episodes == 0) return;
  ThrowIfInterrupted();
  if (!Done(done, db::stage::kClosedLoop)) {
    const ClosedLoopResult r = RunClosedLoopEpisodes(o, p, std::make_shared<const ModelSet>(models),
                                                     io, io.closed_loop_policy);
    ThrowIfInterrupted();
    CommitStage(io, db::stage::kClosedLoop, [&] { WriteClosedLoopEpisodes(r, io); });
  }
  ThrowIfInterrupted();
  Progress(io, "closed-loop metrics", 0, 1);
  if (!Done(done, db::stage::kClosedLoopMetrics)) {
    CommitStage(io, db::stage::kClosedLoopMetrics, [&] { Evaluate(o, io, Part::kClosedLoop); });
  }
  Progress(io, "closed-loop metrics", 1, 1);
}

}  // namespace

RunSummary WriteRun(const RunOptions& o, const Dataset& data, const RunIo& io) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument(error);
  RunSummary summary;
  summary.run_id = io.run_id;
  const std::set<std::string> done = db::Stages(io.store, io.run_id);
  const PreparedData p = PrepareStage(o, data, io, done);
  if (o.closed_loop.episodes > 0) {  // before the fits, which take minutes
    const std::string off =
        ClosedLoopOffReason(p.shape, PhysicsOffReason(p.shape, o.physics) == "");
    if (!off.empty()) throw std::invalid_argument(off);
  }
  TrainingResult trained = FitStage(o, p, io, done);
  ModelSet& models = trained.models;
  ScoreStage(o, p, models, io, done, summary);
  MetricsStage(o, io, done);
  IntervalsStage(o, io, done);
  ClosedLoopStages(o, p, models, io, done);
  summary.model_path = io.model_path;
  models.code_version = kPcidCodeVersion;
  SaveModelSet(models, summary.model_path);
  io.store.SetModelPath(io.run_id, summary.model_path);
  return summary;
}

}  // namespace pcid::eval
