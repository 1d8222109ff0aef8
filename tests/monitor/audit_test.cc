// The channels that complete the paper's Table 1 signal rows, on hand-made cases: the
// engineering constraint c_limit against its normalised-violation definition, and the
// direct/composed consistency d_consist (eq. 1) against explicit direct and composed calls of a
// horizon-causal network (its structure: tests/predictors/causal_test.cc).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "eval/monitor/channels.h"
#include "eval/monitor/consistency.h"
#include "eval/monitor/limits.h"
#include "predictors/causal_mlp.h"
#include "stats/random.h"
#include "tests/predictors/causal_nets.h"

namespace pcid::eval {
namespace {

using testing::Block;
using testing::CausalMlp;
using testing::CausalTheta;
using testing::kDa;
using testing::kDz;
using testing::kK;
using testing::kLayout;

// ---- c_limit -------------------------------------------------------------------------------

ConstraintLimits Workspace512() { return {{0.0}, {512.0}, {0.0}, {512.0}, 0.0}; }

Eigen::MatrixXd Inside(int rows) {
  Eigen::MatrixXd m(rows, 2);
  for (int i = 0; i < rows; ++i) m.row(i) << 10.0 + 3 * i, 500.0 - 2 * i;
  return m;
}

TEST(LimitScore, ZeroInsideTheWorkspaceAndOnItsEdges) {
  Eigen::MatrixXd z = Inside(kK + 1), a = Inside(kK);
  EXPECT_EQ(LimitScore(Workspace512(), z, a), 0.0);
  z(3, 0) = 0.0;  // on the bound: not a violation
  a(2, 1) = 512.0;
  EXPECT_EQ(LimitScore(Workspace512(), z, a), 0.0);
  EXPECT_EQ(LimitScore(ConstraintLimits{}, z * 1e6, a * -1e6), 0.0);  // nothing declared
}

TEST(LimitScore, IsTheLargestViolationNormalisedByItsLimitsScale) {
  Eigen::MatrixXd z = Inside(kK + 1), a = Inside(kK);
  z(4, 1) = 512.0 + 25.6;  // 0.05 of the range above
  a(6, 0) = -51.2;         // 0.1 of the range below: the largest
  EXPECT_DOUBLE_EQ(LimitScore(Workspace512(), z, a), 51.2 / 512.0);
  // Per-coordinate bounds: coordinate 1 of the states has range [0, 100].
  ConstraintLimits per = Workspace512();
  per.state_lower = {0.0, 0.0};
  per.state_upper = {512.0, 100.0};
  z = Inside(kK + 1).array() * 0.1;  // every state inside both ranges
  a = Inside(kK);
  z(2, 1) = 130.0;  // 30 above a range of 100
  EXPECT_DOUBLE_EQ(LimitScore(per, z, a), 0.3);
  // A displacement limit D = 10 per step: a step of length 12.5 violates it by 25 %.
  ConstraintLimits step = Workspace512();
  step.max_step = 10.0;
  z = Eigen::MatrixXd::Constant(kK + 1, 2, 100.0);
  z.row(5) << 100.0 + 7.5, 100.0 + 10.0;  // step 4 -> 5 has length 12.5, step 5 -> 6 too
  EXPECT_DOUBLE_EQ(LimitScore(step, z, a), 0.25);
}

TEST(LimitScore, RejectsUnusableLimits) {
  std::string why;
  EXPECT_TRUE(Workspace512().IsValid(2, 2, &why));
  ConstraintLimits bad = Workspace512();
  bad.state_upper = {-1.0};
  EXPECT_FALSE(bad.IsValid(2, 2, &why));
  bad = Workspace512();
  bad.command_lower = {0.0, 0.0, 0.0};
  bad.command_upper = {1.0, 1.0, 1.0};
  EXPECT_FALSE(bad.IsValid(2, 2, &why));
  EXPECT_NE(why.find("limits.command"), std::string::npos);
}

// ---- d_consist -----------------------------------------------------------------------------

ModelSet ConsistencyModels(const predictors::Mlp& mlp, const std::vector<double>& theta) {
  ModelSet m;
  m.shape = ProposalShape{kDz, kDa, kK, 2};
  m.consistency.enabled = true;
  m.consistency.net = NetModel{mlp, theta};
  m.consistency.splits = {{2, 3}, {4, 4}, {1, 1}};
  m.consistency.tolerance = {0.5, 2.0, 0.25};
  return m;
}

// Delta_{h,k,s} is ||phi_{h+k}(z~_s, a~_{s:}) - phi_k(phi_h(z~_s, a~_{s:}), a~_{s+h:})||, each
// call made here on its own input with every later command zero; d_consist the max over splits
// of max_s Delta / eps.
TEST(Consistency, ResidualsAreTheDirectAndComposedCallsDifference) {
  const predictors::Mlp mlp = CausalMlp({10}, true);
  const std::vector<double> theta = CausalTheta(mlp, 21);
  const ModelSet m = ConsistencyModels(mlp, theta);
  ConsistencyEvaluator ev(m);
  stats::Rng rng(4);
  Window w(m.shape);
  for (Eigen::Index i = 0; i < w.z.size(); ++i) w.z.data()[i] = rng.Uniform();
  for (Eigen::Index i = 0; i < w.a.size(); ++i) w.a.data()[i] = rng.Uniform();
  std::vector<double> raw(m.consistency.splits.size());
  ev.Evaluate(w, raw.data());
  auto phi = [&](const Eigen::VectorXd& z, int from, int l) {  // phi_l(z, a~_{from:from+l-1})
    Eigen::VectorXd x = Eigen::VectorXd::Zero(kLayout.inputs());
    x.head(kDz) = z;
    for (int i = 0; i < l; ++i) x.segment(kDz + kDa * i, kDa) = w.a.row(from + i).transpose();
    return Eigen::VectorXd(z + Block(mlp, theta, x, l));
  };
  double score = 0;
  for (std::size_t q = 0; q < m.consistency.splits.size(); ++q) {
    const int h = m.consistency.splits[q].h, k = m.consistency.splits[q].k;
    ASSERT_EQ(ev.values(q).size(), kK - h - k + 1);
    double worst = 0;
    for (int s = 0; s + h + k <= kK; ++s) {
      const Eigen::VectorXd z = w.z.row(s).transpose();
      const double delta = (phi(z, s, h + k) - phi(phi(z, s, h), s + h, k)).norm();
      EXPECT_NEAR(ev.values(q)[s], delta, 1e-12) << h << "," << k << " s = " << s;
      worst = std::max(worst, delta);
    }
    EXPECT_NEAR(raw[q], worst, 1e-12);
    score = std::max(score, worst / m.consistency.tolerance[q]);
  }
  EXPECT_NEAR(ConsistencyScore(raw.data(), m.consistency.tolerance), score, 1e-12);
}

// A predictor whose direct and composed calls agree exactly (the identity, phi_l(z) = z) has
// d_consist = 0 on any proposal.
TEST(Consistency, AnExactSemigroupScoresZero) {
  const predictors::Mlp mlp = CausalMlp({4}, true);
  const ModelSet m =
      ConsistencyModels(mlp, std::vector<double>(std::size_t(mlp.num_parameters()), 0.0));
  ConsistencyEvaluator ev(m);
  Window w(m.shape);
  w.z.setRandom();
  w.a.setRandom();
  std::vector<double> raw(m.consistency.splits.size());
  ev.Evaluate(w, raw.data());
  EXPECT_EQ(ConsistencyScore(raw.data(), m.consistency.tolerance), 0.0);
}

}  // namespace
}  // namespace pcid::eval
