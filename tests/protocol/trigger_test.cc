// The trigger's threshold index: the order statistic of the calibration scores that becomes tau.
#include <gtest/gtest.h>

#include "eval/protocol/run.h"

namespace pcid::eval {
namespace {

TEST(Trigger, ThresholdIndexForSeveralB) {
  EXPECT_EQ(ThresholdIndex(600, 0.95), 571);  // the paper's 571st ordered score
  EXPECT_EQ(ThresholdIndex(1, 0.95), 1);
  EXPECT_EQ(ThresholdIndex(2, 0.95), 2);
  EXPECT_EQ(ThresholdIndex(21, 0.95), 20);    // 0.95 * 20 = 19 exactly
  EXPECT_EQ(ThresholdIndex(100, 0.95), 96);   // ceil(94.05) = 95
  EXPECT_EQ(ThresholdIndex(101, 0.95), 96);   // 0.95 * 100 = 95 exactly
  EXPECT_EQ(ThresholdIndex(1000, 0.9), 901);  // ceil(899.1) = 900
}

}  // namespace
}  // namespace pcid::eval
