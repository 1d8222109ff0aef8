#include "eval/protocol.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

#include "db/queries.h"
#include "eval/interrupt.h"
#include "eval/parallel.h"
#include "eval/perturb.h"
#include "eval/random.h"
#include "eval/rollout.h"
#include "eval/training.h"
#include "eval/uncertainty.h"
#include "pcid_version.h"
#include "stats/metrics.h"

namespace pcid::eval {

std::string FormatDouble(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string CellSubset(const std::string& family, double rho) {
  return "cell:" + family + ":" + FormatDouble(rho);
}

PreparedData PrepareData(const Dataset& data, const Config& config) {
  PreparedData p;
  const std::size_t n = data.episodes.size();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  if (config.split.order == "shuffle") {
    Rng rng(DeriveSeed(config.seed, {Tag("split")}));
    for (std::size_t i = n; i > 1; --i) {
      const auto k = static_cast<std::size_t>(rng.UniformInt(0, static_cast<std::int64_t>(i) - 1));
      std::swap(order[i - 1], order[k]);
    }
  }
  const auto n_train = static_cast<std::size_t>(std::floor(config.split.train * double(n)));
  const auto n_cal = static_cast<std::size_t>(std::floor(config.split.calibration * double(n)));
  if (n_train == 0 || n_cal == 0 || n_train + n_cal >= n) {
    throw std::runtime_error("only " + std::to_string(n) +
                             " episodes with at least 33 frames: too few for a train, calibration "
                             "and test split");
  }
  p.split.assign(n, "");
  for (std::size_t r = 0; r < n; ++r) {
    p.split[order[r]] = r < n_train ? "train" : (r < n_train + n_cal ? "calibration" : "test");
  }
  std::vector<const Episode*> raw_train;
  for (std::size_t i = 0; i < n; ++i) {
    if (p.split[i] == "train") raw_train.push_back(&data.episodes[i]);
  }
  p.standardizer = Standardizer::Fit(raw_train, config.scores.epsilon);
  p.standardized.reserve(n);
  for (const Episode& e : data.episodes) p.standardized.push_back(p.standardizer.Apply(e));
  // Pools list episodes in permutation order, so "index" and "shuffle" differ only in the split.
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t i = order[r];
    const Episode* e = &p.standardized[i];
    (p.split[i] == "train"         ? p.train
     : p.split[i] == "calibration" ? p.calibration
                                   : p.test)
        .push_back(e);
  }
  ReferenceScaleOptions ro;
  ro.margin = config.scores.margin;
  ro.quantile = config.scores.quantile;
  ro.epsilon = config.scores.epsilon;
  ro.pair_eta = config.scores.pair_eta;
  p.scales = FitReferenceScales(p.train, ro);
  return p;
}

Window SampleWindow(const std::vector<const Episode*>& pool, Rng& rng) {
  const Episode* e =
      pool[static_cast<std::size_t>(rng.UniformInt(0, static_cast<std::int64_t>(pool.size()) - 1))];
  Window w;
  w.episode = e->id;
  w.start = rng.UniformInt(0, e->frames() - (kHorizon + 1));
  w.z = e->z.middleRows(w.start, kHorizon + 1);
  w.a = e->a.middleRows(w.start, kHorizon);
  return w;
}

namespace {

struct PendingWindow {
  Window window;
  std::string role;
  std::optional<std::string> family;
  std::optional<double> rho;
  std::int64_t base_index = -1;  // index into the pending list of the base window (rerun)
};

std::uint64_t RhoBits(double rho) { return std::bit_cast<std::uint64_t>(rho); }

std::vector<PendingWindow> SampleAll(const Config& c, const PreparedData& p) {
  std::vector<PendingWindow> out;
  const std::uint64_t seed = c.seed;
  {
    Rng rng(DeriveSeed(seed, {Tag("calibration")}));
    for (std::int64_t i = 0; i < c.protocol.calibration_windows; ++i) {
      out.push_back({SampleWindow(p.calibration, rng), "calibration", {}, {}, -1});
    }
  }
  {
    Rng rng(DeriveSeed(seed, {Tag("nominal")}));
    for (std::int64_t i = 0; i < c.protocol.nominal_windows; ++i) {
      out.push_back({SampleWindow(p.test, rng), "nominal", {}, {}, -1});
    }
  }
  const std::int64_t per_cell = c.protocol.windows_per_cell;
  std::int64_t bank_begin = -1;
  if (c.protocol.name == "rerun") {
    Rng rng(DeriveSeed(seed, {Tag("base")}));
    bank_begin = static_cast<std::int64_t>(out.size());
    for (std::int64_t i = 0; i < per_cell; ++i) {
      out.push_back({SampleWindow(p.test, rng), "base", {}, {}, -1});
    }
  }
  for (const std::string& name : c.protocol.families) {
    const Family f = *ParseFamily(name);
    const auto fam = static_cast<std::uint64_t>(f);
    for (double rho : c.protocol.rho) {
      Rng window_rng(DeriveSeed(seed, {Tag("cell"), fam, RhoBits(rho)}));
      for (std::int64_t n = 0; n < per_cell; ++n) {
        PendingWindow pw;
        pw.role = "perturbed";
        pw.family = name;
        pw.rho = rho;
        std::uint64_t op_seed;
        if (bank_begin >= 0) {
          pw.base_index = bank_begin + n;
          pw.window = out[static_cast<std::size_t>(pw.base_index)].window;
          op_seed = DeriveSeed(seed, {Tag("rerun-operator"), fam, static_cast<std::uint64_t>(n)});
        } else {
          pw.window = SampleWindow(p.test, window_rng);
          op_seed =
              DeriveSeed(seed, {Tag("operator"), fam, RhoBits(rho), static_cast<std::uint64_t>(n)});
        }
        Rng op_rng(op_seed);
        const OperatorDraw draw = DrawOperator(f, rho, op_rng);
        ApplyOperator(f, rho, p.scales, draw, pw.window);
        out.push_back(std::move(pw));
      }
    }
  }
  return out;
}

}  // namespace

std::int64_t ThresholdIndex(std::int64_t b, double level) {
  // Guard the ceiling against representation error (0.95 * 599 = 569.05 exactly in decimal).
  const double x = level * static_cast<double>(b - 1);
  auto k = static_cast<std::int64_t>(std::ceil(x - 1e-9 * std::max(1.0, x)));
  return std::min<std::int64_t>(b, 1 + k);
}

namespace {

RolloutWindow SampleRolloutWindow(const std::vector<const Episode*>& pool, Rng& rng) {
  const Episode* e =
      pool[static_cast<std::size_t>(rng.UniformInt(0, static_cast<std::int64_t>(pool.size()) - 1))];
  RolloutWindow rw;
  Window& w = rw.window;
  w.episode = e->id;
  w.start = rng.UniformInt(kHistory, e->frames() - (kHorizon + 1));
  w.z = e->z.middleRows(w.start, kHorizon + 1);
  w.a = e->a.middleRows(w.start, kHorizon);
  rw.z_before = e->z.middleRows(w.start - 3, 3);
  rw.a_before = e->a.middleRows(w.start - 4, 4);
  return rw;
}

void WriteParams(db::ResultsStore& store, std::int64_t run_id, const Dataset& data,
                 const PreparedData& p) {
  const Standardizer& s = p.standardizer;
  for (int k = 0; k < 2; ++k) {
    const std::string i = std::to_string(k);
    store.SetParam(run_id, "z_mean_" + i, s.z_mean[k]);
    store.SetParam(run_id, "z_std_" + i, s.z_std[k]);
    store.SetParam(run_id, "a_mean_" + i, s.a_mean[k]);
    store.SetParam(run_id, "a_std_" + i, s.a_std[k]);
  }
  store.SetParam(run_id, "epsilon", s.epsilon);
  for (int k = 0; k < 3; ++k) store.SetParam(run_id, "c_z" + std::to_string(k + 1), p.scales.cz[k]);
  for (int k = 0; k < 2; ++k) store.SetParam(run_id, "c_a" + std::to_string(k + 1), p.scales.ca[k]);
  store.SetParam(run_id, "eta_pair", p.scales.eta);
  store.SetParam(run_id, "frames_read", static_cast<double>(data.frames_read));
  store.SetParam(run_id, "episodes_read", static_cast<double>(data.episodes_read));
  store.SetParam(run_id, "episodes_dropped_short",
                 static_cast<double>(data.episodes_dropped_short));
  store.SetParam(run_id, "episodes_train", static_cast<double>(p.train.size()));
  store.SetParam(run_id, "episodes_calibration", static_cast<double>(p.calibration.size()));
  store.SetParam(run_id, "episodes_test", static_cast<double>(p.test.size()));
  store.SetParam(run_id, "horizon", kHorizon);
  for (std::size_t i = 0; i < data.episodes.size(); ++i) {
    store.InsertEpisode(run_id, data.episodes[i].id, p.split[i], data.episodes[i].frames());
  }
}

std::string DefaultModelPath(const std::string& db_path, std::int64_t run_id) {
  std::string base = db_path;
  const std::string ext = ".sqlite";
  if (base.size() > ext.size() && base.compare(base.size() - ext.size(), ext.size(), ext) == 0) {
    base.resize(base.size() - ext.size());
  }
  return base + ".run" + std::to_string(run_id) + ".model.json";
}

}  // namespace

RunSummary WriteRun(const Config& config, const Dataset& data, db::ResultsStore& store,
                    std::int64_t run_id, const ProgressFn& progress, FitProgress* fit_progress) {
  RunSummary summary;
  summary.run_id = run_id;
  progress("prepare", 0, 1);
  const PreparedData p = PrepareData(data, config);
  {
    db::Transaction tx(store.db());
    WriteParams(store, run_id, data, p);
    tx.Commit();
  }
  progress("prepare", 1, 1);

  // Fit every predictor.
  ThrowIfInterrupted();
  TrainingResult trained = TrainModels(config, p, fit_progress);
  ModelSet& models = trained.models;
  {
    db::Transaction tx(store.db());
    for (const FitRecord& f : trained.fits) {
      store.InsertFit({run_id, f.predictor, f.member, f.summary.minimizer, f.summary.iterations,
                       f.summary.initial_cost, f.summary.final_cost, f.summary.termination,
                       f.summary.seconds, f.summary.num_residuals, f.summary.num_parameters,
                       f.summary.message});
    }
    store.SetParam(run_id, "plant_kp", trained.plant.kp);
    store.SetParam(run_id, "plant_kv", trained.plant.kv);
    store.SetParam(run_id, "plant_kp_se", trained.plant.kp_se);
    store.SetParam(run_id, "plant_kv_se", trained.plant.kv_se);
    store.SetParam(run_id, "plant_rms", trained.plant_rms_standardized);
    store.SetParam(run_id, "plant_rms_raw", trained.plant.rms);
    store.SetParam(run_id, "ensemble_members", static_cast<double>(models.ensemble.size()));
    store.SetParam(run_id, "lambda", models.lambda);
    tx.Commit();
  }

  std::vector<PendingWindow> pending = SampleAll(config, p);
  {
    Rng rng(DeriveSeed(config.seed, {Tag("spread-calibration")}));
    for (std::int64_t i = 0; i < config.channels.spread_calibration_windows; ++i) {
      pending.push_back({SampleWindow(p.calibration, rng), "spread_calibration", {}, {}, -1});
    }
  }
  const int threads = config.num_threads;
  const auto total = static_cast<std::int64_t>(pending.size());
  constexpr std::int64_t kChunk = 256;
  const std::int64_t chunks = (total + kChunk - 1) / kChunk;

  // c_sr from every transition of the spread-calibration windows (eq. 13).
  {
    std::vector<double> e_sr;
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < pending.size(); ++i) {
      if (pending[i].role == "spread_calibration") idx.push_back(i);
    }
    e_sr.resize(idx.size() * kHorizon);
    models.c_sr = 1.0;
    ParallelFor(static_cast<std::int64_t>((idx.size() + kChunk - 1) / kChunk), threads,
                [&](std::int64_t c) {
                  ChannelScorer scorer(models);
                  for (std::size_t n = std::size_t(c) * kChunk;
                       n < std::min(idx.size(), std::size_t(c + 1) * kChunk); ++n) {
                    scorer.Score(pending[idx[n]].window);
                    for (int i = 0; i < kHorizon; ++i) e_sr[n * kHorizon + i] = scorer.e_sr()[i];
                  }
                });
    models.c_sr = config.channels.spread_margin *
                      stats::QuantileLinear(e_sr, config.channels.spread_quantile) +
                  config.scores.epsilon;
  }

  // Every channel of every window.
  std::vector<WindowScores> scores(pending.size());
  models.tau = std::numeric_limits<double>::infinity();
  std::atomic<std::int64_t> scored{0};
  std::mutex progress_mutex;  // progress lines come from worker threads
  ParallelFor(chunks, threads, [&](std::int64_t c) {
    ThrowIfInterrupted();
    ChannelScorer scorer(models);
    const std::int64_t end = std::min(total, (c + 1) * kChunk);
    for (std::int64_t i = c * kChunk; i < end; ++i) {
      scores[static_cast<std::size_t>(i)] =
          scorer.Score(pending[static_cast<std::size_t>(i)].window);
    }
    std::lock_guard<std::mutex> lock(progress_mutex);  // count and report in order
    progress("score windows", scored += end - c * kChunk, total);
  });

  // Thresholds tau_d = d_(k) over the B calibration windows, for every channel (eq. 17).
  const std::int64_t B = config.protocol.calibration_windows;
  const std::int64_t k = ThresholdIndex(B, config.trigger.level);
  std::map<std::string, double> tau;
  for (const std::string& ch : ChannelNames()) {
    if (ch == "trigger") continue;
    std::vector<double> cal;
    for (std::size_t i = 0; i < pending.size(); ++i) {
      if (pending[i].role == "calibration") cal.push_back(scores[i].Channel(ch));
    }
    tau[ch] = stats::OrderStatistic(cal, static_cast<std::size_t>(k));
  }
  models.tau = tau.at(models.trigger_score);
  for (WindowScores& s : scores) s.trigger = s.Channel(models.trigger_score) > models.tau ? 1 : 0;

  // Rollouts on test windows with recorded context.
  std::vector<const Episode*> rollout_pool;
  for (const Episode* e : p.test) {
    if (e->frames() >= kHorizon + 1 + kHistory) rollout_pool.push_back(e);
  }
  std::vector<RolloutWindow> rollout_windows;
  std::vector<RolloutErrors> rollout_errors;
  if (!rollout_pool.empty()) {
    Rng rng(DeriveSeed(config.seed, {Tag("rollout")}));
    for (std::int64_t i = 0; i < config.rollout_windows; ++i) {
      rollout_windows.push_back(SampleRolloutWindow(rollout_pool, rng));
    }
    rollout_errors.resize(rollout_windows.size());
    const auto n = static_cast<std::int64_t>(rollout_windows.size());
    ParallelFor((n + kChunk - 1) / kChunk, threads, [&](std::int64_t c) {
      RolloutEvaluator ev(models);
      for (std::int64_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
        rollout_errors[std::size_t(i)] = ev.Evaluate(rollout_windows[std::size_t(i)]);
      }
    });
  }

  {
    db::Transaction tx(store.db());
    std::vector<std::int64_t> ids(pending.size(), 0);
    for (std::size_t i = 0; i < pending.size(); ++i) {
      const PendingWindow& pw = pending[i];
      const std::optional<std::int64_t> base =
          pw.base_index >= 0 ? std::make_optional(ids[static_cast<std::size_t>(pw.base_index)])
                             : std::nullopt;
      const db::WindowRow row{.run_id = run_id,
                              .role = pw.role,
                              .episode = pw.window.episode,
                              .start = pw.window.start,
                              .family = pw.family,
                              .rho = pw.rho,
                              .base_window_id = base,
                              .states_json = StatesJson(pw.window.z),
                              .commands_json = CommandsJson(pw.window.a)};
      ids[i] = store.InsertWindow(row);
      scores[i].ForEachChannel([&](const char* channel, double value) {
        store.InsertScore(ids[i], channel, value);
        ++summary.score_rows;
      });
    }
    for (std::size_t i = 0; i < rollout_windows.size(); ++i) {
      const Window& w = rollout_windows[i].window;
      const db::WindowRow row{.run_id = run_id,
                              .role = "rollout",
                              .episode = w.episode,
                              .start = w.start,
                              .family = std::nullopt,
                              .rho = std::nullopt,
                              .base_window_id = std::nullopt,
                              .states_json = StatesJson(w.z),
                              .commands_json = CommandsJson(w.a)};
      const std::int64_t id = store.InsertWindow(row);
      store.InsertRollout(run_id, "ensemble", id, rollout_errors[i].ensemble);
      store.InsertRollout(run_id, "history", id, rollout_errors[i].history);
      store.InsertRollout(run_id, "direct", id, rollout_errors[i].direct);
    }
    store.SetParam(run_id, "c_sr", models.c_sr);
    store.SetParam(run_id, "tau_k", static_cast<double>(k));
    store.SetParam(run_id, "tau_B", static_cast<double>(B));
    store.SetParam(run_id, "trigger_level", config.trigger.level);
    for (const auto& [ch, value] : tau) {
      store.SetParam(run_id, "tau_" + ch, value);
      store.SetParam(run_id, "tau_k_" + ch, static_cast<double>(k));
      store.SetParam(run_id, "tau_B_" + ch, static_cast<double>(B));
    }
    store.SetParam(run_id, "tau", models.tau);
    for (const char* pred : {"ensemble", "history", "direct"}) {
      const db::RolloutSummary r = db::RolloutStats(store.db(), run_id, pred);
      if (r.count > 1) {
        store.SetParam(run_id, std::string("rollout_rmse_mean_") + pred, r.mean);
        store.SetParam(run_id, std::string("rollout_rmse_std_") + pred, r.std);
      }
    }
    tx.Commit();
  }
  summary.windows = total + static_cast<std::int64_t>(rollout_windows.size());

  ThrowIfInterrupted();
  progress("metrics", 0, 1);
  {
    db::Transaction tx(store.db());
    WriteMetrics(store, run_id);
    tx.Commit();
  }
  progress("metrics", 1, 1);
  ThrowIfInterrupted();
  progress("intervals", 0, 1);
  {
    IntervalOptions io;
    io.replicates = config.intervals.replicates;
    io.level = config.intervals.level;
    io.seed = DeriveSeed(config.seed, {Tag("bootstrap")});
    io.num_threads = threads;
    db::Transaction tx(store.db());
    WriteIntervals(store, run_id, io);
    tx.Commit();
  }
  progress("intervals", 1, 1);
  summary.model_path =
      config.model_out.empty() ? DefaultModelPath(config.db, run_id) : config.model_out;
  models.code_version = kPcidCodeVersion;
  SaveModelSet(models, summary.model_path);
  store.SetModelPath(run_id, summary.model_path);
  return summary;
}

void WriteMetrics(db::ResultsStore& store, std::int64_t run_id) {
  for (const std::string& channel : store.Channels(run_id)) {
    const std::vector<db::ScoreRow> rows = store.Scores(run_id, channel, {"nominal", "perturbed"});
    std::vector<double> negatives;
    std::vector<double> pooled;
    std::map<std::string, std::vector<double>> by_subset;
    for (const db::ScoreRow& r : rows) {
      if (r.role == "nominal") {
        negatives.push_back(r.value);
      } else {
        pooled.push_back(r.value);
        by_subset["family:" + r.family.value_or("")].push_back(r.value);
        by_subset[CellSubset(r.family.value_or(""), r.rho.value_or(0.0))].push_back(r.value);
      }
    }
    by_subset["pooled"] = std::move(pooled);
    for (const auto& [subset, positives] : by_subset) {
      if (positives.empty() || negatives.empty()) continue;
      const double np = static_cast<double>(positives.size());
      const double nn = static_cast<double>(negatives.size());
      store.InsertMetric(run_id, channel, subset, "auc", stats::RocAuc(positives, negatives));
      store.InsertMetric(run_id, channel, subset, "ap",
                         stats::AveragePrecision(positives, negatives));
      store.InsertMetric(run_id, channel, subset, "n_pos", np);
      store.InsertMetric(run_id, channel, subset, "n_neg", nn);
      store.InsertMetric(run_id, channel, subset, "prevalence", np / (np + nn));
      if (channel == "trigger") {  // detection rate on this subset's positives
        double hits = 0;
        for (double v : positives) hits += v;
        store.InsertMetric(run_id, channel, subset, "rate", hits / np);
      }
    }
    if (channel == "trigger" && !negatives.empty()) {  // false-alarm rate on nominal test rows
      double alarms = 0;
      for (double v : negatives) alarms += v;
      store.InsertMetric(run_id, channel, "nominal", "rate", alarms / double(negatives.size()));
    }
  }
}

}  // namespace pcid::eval
