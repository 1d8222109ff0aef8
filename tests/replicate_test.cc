// `pcid replicate`: the hypotheses file is validated before anything runs, every (hypothesis,
// seed) becomes one labelled run with the hypothesis' switches in its stored parameters, a study
// continues where it stopped, and the replication report's numbers are the database's.
#include "eval/runner/replicate.h"

#include <gtest/gtest.h>

#include <sstream>

#include "db/queries.h"
#include "db/results_store.h"
#include "db/schema.h"
#include "eval/config/config.h"
#include "eval/runner/run_lifecycle.h"
#include "reports/replication.h"
#include "tests/test_util.h"

namespace pcid {
namespace {

const std::string kBase = testing::SmallRunConfig("seed = 0\nnum_threads = 1\n");

eval::Config Base(const std::string& dir) {
  testing::WriteText(dir + "/base.toml", kBase);
  eval::Config c = eval::LoadConfigFile(dir + "/base.toml");
  c.db = dir + "/study.sqlite";
  return c;
}

std::string StudyError(const std::string& text) {
  const std::string dir = testing::MakeTempDir("pcid-replicate-bad");
  testing::WriteText(dir + "/h.toml", text);
  try {
    eval::LoadReplicationStudy(dir + "/h.toml", eval::DefaultConfig());
  } catch (const eval::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ReplicationStudy, TheShippedHypothesesFileLoadsAndEveryOverrideIsValid) {
  const eval::ReplicationStudy study = eval::LoadReplicationStudy(
      std::string(PCID_SOURCE_DIR) + "/configs/replication.toml", eval::DefaultConfig());
  EXPECT_EQ(study.seeds, (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));
  ASSERT_GE(study.hypotheses.size(), 6u);
  EXPECT_EQ(study.hypotheses.front().name, "text");
  EXPECT_TRUE(study.hypotheses.front().overrides.empty());
  for (const eval::Hypothesis& h : study.hypotheses) {
    EXPECT_FALSE(h.description.empty()) << h.name;
    const eval::Config start =
        h.config.empty() ? eval::DefaultConfig() : eval::LoadConfigFile(h.config);
    const eval::Config c = eval::ApplyOverrides(start, h.overrides, h.name);
    if (h.name == "scales") {
      EXPECT_EQ(c.compat.scale_differences, "concatenated");
      EXPECT_EQ(c.compat.training_transitions, "within_episodes");
    }
    if (h.name == "paper_arch") {
      EXPECT_EQ(h.seeds, (std::vector<std::uint64_t>{0}));
      EXPECT_EQ(c.ensemble.hidden, (std::vector<int>{256, 256, 256, 256}));
    }
  }
}

TEST(ReplicationStudy, MalformedFilesAreRejectedBeforeAnythingRuns) {
  EXPECT_NE(StudyError("seeds = [0]\n").find("no [[hypothesis]]"), std::string::npos);
  EXPECT_NE(StudyError("[[hypothesis]]\ndescription = \"x\"\n").find("needs a name"),
            std::string::npos);
  EXPECT_NE(StudyError("[[hypothesis]]\nname = \"a\"\ncolour = 1\n").find("colour: unknown key"),
            std::string::npos);
  EXPECT_NE(StudyError("[[hypothesis]]\nname = \"a\"\n[[hypothesis]]\nname = \"a\"\n")
                .find("declared twice"),
            std::string::npos);
  const std::string bad_key = StudyError(
      "[[hypothesis]]\nname = \"a\"\noverrides = { \"compat.scale_diferences\" = \"x\" }\n");
  EXPECT_NE(bad_key.find("hypothesis a"), std::string::npos) << bad_key;
  EXPECT_NE(bad_key.find("scale_diferences"), std::string::npos) << bad_key;
  const std::string bad_value = StudyError(
      "[[hypothesis]]\nname = \"a\"\noverrides = { \"compat.delay_rounding\" = \"up\" }\n");
  EXPECT_NE(bad_value.find("delay_rounding"), std::string::npos) << bad_value;
  EXPECT_NE(StudyError("seeds = [-1]\n[[hypothesis]]\nname = \"a\"\n").find("non-negative"),
            std::string::npos);
}

TEST(ReplicationStudy, RunsEachHypothesisPerSeedContinuesAndReportsFromTheDatabase) {
  const std::string dir = testing::MakeTempDir("pcid-replicate");
  const eval::Config base = Base(dir);
  testing::WriteText(dir + "/h.toml", R"(
seeds = [3, 4]
[[hypothesis]]
name = "text"
description = "the text"
[[hypothesis]]
name = "half_even"
description = "delay rounding half to even"
overrides = { "compat.delay_rounding" = "half_even", "protocol.rho" = [0.5, 1.5] }
seeds = [3]
)");
  const eval::ReplicationStudy study = eval::LoadReplicationStudy(dir + "/h.toml", base);
  std::ostringstream log;
  EXPECT_EQ(eval::RunReplicationStudy(study, base, {"half_even"}, log), 1);
  EXPECT_EQ(eval::RunReplicationStudy(study, base, {}, log), 2);  // half_even seed 3 is done
  EXPECT_EQ(eval::RunReplicationStudy(study, base, {}, log), 0);

  db::ResultsStore store(base.db);
  const auto groups = db::CompleteRunsByLabel(store.db());
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].first, "half_even");
  ASSERT_EQ(groups[0].second.size(), 1u);
  ASSERT_EQ(groups[1].second.size(), 2u);
  const std::int64_t half_even = groups[0].second[0];
  EXPECT_EQ(db::TextParam(store.db(), half_even, "compat_delay_rounding"), "half_even");
  EXPECT_EQ(db::PerturbedRhos(store.db(), half_even), (std::vector<double>{0.5, 1.5}));
  EXPECT_EQ(db::TextParam(store.db(), groups[1].second[0], "compat_delay_rounding"), "half_away");

  reports::ReplicationOptions ro;
  ro.hypotheses = {"text", "half_even"};
  ro.replicates = 40;
  const reports::Report report = reports::BuildReplicationReport(store.db(), ro);
  ASSERT_FALSE(report.tables.empty());
  const reports::Table& table3 = report.tables.front();
  // d_rms under "text": the mean of the two runs' stored pooled AUCs.
  const double expected = (*db::Metric(store.db(), groups[1].second[0], "d_rms",
                                       std::string(db::subset::kPooled), "auc") +
                           *db::Metric(store.db(), groups[1].second[1], "d_rms",
                                       std::string(db::subset::kPooled), "auc")) /
                          2.0;
  bool found = false;
  for (const auto& row : table3.rows) {
    if (row[1].text != "text" || row[0].text.find("d_rms") == std::string::npos) continue;
    found = true;
    EXPECT_EQ(row[2].value, 2.0);
    EXPECT_DOUBLE_EQ(row[4].value, expected);
    EXPECT_LE(row[4].lower, row[4].value);
    EXPECT_GE(row[4].upper, row[4].value);
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace pcid
