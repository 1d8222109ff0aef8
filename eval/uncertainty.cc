#include "eval/uncertainty.h"

#include <algorithm>
#include <map>
#include <set>

#include "db/queries.h"
#include "eval/protocol.h"
#include "stats/bootstrap.h"
#include "stats/intervals.h"
#include "stats/metrics.h"

namespace pcid::eval {

const std::vector<std::pair<std::string, std::string>>& PairedComparisons() {
  static const std::vector<std::pair<std::string, std::string>> kPairs = {
      {"d_max", "d_rms"},   {"r_spread", "d_rms"}, {"d_plant", "d_rms"},
      {"r_state", "d_rms"}, {"u", "d_rms"},        {"r_cmd", "d_rms"}};
  return kPairs;
}

namespace {

// The rows of one subset: indices into the run's labeled rows (same order for every channel).
struct Subset {
  std::string name;
  std::vector<std::size_t> rows;
};

}  // namespace

void WriteIntervals(db::ResultsStore& store, std::int64_t run_id, const IntervalOptions& o) {
  // Clusters: the run's test episodes.
  const std::map<std::int64_t, std::int32_t> cluster_of = db::TestEpisodeIndex(store.db(), run_id);
  const auto C = static_cast<std::int32_t>(cluster_of.size());
  const std::vector<std::string> channels = store.Channels(run_id);
  if (C == 0 || channels.empty()) return;

  // Labeled rows, in window order; every channel has the same rows.
  std::vector<std::int32_t> cluster;
  std::vector<std::uint8_t> positive;
  std::vector<std::string> family;
  std::vector<double> rho;
  std::map<std::string, std::vector<double>> values;
  for (const std::string& ch : channels) {
    const std::vector<db::ScoreRow> rows = store.Scores(run_id, ch, {"nominal", "perturbed"});
    std::vector<double>& v = values[ch];
    v.reserve(rows.size());
    const bool first = cluster.empty();
    for (const db::ScoreRow& r : rows) {
      v.push_back(r.value);
      if (first) {
        const auto it = cluster_of.find(r.episode);
        if (it == cluster_of.end()) {
          throw std::runtime_error("run " + std::to_string(run_id) + ": window " +
                                   std::to_string(r.window_id) + " is not from a test episode");
        }
        cluster.push_back(it->second);
        positive.push_back(r.role == "perturbed" ? 1 : 0);
        family.push_back(r.family.value_or(""));
        rho.push_back(r.rho.value_or(0.0));
      }
    }
    if (v.size() != cluster.size()) {
      throw std::runtime_error("channel " + ch + " does not score every labeled row");
    }
  }

  // Subsets: every negative row plus the subset's positives.
  std::vector<Subset> subsets;
  {
    std::map<std::string, std::vector<std::size_t>> positives;
    std::vector<std::size_t> negatives, all(cluster.size());
    for (std::size_t i = 0; i < cluster.size(); ++i) {
      all[i] = i;
      if (positive[i]) {
        positives["family:" + family[i]].push_back(i);
        positives[CellSubset(family[i], rho[i])].push_back(i);
      } else {
        negatives.push_back(i);
      }
    }
    subsets.push_back({"pooled", all});
    for (auto& [name, rows] : positives) {
      rows.insert(rows.end(), negatives.begin(), negatives.end());
      std::sort(rows.begin(), rows.end());
      subsets.push_back({name, std::move(rows)});
    }
  }

  const std::int64_t R = o.replicates;
  auto put = [&](const std::string& ch, const std::string& subset, const std::string& metric,
                 const std::string& method, double estimate, const stats::Interval& iv,
                 bool bootstrap) {
    db::IntervalRow row;
    row.run_id = run_id;
    row.channel = ch;
    row.subset = subset;
    row.metric = metric;
    row.method = method;
    row.level = o.level;
    if (std::isfinite(estimate)) row.estimate = estimate;
    if (iv.defined) {
      row.lower = iv.lower;
      row.upper = iv.upper;
    }
    if (bootstrap) {
      row.replicates = R;
      row.seed = static_cast<std::int64_t>(o.seed);
    }
    store.InsertInterval(row);
  };

  std::vector<double> counts;
  for (const Subset& sub : subsets) {
    std::vector<std::int32_t> cl(sub.rows.size());
    std::vector<std::uint8_t> pos(sub.rows.size());
    for (std::size_t k = 0; k < sub.rows.size(); ++k) {
      cl[k] = cluster[sub.rows[k]];
      pos[k] = positive[sub.rows[k]];
    }
    std::vector<stats::RankedScores> ranked;
    ranked.reserve(channels.size());
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> split;  // pos, neg
    for (const std::string& ch : channels) {
      std::vector<double> v(sub.rows.size());
      auto& [p, n] = split[ch];
      for (std::size_t k = 0; k < sub.rows.size(); ++k) {
        v[k] = values[ch][sub.rows[k]];
        (pos[k] ? p : n).push_back(v[k]);
      }
      ranked.emplace_back(v, pos, cl, C);
    }
    std::vector<const stats::RankedScores*> ptrs;
    for (const auto& r : ranked) ptrs.push_back(&r);
    stats::BootstrapOptions bo;
    bo.replicates = R;
    bo.seed = o.seed;
    bo.num_threads = o.num_threads;
    std::vector<std::vector<double>> auc, ap;
    stats::ClusterBootstrap(ptrs, bo, auc, ap);

    std::map<std::string, std::size_t> index;
    for (std::size_t k = 0; k < channels.size(); ++k) {
      const std::string& ch = channels[k];
      index[ch] = k;
      const auto& [p, n] = split[ch];
      const double a = stats::RocAuc(p, n), b = stats::AveragePrecision(p, n);
      put(ch, sub.name, "auc", "cluster_bootstrap", a, stats::PercentileInterval(auc[k], o.level),
          true);
      put(ch, sub.name, "ap", "cluster_bootstrap", b, stats::PercentileInterval(ap[k], o.level),
          true);
      std::vector<double> jack_auc, jack_ap;
      stats::ClusterJackknife(ranked[k], jack_auc, jack_ap);
      put(ch, sub.name, "auc", "bca", a, stats::BcaInterval(auc[k], a, jack_auc, o.level), true);
      put(ch, sub.name, "ap", "bca", b, stats::BcaInterval(ap[k], b, jack_ap, o.level), true);
      const stats::DeLongResult d = stats::DeLong(p, n, o.level);
      put(ch, sub.name, "auc", "delong", a, d.interval, false);
    }
    // Paired differences on shared replicates, and the paired DeLong test.
    for (const auto& [ca, cb] : PairedComparisons()) {
      if (!index.count(ca) || !index.count(cb)) continue;
      const std::size_t ka = index[ca], kb = index[cb];
      const std::string name = ca + "-" + cb;
      for (int m = 0; m < 2; ++m) {
        const auto& reps = m == 0 ? auc : ap;
        std::vector<double> diff(static_cast<std::size_t>(R));
        for (std::int64_t r = 0; r < R; ++r) {
          diff[std::size_t(r)] = reps[ka][std::size_t(r)] - reps[kb][std::size_t(r)];
        }
        const auto& [pa, na] = split[ca];
        const auto& [pb, nb] = split[cb];
        const double est = m == 0
                               ? stats::RocAuc(pa, na) - stats::RocAuc(pb, nb)
                               : stats::AveragePrecision(pa, na) - stats::AveragePrecision(pb, nb);
        put(name, sub.name, m == 0 ? "auc" : "ap", "cluster_bootstrap", est,
            stats::PercentileInterval(diff, o.level), true);
      }
      const auto& [pa, na] = split[ca];
      const auto& [pb, nb] = split[cb];
      const stats::PairedDeLongResult t = stats::PairedDeLong(pa, na, pb, nb, o.level);
      put(name, sub.name, "auc", "delong", t.difference, t.interval, false);
      store.InsertPairedTest({run_id, ca, cb, sub.name, "delong", t.auc_a, t.auc_b, t.difference,
                              t.variance, t.z, t.p_value});
    }

    // The trigger's rates: detection on the subset's positives (false alarms on the negatives,
    // once, as subset 'nominal').
    if (index.count("trigger")) {
      const std::vector<double>& trig = values["trigger"];
      std::vector<double> k_c(static_cast<std::size_t>(C), 0.0),
          n_c(static_cast<std::size_t>(C), 0.0);
      std::vector<double> fk_c(static_cast<std::size_t>(C), 0.0),
          fn_c(static_cast<std::size_t>(C), 0.0);
      double k = 0, n = 0, fk = 0, fn = 0;
      for (std::size_t row : sub.rows) {
        const auto c = static_cast<std::size_t>(cluster[row]);
        if (positive[row]) {
          k_c[c] += trig[row];
          n_c[c] += 1;
          k += trig[row];
          n += 1;
        } else {
          fk_c[c] += trig[row];
          fn_c[c] += 1;
          fk += trig[row];
          fn += 1;
        }
      }
      auto rate_intervals = [&](const std::string& subset, double kk, double nn,
                                const std::vector<double>& kc, const std::vector<double>& nc) {
        std::vector<double> reps(static_cast<std::size_t>(R));
        for (std::int64_t r = 0; r < R; ++r) {
          stats::ReplicateCounts(o.seed, r, C, counts);
          double num = 0, den = 0;
          for (std::int32_t c = 0; c < C; ++c) {
            num += counts[std::size_t(c)] * kc[std::size_t(c)];
            den += counts[std::size_t(c)] * nc[std::size_t(c)];
          }
          reps[std::size_t(r)] = den > 0 ? num / den : std::nan("");
        }
        const double est = nn > 0 ? kk / nn : std::nan("");
        put("trigger", subset, "rate", "wilson", est, stats::WilsonInterval(kk, nn, o.level),
            false);
        put("trigger", subset, "rate", "cluster_bootstrap", est,
            stats::PercentileInterval(reps, o.level), true);
      };
      rate_intervals(sub.name, k, n, k_c, n_c);
      if (sub.name == "pooled") rate_intervals("nominal", fk, fn, fk_c, fn_c);
    }
  }
}

}  // namespace pcid::eval
