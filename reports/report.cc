#include "reports/report.h"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "db/queries.h"
#include "reports/figures.h"

namespace pcid::reports {
namespace {

struct ChannelInfo {
  const char* name;
  const char* label;
  double paper_auc;  // NaN: not in the paper's Table 2
  double paper_ap;
  const char* supports;
  const char* not_established;
};

// The paper's Table 2 rows (archived point estimates) and Table 1 semantics.
const std::vector<ChannelInfo>& MainChannels() {
  static const std::vector<ChannelInfo> k = {
      {"u", "Uncertainty baseline u", 0.828, 0.968, "ensemble members disagree with one another",
       "calibrated predictive uncertainty"},
      {"d_rms", "Transition RMSE d_rms", 0.982, 0.997,
       "the proposed next position disagrees with the fitted one-step predictor",
       "error with respect to the PushT plant (no block pose, contact or pusher velocity)"},
      {"r_spread", "Spread-scaled residual r_spread", 0.972, 0.995,
       "as d_rms, with the disagreement scaled by member spread",
       "a plant bound or window-level threshold (c_sr only nondimensionalizes)"},
      {"r_state", "State-difference score r_state", 0.592, 0.901,
       "a standardized sample-index difference of the positions is large for the train split",
       "physical velocity, acceleration, jerk, infeasibility or a tail probability"},
      {"d_max", "Heterogeneous maximum d_max", 0.957, 0.993,
       "the paper's trigger statistic max{r_state, r_cmd, r_spread}",
       "that its parts are equally discriminative or semantically equivalent"},
      {"r_cmd", "Command-difference score r_cmd", std::nan(""), std::nan(""),
       "the goal sequence varies unusually for the train split",
       "actuator velocity or effort (goals are positions)"},
      {"d_plant", "Plant residual d_plant (pcid)", std::nan(""), std::nan(""),
       "the positions violate the identified PD pusher law (a physical transition check)",
       "anything about the T-block, contact, task success, or the law off its data"},
  };
  return k;
}

std::optional<double> Param(db::Database& db, std::int64_t run, const std::string& name) {
  db::Statement st = db.Prepare("SELECT value FROM run_params WHERE run_id = ? AND name = ?");
  st.Bind(1, run).Bind(2, name);
  if (!st.Step() || st.ColumnIsNull(0)) return std::nullopt;
  return st.ColumnDouble(0);
}

double ParamOr(db::Database& db, std::int64_t run, const std::string& name) {
  return Param(db, run, name).value_or(std::nan(""));
}

struct IntervalValue {
  double estimate = std::nan(""), lower = std::nan(""), upper = std::nan("");
};

IntervalValue GetInterval(db::Database& db, std::int64_t run, const std::string& channel,
                          const std::string& subset, const std::string& metric,
                          const std::string& method) {
  db::Statement st = db.Prepare(
      "SELECT estimate, lower, upper FROM intervals WHERE run_id = ? AND channel = ? AND "
      "subset = ? AND metric = ? AND method = ? ORDER BY ABS(level - 0.95) LIMIT 1");
  st.Bind(1, run).Bind(2, channel).Bind(3, subset).Bind(4, metric).Bind(5, method);
  IntervalValue v;
  if (st.Step()) {
    if (!st.ColumnIsNull(0)) v.estimate = st.ColumnDouble(0);
    if (!st.ColumnIsNull(1)) v.lower = st.ColumnDouble(1);
    if (!st.ColumnIsNull(2)) v.upper = st.ColumnDouble(2);
  }
  return v;
}

double Metric(db::Database& db, std::int64_t run, const std::string& channel,
              const std::string& subset, const std::string& metric) {
  db::Statement st = db.Prepare(
      "SELECT value FROM metrics WHERE run_id = ? AND channel = ? AND subset = ? AND metric = ?");
  st.Bind(1, run).Bind(2, channel).Bind(3, subset).Bind(4, metric);
  return st.Step() ? st.ColumnDouble(0) : std::nan("");
}

Cell Boot(db::Database& db, std::int64_t run, const std::string& ch, const std::string& subset,
          const std::string& metric, const std::string& method = "cluster_bootstrap") {
  const IntervalValue v = GetInterval(db, run, ch, subset, metric, method);
  return Cell::Estimate(v.estimate, v.lower, v.upper);
}

std::string Shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

std::int64_t ResolveRun(db::Database& db, std::int64_t run_id) {
  if (run_id == 0) {
    db::Statement st = db.Prepare("SELECT MAX(run_id) FROM runs WHERE status = 'complete'");
    if (!st.Step() || st.ColumnIsNull(0)) {
      throw std::runtime_error(db.path() + ": no complete run");
    }
    return st.ColumnInt(0);
  }
  db::Statement st = db.Prepare("SELECT status FROM runs WHERE run_id = ?");
  st.Bind(1, run_id);
  if (!st.Step()) throw std::runtime_error(db.path() + ": no run " + std::to_string(run_id));
  if (st.ColumnText(0) != "complete") {
    throw std::runtime_error(db.path() + ": run " + std::to_string(run_id) + " is " +
                             st.ColumnText(0) + ", not complete");
  }
  return run_id;
}

Report BuildReport(db::Database& db, std::int64_t run_id, bool figures) {
  const std::int64_t run = ResolveRun(db, run_id);
  Report rep;
  rep.run_id = run;
  rep.title = "pcid report, run " + std::to_string(run);
  std::string config_text;
  {
    db::Statement st = db.Prepare(
        "SELECT protocol, seed, data_source, data_sha256, code_version, started_at, finished_at, "
        "config FROM runs WHERE run_id = ?");
    st.Bind(1, run);
    st.Step();
    rep.run_info = {{"protocol", st.ColumnText(0)},     {"seed", std::to_string(st.ColumnInt(1))},
                    {"data", st.ColumnText(2)},         {"data sha256", st.ColumnText(3)},
                    {"code version", st.ColumnText(4)}, {"started", st.ColumnText(5)},
                    {"finished", st.ColumnText(6)}};
    config_text = st.ColumnText(7);
  }
  std::string trigger_score = "d_max";
  std::int64_t replicates = 0;
  try {
    const toml::table cfg = toml::parse(config_text);
    trigger_score = cfg["trigger"]["score"].value_or(trigger_score);
    replicates = cfg["intervals"]["replicates"].value_or<std::int64_t>(0);
  } catch (const std::exception&) {
  }
  const double prevalence = Metric(db, run, "d_rms", "pooled", "prevalence");
  const std::string boot = "95 % cluster-bootstrap interval over test episodes (" +
                           std::to_string(replicates) + " replicates)";

  // Table 2.
  {
    Table t{"table2_detection",
            "Detection of perturbed rows (paper Table 2), with intervals",
            {"Score", "ROC AUC", "AP", "AUC, DeLong (iid)", "AUC, BCa", "paper AUC", "paper AP"},
            {},
            ""};
    for (const ChannelInfo& c : MainChannels()) {
      t.rows.push_back({Cell::Text(c.label), Boot(db, run, c.name, "pooled", "auc"),
                        Boot(db, run, c.name, "pooled", "ap"),
                        Boot(db, run, c.name, "pooled", "auc", "delong"),
                        Boot(db, run, c.name, "pooled", "auc", "bca"),
                        std::isnan(c.paper_auc) ? Cell::Text("-") : Cell::Number(c.paper_auc),
                        std::isnan(c.paper_ap) ? Cell::Text("-") : Cell::Number(c.paper_ap)});
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f", prevalence);
    t.note = "AUC and AP with " + boot + ". AP prevalence reference: " + buf +
             ". The DeLong interval treats rows as independent; the gap to the cluster "
             "bootstrap is the effect of windows sharing episodes. Paper columns: the archived "
             "point estimates.";
    rep.tables.push_back(std::move(t));
  }
  // Next to the numbers: what each channel supports and does not establish.
  {
    Table t{"semantics",
            "What each channel supports and does not establish (paper Table 1)",
            {"Channel", "Supports", "Does not establish"},
            {},
            ""};
    for (const ChannelInfo& c : MainChannels()) {
      t.rows.push_back({Cell::Text(c.name), Cell::Text(c.supports), Cell::Text(c.not_established)});
    }
    rep.tables.push_back(std::move(t));
  }
  // Paired differences.
  {
    Table t{"paired_differences",
            "Paired differences against d_rms (same rows, same replicates)",
            {"Difference", "delta AUC", "delta AP", "delta AUC, DeLong (iid)", "DeLong p"},
            {},
            "Differences a - b with " + boot + "; DeLong's paired test as in pROC."};
    db::Statement st = db.Prepare(
        "SELECT channel_a, channel_b, p_value FROM paired_tests WHERE run_id = ? AND "
        "subset = 'pooled' ORDER BY channel_a");
    st.Bind(1, run);
    while (st.Step()) {
      const std::string name = st.ColumnText(0) + "-" + st.ColumnText(1);
      Cell p = Cell::Number(st.ColumnDouble(2));
      p.digits = -1;  // scientific
      t.rows.push_back({Cell::Text(st.ColumnText(0) + " - " + st.ColumnText(1)),
                        Boot(db, run, name, "pooled", "auc"), Boot(db, run, name, "pooled", "ap"),
                        Boot(db, run, name, "pooled", "auc", "delong"), p});
    }
    rep.tables.push_back(std::move(t));
  }
  // Rollout RMSE.
  {
    Table t{"rollout_rmse",
            "32-step rollout RMSE in standardized coordinates (eq. 20)",
            {"Predictor", "mean", "std", "windows", "paper mean", "paper std"},
            {},
            "Ensemble: the member mean fed back (eq. 22). History: 4 positions, 4 preceding "
            "goals and the current goal, rolled forward. Direct: all 32 positions in one call."};
    const std::map<std::string, std::pair<double, double>> paper = {{"ensemble", {0.0100, 0.0034}},
                                                                    {"history", {0.0022, 0.0010}},
                                                                    {"direct", {0.0226, 0.0093}}};
    for (const char* p : {"ensemble", "history", "direct"}) {
      const db::RolloutSummary r = db::RolloutStats(db, run, p);
      t.rows.push_back({Cell::Text(p), Cell::Number(r.mean, -1), Cell::Number(r.std, -1),
                        Cell::Number(double(r.count), 0), Cell::Number(paper.at(p).first, 4),
                        Cell::Number(paper.at(p).second, 4)});
    }
    rep.tables.push_back(std::move(t));
  }
  // Families.
  const std::vector<std::string> families = db::PerturbedFamilies(db, run);
  const std::vector<double> rhos = db::PerturbedRhos(db, run);
  {
    Table t{"family_auc",
            "ROC AUC by perturbation family",
            {"Score"},
            {},
            "Each family's 875 rows against the 700 nominal rows; " + boot + "."};
    for (const auto& f : families) t.header.push_back(f);
    for (const ChannelInfo& c : MainChannels()) {
      std::vector<Cell> row = {Cell::Text(c.name)};
      for (const auto& f : families) row.push_back(Boot(db, run, c.name, "family:" + f, "auc"));
      t.rows.push_back(std::move(row));
    }
    rep.tables.push_back(std::move(t));
  }
  {
    Table t{"detection_by_cell",
            "Detection fraction of the trigger (" + trigger_score + " > tau) by family and rho",
            {"Family"},
            {},
            "Fraction of each cell's rows that trigger, with " + boot +
                " (paper figure 5 uses S > 1 instead of a calibrated tau)."};
    for (double r : rhos) t.header.push_back("rho = " + Shortest(r));
    for (const auto& f : families) {
      std::vector<Cell> row = {Cell::Text(f)};
      for (double r : rhos) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "cell:%s:%s", f.c_str(), Shortest(r).c_str());
        row.push_back(Boot(db, run, "trigger", buf, "rate"));
      }
      t.rows.push_back(std::move(row));
    }
    rep.tables.push_back(std::move(t));
  }
  {
    Table t{"trigger",
            "Trigger operating point",
            {"Quantity", "Value"},
            {},
            "tau = d_(k) over the B calibration windows, k = 1 + ceil(0.95 (B - 1)): a "
            "calibration-sample operating point, not a conformal guarantee. Rates with " +
                boot + "; Wilson intervals assume independent rows."};
    t.rows.push_back({Cell::Text("score"), Cell::Text(trigger_score)});
    Cell tau = Cell::Number(ParamOr(db, run, "tau"), 4);
    t.rows.push_back({Cell::Text("tau"), tau});
    t.rows.push_back({Cell::Text("k"), Cell::Number(ParamOr(db, run, "tau_k"), 0)});
    t.rows.push_back({Cell::Text("B"), Cell::Number(ParamOr(db, run, "tau_B"), 0)});
    t.rows.push_back({Cell::Text("false-alarm rate (nominal test rows)"),
                      Boot(db, run, "trigger", "nominal", "rate")});
    t.rows.push_back({Cell::Text("false-alarm rate, Wilson"),
                      Boot(db, run, "trigger", "nominal", "rate", "wilson")});
    t.rows.push_back({Cell::Text("detection rate (all perturbed rows)"),
                      Boot(db, run, "trigger", "pooled", "rate")});
    t.rows.push_back({Cell::Text("detection rate, Wilson"),
                      Boot(db, run, "trigger", "pooled", "rate", "wilson")});
    rep.tables.push_back(std::move(t));
  }
  {
    Table t{"plant",
            "Grey-box plant identified on train transitions",
            {"Quantity", "Value"},
            {},
            "Standard errors from Ceres' covariance scaled by the residual variance."};
    auto num = [&](const char* label, const char* name, int digits) {
      t.rows.push_back({Cell::Text(label), Cell::Number(ParamOr(db, run, name), digits)});
    };
    num("k_p", "plant_kp", 6);
    num("k_p standard error", "plant_kp_se", -1);
    num("k_v", "plant_kv", 6);
    num("k_v standard error", "plant_kv_se", -1);
    num("one-step RMS residual (standardized)", "plant_rms", -1);
    num("one-step RMS residual (pixels)", "plant_rms_raw", -1);
    rep.tables.push_back(std::move(t));
  }
  if (figures) rep.figures = BuildFigures(db, run, trigger_score, families, rhos);
  return rep;
}

}  // namespace pcid::reports
