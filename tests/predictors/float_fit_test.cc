// The single-precision line-search objective (predictors/mlp_float.h): the double objective up to
// float rounding, with bits that do not depend on the thread count, and a fit that converges.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "predictors/fit.h"
#include "predictors/mlp_cost.h"
#include "predictors/mlp_float.h"

namespace pcid::predictors {
namespace {

struct Problem {
  Mlp mlp;
  Eigen::MatrixXd x, t;
  Eigen::VectorXd weights;
  std::vector<double> theta;
};

Problem MakeProblem(Activation act, bool skip) {
  MlpArchitecture a;
  a.inputs = 5;
  a.hidden = {24, 16};
  a.outputs = 3;
  a.activation = act;
  a.linear_skip = skip;
  Problem p{Mlp(a), Eigen::MatrixXd(5, 700), Eigen::MatrixXd(3, 700), Eigen::VectorXd(3), {}};
  std::mt19937_64 g(7);
  std::normal_distribution<double> n;
  for (Eigen::Index i = 0; i < p.x.size(); ++i) p.x.data()[i] = n(g);
  p.t = (p.x.topRows(3).array().sin() + 0.1 * p.x.bottomRows(3).array()).matrix();
  p.weights << 1.0, 1.25, 1.5;
  p.theta.resize(p.mlp.num_parameters());
  for (double& v : p.theta) v = 0.3 * n(g);
  return p;
}

TEST(FloatLeastSquares, IsTheDoubleObjectiveUpToFloatRounding) {
  for (Activation act : {Activation::kTanh, Activation::kSilu}) {
    for (bool skip : {false, true}) {
      const Problem p = MakeProblem(act, skip);
      const int P = p.mlp.num_parameters();
      MlpLeastSquaresFunction exact(&p.mlp, &p.x, &p.t, &p.weights, 0.01, 64);
      FloatLeastSquares single(&p.mlp, p.x, p.t, &p.weights, 0.01, 64, 1);
      double c_exact = 0, c_single = 0;
      std::vector<double> g_exact(P), g_single(P);
      ASSERT_TRUE(exact.Evaluate(p.theta.data(), &c_exact, g_exact.data()));
      ASSERT_TRUE(single.Evaluate(p.theta.data(), &c_single, g_single.data()));
      EXPECT_NEAR(c_single, c_exact, 1e-5 * c_exact);
      const Eigen::Map<Eigen::VectorXd> ge(g_exact.data(), P), gs(g_single.data(), P);
      EXPECT_LT((gs - ge).norm(), 1e-4 * ge.norm());
    }
  }
}

TEST(FloatLeastSquares, BitsDoNotDependOnTheThreadCount) {
  const Problem p = MakeProblem(Activation::kSilu, true);
  const int P = p.mlp.num_parameters();
  std::vector<double> reference;
  double reference_cost = 0;
  for (int threads : {1, 2, 3, 8}) {
    FloatLeastSquares f(&p.mlp, p.x, p.t, nullptr, 0.0, 50, threads);
    double c = 0;
    std::vector<double> g(P);
    ASSERT_TRUE(f.Evaluate(p.theta.data(), &c, g.data()));
    if (reference.empty()) {
      reference = g;
      reference_cost = c;
    }
    EXPECT_EQ(g, reference) << threads << " threads";
    EXPECT_EQ(c, reference_cost) << threads << " threads";
  }
}

TEST(FloatLeastSquares, ALineSearchFitConvergesAsTheDoubleOneDoes) {
  const Problem p = MakeProblem(Activation::kTanh, true);
  FitOptions o;
  o.minimizer_type = ceres::LINE_SEARCH;
  o.max_iterations = 20000;  // a cap: both fits end by the tolerance
  o.function_tolerance = 1e-5;
  o.l2 = 1e-3;
  std::vector<double> theta_double, theta_single;
  const FitSummary d = FitMlp(p.mlp, p.x, p.t, p.weights, o, 3, theta_double);
  o.single_precision = true;
  o.num_threads = 2;
  const FitSummary s = FitMlp(p.mlp, p.x, p.t, p.weights, o, 3, theta_single);
  EXPECT_EQ(s.termination, "CONVERGENCE") << s.message;
  EXPECT_EQ(d.termination, "CONVERGENCE") << d.message;
  std::printf("double: %d iterations, cost %.6g; single: %d iterations, cost %.6g\n",
              int(d.iterations), d.final_cost, int(s.iterations), s.final_cost);
  EXPECT_LT(s.final_cost, 0.05 * s.initial_cost);
  EXPECT_LT(d.final_cost, 0.05 * d.initial_cost);
  // Both stop by the relative function tolerance in the same flat valley, at points that depend
  // on the machine's rounding (measured: 0.0497 double against 0.0564 single on an AMD EPYC,
  // within 10 % of each other on the AVX-512 machine the test was written on).
  EXPECT_NEAR(s.final_cost, d.final_cost, 0.25 * d.final_cost);
}

}  // namespace
}  // namespace pcid::predictors
