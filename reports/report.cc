#include "reports/report.h"

#include <algorithm>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "db/queries.h"
#include "db/schema.h"
#include "reports/figures.h"

namespace pcid::reports {
namespace {

// The paper's published rollout RMSE (mean, std) per predictor, from its Section 5 and
// Figure 3: reference values printed beside the run's own.
const std::map<std::string, std::pair<double, double>>& PaperRollouts() {
  static const std::map<std::string, std::pair<double, double>> k = {
      {"ensemble", {0.0100, 0.0034}}, {"history", {0.0022, 0.0010}}, {"direct", {0.0226, 0.0093}}};
  return k;
}

std::string Fixed(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

Cell Stored(db::Database& db, const RunFacts& f, const std::string& ch, const std::string& subset,
            const std::string& metric, std::string_view method = db::method::kClusterBootstrap) {
  const db::IntervalValue v = db::Interval(db, f.run_id, ch, subset, metric, std::string(method));
  return Cell::Estimate(v.estimate, v.lower, v.upper);
}

std::vector<db::ChannelRow> Scores(const RunFacts& f) {
  std::vector<db::ChannelRow> out;
  for (const db::ChannelRow& c : f.channels) {
    if (c.kind == "score") out.push_back(c);
  }
  return out;
}

Table DetectionTable(db::Database& db, const RunFacts& f) {
  Table t{"table3_detection",
          "Detection of perturbed rows (paper Table 3), with intervals",
          {"Score", "ROC AUC", "AP", "AUC, DeLong (iid)", "AUC, BCa", "paper AUC", "paper AP"},
          {},
          ""};
  const std::string pooled(db::subset::kPooled);
  for (const db::ChannelRow& c : Scores(f)) {
    t.rows.push_back({Cell::Text(c.label), Stored(db, f, c.channel, pooled, "auc"),
                      Stored(db, f, c.channel, pooled, "ap"),
                      Stored(db, f, c.channel, pooled, "auc", db::method::kDeLong),
                      Stored(db, f, c.channel, pooled, "auc", db::method::kBca),
                      c.paper_auc ? Cell::Number(*c.paper_auc) : Cell::Text("-"),
                      c.paper_ap ? Cell::Number(*c.paper_ap) : Cell::Text("-")});
  }
  t.note = "AUC and AP with " + f.interval_phrase +
           ". AP prevalence reference: " + Fixed(f.prevalence, 3) + " (" +
           std::to_string(f.positives) + " perturbed rows, " + std::to_string(f.negatives) +
           " nominal rows). The DeLong interval treats rows as independent; the gap to the "
           "cluster bootstrap is the effect of windows sharing episodes. Paper columns: the "
           "point estimates of the paper's Table 3.";
  return t;
}

Table SemanticsTable(const RunFacts& f) {
  Table t{"semantics",
          "What each channel supports and does not establish (paper Table 1)",
          {"Channel", "Signal (Table 1 row)", "Definition", "Equation", "Supports",
           "Does not establish"},
          {},
          "Signal rows marked (pcid) extend the paper's Table 1; the PushT study of the paper "
          "instantiates only the empirical-difference and learned-transition rows."};
  for (const db::ChannelRow& c : f.channels) {
    t.rows.push_back({Cell::Text(c.channel), Cell::Text(c.table1_row), Cell::Text(c.definition),
                      Cell::Text(c.equation.empty() ? "-" : c.equation), Cell::Text(c.supports),
                      Cell::Text(c.does_not_establish)});
  }
  return t;
}

Table PairedTable(db::Database& db, const RunFacts& f) {
  Table t{"paired_differences",
          "Paired differences against d_rms (same rows, same replicates)",
          {"Difference", "delta AUC", "delta AP", "delta AUC, DeLong (iid)", "DeLong p"},
          {},
          "Differences a - b with " + f.interval_phrase + "; DeLong's paired test as in pROC."};
  const std::string pooled(db::subset::kPooled);
  for (const db::PairedTestSummary& p : db::PairedTests(db, f.run_id, pooled)) {
    const std::string name = p.channel_a + "-" + p.channel_b;
    Cell pv = Cell::Number(p.p_value);
    pv.digits = -1;  // scientific
    t.rows.push_back({Cell::Text(p.channel_a + " - " + p.channel_b),
                      Stored(db, f, name, pooled, "auc"), Stored(db, f, name, pooled, "ap"),
                      Stored(db, f, name, pooled, "auc", db::method::kDeLong), pv});
  }
  return t;
}

Table RolloutTable(db::Database& db, const RunFacts& f) {
  Table t{"rollout_rmse",
          std::to_string(f.horizon) + "-step rollout RMSE in standardized coordinates (eq. 20)",
          {"Predictor", "mean", "std", "windows", "paper mean", "paper std"},
          {},
          "Ensemble: the member mean fed back (eq. 22). History: the H recent states, H preceding "
          "commands and the current command, rolled forward (eq. 21). Direct: all K states in "
          "one call (eq. 21). Paper columns: its Section 5 (K = 32)."};
  for (const auto& [p, paper] : PaperRollouts()) {
    const db::RolloutSummary r = db::RolloutStats(db, f.run_id, p);
    if (r.count == 0) continue;
    t.rows.push_back({Cell::Text(p), Cell::Number(r.mean, -1), Cell::Number(r.std, -1),
                      Cell::Number(double(r.count), 0), Cell::Number(paper.first, 4),
                      Cell::Number(paper.second, 4)});
  }
  return t;
}

Table FamilyTable(db::Database& db, const RunFacts& f) {
  Table t{"family_auc",
          "ROC AUC by perturbation family",
          {"Score"},
          {},
          "Each family's perturbed rows against the " + std::to_string(f.negatives) +
              " nominal rows; " + f.interval_phrase + "."};
  for (const auto& fam : f.families) t.header.push_back(fam);
  for (const db::ChannelRow& c : Scores(f)) {
    std::vector<Cell> row = {Cell::Text(c.channel)};
    for (const auto& fam : f.families) {
      row.push_back(Stored(db, f, c.channel, db::FamilySubset(fam), "auc"));
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

Table CellTable(db::Database& db, const RunFacts& f) {
  Table t{"detection_by_cell",
          "Detection fraction of the trigger (" + f.trigger_score + " > tau) by family and rho",
          {"Family"},
          {},
          "Fraction of each cell's rows that trigger, with " + f.interval_phrase +
              " (the paper's Figure 5 uses S > 1 instead of a calibrated tau)."};
  for (double r : f.rhos) t.header.push_back("rho = " + db::ShortestDouble(r));
  for (const auto& fam : f.families) {
    std::vector<Cell> row = {Cell::Text(fam)};
    for (double r : f.rhos) row.push_back(Stored(db, f, "trigger", db::CellSubset(fam, r), "rate"));
    t.rows.push_back(std::move(row));
  }
  return t;
}

Table TriggerTable(db::Database& db, const RunFacts& f) {
  const double B = db::Param(db, f.run_id, "tau_B").value_or(std::nan(""));
  const double level = db::Param(db, f.run_id, "trigger_level").value_or(std::nan(""));
  Table t{"trigger",
          "Trigger operating point",
          {"Quantity", "Value"},
          {},
          "tau = d_(k) over the B calibration windows, k = 1 + ceil(" + Fixed(level, 2) +
              " (B - 1)) (eq. 17): a calibration-sample operating point, not a conformal "
              "guarantee. Rates with " +
              f.interval_phrase + "; Wilson intervals assume independent rows."};
  const std::string nominal(db::subset::kNominal), pooled(db::subset::kPooled);
  t.rows.push_back({Cell::Text("score"), Cell::Text(f.trigger_score)});
  t.rows.push_back(
      {Cell::Text("tau"), Cell::Number(db::Param(db, f.run_id, "tau").value_or(NAN), 4)});
  t.rows.push_back(
      {Cell::Text("k"), Cell::Number(db::Param(db, f.run_id, "tau_k").value_or(NAN), 0)});
  t.rows.push_back({Cell::Text("B"), Cell::Number(B, 0)});
  t.rows.push_back({Cell::Text("false-alarm rate (nominal test rows)"),
                    Stored(db, f, "trigger", nominal, "rate")});
  t.rows.push_back({Cell::Text("false-alarm rate, Wilson"),
                    Stored(db, f, "trigger", nominal, "rate", db::method::kWilson)});
  t.rows.push_back({Cell::Text("detection rate (all perturbed rows)"),
                    Stored(db, f, "trigger", pooled, "rate")});
  t.rows.push_back({Cell::Text("detection rate, Wilson"),
                    Stored(db, f, "trigger", pooled, "rate", db::method::kWilson)});
  if (db::Metric(db, f.run_id, "trigger_s1", nominal, "rate")) {
    // The archived script's fixed threshold of Figures 4-5 (distributions; fractions with S > 1).
    t.rows.push_back({Cell::Text("legacy S > 1 (d_max > 1): false-alarm rate"),
                      Stored(db, f, "trigger_s1", nominal, "rate")});
    t.rows.push_back({Cell::Text("legacy S > 1 (d_max > 1): detection rate"),
                      Stored(db, f, "trigger_s1", pooled, "rate")});
    t.note +=
        " The legacy S > 1 rows apply the archived script's fixed threshold to d_max: it "
        "follows from the normalizations, not from the nominal scores, so its false-alarm "
        "rate is whatever the data make it.";
  }
  return t;
}

Table PlantTable(db::Database& db, const RunFacts& f) {
  Table t{"plant",
          "Grey-box plant identified on train transitions",
          {"Quantity", "Value"},
          {},
          "Standard errors from Ceres' covariance scaled by the residual variance."};
  if (const auto off = db::TextParam(db, f.run_id, "plant_off_reason")) {
    t.rows.push_back({Cell::Text("plant channel"), Cell::Text("off: " + *off)});
    return t;
  }
  auto num = [&](const std::string& label, const std::string& name, int digits) {
    const std::optional<double> v = db::Param(db, f.run_id, name);
    if (v) t.rows.push_back({Cell::Text(label), Cell::Number(*v, digits)});
  };
  num("k_p", "plant_kp", 6);
  num("k_p standard error", "plant_kp_se", -1);
  num("k_v", "plant_kv", 6);
  num("k_v standard error", "plant_kv_se", -1);
  for (int c = 0; c < f.state_dim; ++c) {
    const std::string i = std::to_string(c);
    num("k_p, coordinate " + i, "plant_kp_" + i, 6);
    num("k_v, coordinate " + i, "plant_kv_" + i, 6);
  }
  num("one-step RMS residual (standardized)", "plant_rms", -1);
  num("one-step RMS residual (data units)", "plant_rms_raw", -1);
  return t;
}

}  // namespace

std::int64_t ResolveRun(db::Database& db, std::int64_t run_id) {
  if (run_id == 0) {
    const std::optional<std::int64_t> latest = db::LatestCompleteRun(db);
    if (!latest) throw std::runtime_error(db.path() + ": no complete run");
    return *latest;
  }
  const std::optional<db::RunRow> run = db::ReadRun(db, run_id);
  if (!run) throw std::runtime_error(db.path() + ": no run " + std::to_string(run_id));
  if (run->status != db::status::kComplete) {
    throw std::runtime_error(db.path() + ": run " + std::to_string(run_id) + " is " + run->status +
                             ", not complete");
  }
  return run_id;
}

RunFacts ReadRunFacts(db::Database& db, std::int64_t run_id) {
  RunFacts f;
  f.run_id = ResolveRun(db, run_id);
  f.run = *db::ReadRun(db, f.run_id);
  f.channels = db::RunChannels(db, f.run_id);
  f.trigger_score = db::TextParam(db, f.run_id, "trigger_score").value_or("d_max");
  f.horizon = static_cast<int>(db::Param(db, f.run_id, "horizon").value_or(32));
  f.state_dim = static_cast<int>(db::Param(db, f.run_id, "state_dim").value_or(2));
  const std::string pooled(db::subset::kPooled);
  f.prevalence = db::Metric(db, f.run_id, "d_rms", pooled, "prevalence").value_or(std::nan(""));
  f.positives =
      static_cast<std::int64_t>(db::Metric(db, f.run_id, "d_rms", pooled, "n_pos").value_or(0));
  f.negatives =
      static_cast<std::int64_t>(db::Metric(db, f.run_id, "d_rms", pooled, "n_neg").value_or(0));
  const db::IntervalValue iv = db::Interval(db, f.run_id, "d_rms", pooled, "auc",
                                            std::string(db::method::kClusterBootstrap));
  f.level = iv.level;
  f.replicates = iv.replicates;
  f.interval_phrase = Fixed(100 * f.level, 0) +
                      " % cluster-bootstrap interval over test episodes (" +
                      std::to_string(f.replicates) + " replicates)";
  f.families = db::PerturbedFamilies(db, f.run_id);
  f.rhos = db::PerturbedRhos(db, f.run_id);
  return f;
}

Report BuildReport(db::Database& db, std::int64_t run_id, bool figures) {
  const RunFacts f = ReadRunFacts(db, run_id);
  Report rep;
  rep.run_id = f.run_id;
  rep.title = "pcid report, run " + std::to_string(f.run_id);
  rep.run_info = {{"protocol", f.run.protocol},
                  {"seed", std::to_string(f.run.seed)},
                  {"label", f.run.label},
                  {"data", f.run.data_source},
                  {"data sha256", f.run.data_sha256},
                  {"code version", f.run.code_version},
                  {"started", f.run.started_at},
                  {"finished", f.run.finished_at}};
  rep.tables = {DetectionTable(db, f), SemanticsTable(f), PairedTable(db, f),  RolloutTable(db, f),
                FamilyTable(db, f),    CellTable(db, f),  TriggerTable(db, f), PlantTable(db, f)};
  if (figures) rep.figures = BuildFigures(db, f);
  return rep;
}

}  // namespace pcid::reports
