// The replication study's hypotheses file is validated before anything runs: the shipped file
// loads with every override valid, and malformed files are rejected with the reason. Running a
// study and its report: tests/e2e/replicate_test.cc.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "eval/config/config.h"
#include "eval/runner/replicate.h"
#include "tests/common/test_util.h"

namespace pcid {
namespace {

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
      EXPECT_EQ(c.compat.scale_differences, eval::ScaleDifferences::kConcatenated);
      EXPECT_EQ(c.compat.training_transitions, eval::TrainingTransitions::kWithinEpisodes);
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

}  // namespace
}  // namespace pcid
