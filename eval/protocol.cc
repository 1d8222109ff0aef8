#include "eval/protocol.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <map>
#include <stdexcept>

#include "eval/perturb.h"
#include "eval/rng.h"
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

RunSummary WriteRun(const Config& config, const Dataset& data, db::ResultsStore& store,
                    std::int64_t run_id, const ProgressFn& progress) {
  RunSummary summary;
  summary.run_id = run_id;
  progress("prepare", 0, 1);
  const PreparedData p = PrepareData(data, config);
  {
    db::Transaction tx(store.db());
    const Standardizer& s = p.standardizer;
    for (int k = 0; k < 2; ++k) {
      const std::string i = std::to_string(k);
      store.SetParam(run_id, "z_mean_" + i, s.z_mean[k]);
      store.SetParam(run_id, "z_std_" + i, s.z_std[k]);
      store.SetParam(run_id, "a_mean_" + i, s.a_mean[k]);
      store.SetParam(run_id, "a_std_" + i, s.a_std[k]);
    }
    store.SetParam(run_id, "epsilon", s.epsilon);
    for (int k = 0; k < 3; ++k)
      store.SetParam(run_id, "c_z" + std::to_string(k + 1), p.scales.cz[k]);
    for (int k = 0; k < 2; ++k)
      store.SetParam(run_id, "c_a" + std::to_string(k + 1), p.scales.ca[k]);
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
    tx.Commit();
  }
  progress("prepare", 1, 1);

  const std::vector<PendingWindow> pending = SampleAll(config, p);
  const auto total = static_cast<std::int64_t>(pending.size());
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
      WindowScores scores;
      scores.empirical = ComputeEmpiricalScores(pw.window, p.scales);
      scores.ForEachChannel([&](const char* channel, double value) {
        store.InsertScore(ids[i], channel, value);
        ++summary.score_rows;
      });
      if ((i + 1) % 500 == 0 || i + 1 == pending.size()) {
        progress("score windows", static_cast<std::int64_t>(i + 1), total);
      }
    }
    tx.Commit();
  }
  summary.windows = total;
  progress("metrics", 0, 1);
  {
    db::Transaction tx(store.db());
    WriteMetrics(store, run_id);
    tx.Commit();
  }
  progress("metrics", 1, 1);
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
    }
  }
}

}  // namespace pcid::eval
