// The horizon-causal structure behind the direct/composed consistency d_consist (eq. 1): the
// h-step output ignores every later command, and Ceres' fits keep the structure.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "predictors/causal_fit.h"
#include "predictors/causal_mlp.h"
#include "stats/random.h"
#include "tests/predictors/causal_nets.h"

namespace pcid::predictors {
namespace {

using testing::Block;
using testing::CausalMlp;
using testing::CausalTheta;
using testing::kDa;
using testing::kDz;
using testing::kK;
using testing::kLayout;

// The h-step output does not change when any command after a~_{h-1} changes, and does change
// with the commands before it: for several architectures, with and without the linear path.
TEST(HorizonCausal, TheHStepOutputIgnoresEveryLaterCommand) {
  stats::Rng rng(7);
  for (const auto& [hidden, skip] : std::vector<std::pair<std::vector<int>, bool>>{
           {{}, true}, {{16}, true}, {{5}, false}, {{9}, false}, {{12, 9}, true}}) {
    const predictors::Mlp mlp = CausalMlp(hidden, skip);
    const std::vector<double> theta = CausalTheta(mlp, 11);
    ASSERT_TRUE(predictors::IsHorizonCausal(mlp, theta, kLayout));
    Eigen::VectorXd x(kLayout.inputs());
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.Uniform() * 2 - 1;
    for (int h = 1; h <= kK; ++h) {
      const Eigen::VectorXd out = Block(mlp, theta, x, h);
      Eigen::VectorXd later = x, earlier = x;
      for (int i = h; i < kK; ++i) later.segment(kDz + kDa * i, kDa).setRandom();
      EXPECT_EQ(Block(mlp, theta, later, h), out) << "h = " << h;
      // a~_{h-1} reaches block h - 1 through the linear path; without it only through a hidden
      // unit of degree h, which the quadratic degree spacing need not have.
      if (!skip) continue;
      earlier.segment(kDz + kDa * (h - 1), kDa) += Eigen::VectorXd::Constant(kDa, 0.5);
      EXPECT_GT((Block(mlp, theta, earlier, h) - out).norm(), 1e-9) << "h = " << h;
    }
    // A nonzero structurally-zero weight breaks the property and is caught.
    std::vector<double> broken = theta;
    const std::vector<std::uint8_t> mask = predictors::HorizonCausalMask(mlp, kLayout);
    for (std::size_t i = 0; i < mask.size(); ++i) {
      if (!mask[i]) {
        broken[i] = 0.1;
        break;
      }
    }
    EXPECT_FALSE(predictors::IsHorizonCausal(mlp, broken, kLayout));
  }
}

// The fit keeps the structure: every masked weight stays zero through Ceres' iterations.
TEST(HorizonCausal, FittedNetworksStayCausal) {
  stats::Rng rng(3);
  const int n = 100;
  Eigen::MatrixXd x(kLayout.inputs(), n), t(kLayout.outputs(), n);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.Uniform() * 2 - 1;
  for (int b = 0; b < n; ++b) {  // z~_h - z~_0 = sum of the first h commands, scaled
    Eigen::VectorXd z = Eigen::VectorXd::Zero(kDz);
    for (int h = 1; h <= kK; ++h) {
      z += 0.1 * x.col(b).segment(kDz + kDa * (h - 1), kDa) - 0.05 * z;
      t.col(b).segment(kDz * (h - 1), kDz) = z;
    }
  }
  for (const ceres::MinimizerType type : {ceres::LINE_SEARCH, ceres::TRUST_REGION}) {
    const predictors::Mlp mlp = CausalMlp({8}, true);
    predictors::FitOptions o;
    o.minimizer_type = type;
    o.max_iterations = 5;
    o.batch_size = 50;
    std::vector<double> theta;
    const predictors::FitSummary s =
        predictors::FitHorizonCausalMlp(mlp, kLayout, x, t, {}, o, 5, theta);
    EXPECT_LT(s.final_cost, s.initial_cost + 1e-12);
    EXPECT_TRUE(predictors::IsHorizonCausal(mlp, theta, kLayout));
  }
}

}  // namespace
}  // namespace pcid::predictors
