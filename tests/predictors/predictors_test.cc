#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cstring>

#include "predictors/activation.h"
#include "predictors/fit.h"
#include "predictors/mlp.h"
#include "predictors/mlp_cost.h"
#include "predictors/plant_fit.h"
#include "stats/random.h"

namespace pcid::predictors {
namespace {

std::vector<double> RandomTheta(const Mlp& mlp, std::uint64_t seed, double scale = 0.7) {
  stats::Rng rng(seed);
  std::vector<double> theta(static_cast<std::size_t>(mlp.num_parameters()));
  for (double& t : theta) t = scale * rng.Normal();
  return theta;
}

Eigen::MatrixXd RandomMatrix(int rows, int cols, std::uint64_t seed) {
  stats::Rng rng(seed);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.Normal();
  return m;
}

// The analytic Jacobian of each cost function against Ceres' numeric differentiation.
class MlpJacobian : public ::testing::TestWithParam<std::tuple<Activation, bool, int>> {};

TEST_P(MlpJacobian, MatchesNumericDifferentiation) {
  const auto [act, skip, depth] = GetParam();
  MlpArchitecture arch{3, std::vector<int>(static_cast<std::size_t>(depth), 5), 2, act, skip};
  const Mlp mlp(arch);
  const Eigen::MatrixXd x = RandomMatrix(3, 7, 1), t = RandomMatrix(2, 7, 2);
  const Eigen::VectorXd sqrt_w = Eigen::Vector2d(1.0, std::sqrt(1.5));
  MlpBatchCost cost(&mlp, x, t, &sqrt_w);
  std::vector<double> theta = RandomTheta(mlp, 3);
  std::vector<const ceres::Manifold*> manifolds = {nullptr};
  ceres::NumericDiffOptions nd;
  ceres::GradientChecker checker(&cost, &manifolds, nd);
  ceres::GradientChecker::ProbeResults results;
  const double* params[] = {theta.data()};
  EXPECT_TRUE(checker.Probe(params, 1e-7, &results)) << results.error_log;
  EXPECT_LT(results.maximum_relative_error, 1e-7);
}

INSTANTIATE_TEST_SUITE_P(Architectures, MlpJacobian,
                         ::testing::Combine(::testing::Values(Activation::kTanh, Activation::kSilu),
                                            ::testing::Bool(), ::testing::Values(0, 1, 2)));

TEST(L2Cost, JacobianMatchesNumericDifferentiation) {
  L2Cost cost(6, 0.3);
  std::vector<double> theta = {0.1, -2, 3, 0.5, 7, -1};
  std::vector<const ceres::Manifold*> manifolds = {nullptr};
  ceres::GradientChecker checker(&cost, &manifolds, ceres::NumericDiffOptions());
  ceres::GradientChecker::ProbeResults results;
  const double* params[] = {theta.data()};
  EXPECT_TRUE(checker.Probe(params, 1e-8, &results)) << results.error_log;
}

TEST(MlpLeastSquaresFunction, GradientMatchesJacobianTransposeResidual) {
  MlpArchitecture arch{4, {6, 3}, 3, Activation::kSilu, true};
  const Mlp mlp(arch);
  const Eigen::MatrixXd x = RandomMatrix(4, 11, 4), t = RandomMatrix(3, 11, 5);
  const Eigen::VectorXd w = Eigen::Vector3d(1.0, 1.25, 1.5);
  std::vector<double> theta = RandomTheta(mlp, 6);
  MlpLeastSquaresFunction f(&mlp, &x, &t, &w, 0.01, 4);  // batches of 4: 4 + 4 + 3
  std::vector<double> grad(theta.size());
  double cost = 0;
  ASSERT_TRUE(f.Evaluate(theta.data(), &cost, grad.data()));
  // Central differences of the cost.
  for (std::size_t i = 0; i < theta.size(); ++i) {
    std::vector<double> tp = theta, tm = theta;
    const double h = 1e-6;
    tp[i] += h;
    tm[i] -= h;
    double cp, cm;
    f.Evaluate(tp.data(), &cp, nullptr);
    f.Evaluate(tm.data(), &cm, nullptr);
    EXPECT_NEAR(grad[i], (cp - cm) / (2 * h), 1e-6 * (1 + std::abs(grad[i]))) << i;
  }
  // Same cost as the residual form.
  const Eigen::VectorXd sqrt_w = w.cwiseSqrt();
  MlpBatchCost residual_form(&mlp, x, t, &sqrt_w);
  Eigen::VectorXd r(33);
  const double* params[] = {theta.data()};
  residual_form.Evaluate(params, r.data(), nullptr);
  const double l2 =
      0.5 * 0.01 * Eigen::Map<Eigen::VectorXd>(theta.data(), theta.size()).squaredNorm();
  EXPECT_NEAR(cost, 0.5 * r.squaredNorm() + l2, 1e-12);
}

TEST(FitMlp, RecoversKnownWeightsFromAPerturbedStart) {
  // No linear path: with it, small hidden weights are nearly collinear with S x and the weights
  // are only weakly identified.
  MlpArchitecture arch{2, {4}, 2, Activation::kTanh, false};
  const Mlp mlp(arch);
  // Well-separated units, so the weights are identified (up to symmetries a near start avoids).
  // Layout: W_1 (4 x 2, column-major), b_1, W_2 (2 x 4, column-major), b_2.
  const std::vector<double> truth = {1.0, -0.7, 0.4,  1.3,  -0.5, 0.9, 1.2, 0.3,   // W_1
                                     0.2, -0.3, 0.5,  -0.1,                        // b_1
                                     0.8, -0.5, -1.1, 0.7,  0.6,  1.2, 0.9, -0.4,  // W_2
                                     0.1, -0.2};                                   // b_2
  ASSERT_EQ(static_cast<int>(truth.size()), mlp.num_parameters());
  const Eigen::MatrixXd x = RandomMatrix(2, 400, 10);
  Eigen::MatrixXd t(2, 400);
  Mlp::Workspace ws;
  mlp.Forward(truth.data(), x, t, ws);
  std::vector<double> theta = truth;
  stats::Rng rng(13);
  for (double& v : theta) v += 0.05 * rng.Normal();
  FitOptions o;
  o.warm_start = true;
  o.max_iterations = 100;
  o.linear_solver_type = ceres::DENSE_QR;  // normal equations square the conditioning: QR
  const FitSummary s = FitMlp(mlp, x, t, Eigen::VectorXd(), o, 0, theta);
  EXPECT_GT(s.initial_cost, 1e-3);
  EXPECT_LT(s.final_cost, 1e-18) << s.message;
  for (std::size_t i = 0; i < truth.size(); ++i) EXPECT_NEAR(theta[i], truth[i], 1e-7) << i;
}

TEST(FitMlp, FromRandomStartFitsANetworkFunctionClosely) {
  MlpArchitecture arch{2, {8}, 1, Activation::kTanh, true};
  const Mlp mlp(arch);
  const Eigen::MatrixXd x = RandomMatrix(2, 500, 14);
  Eigen::MatrixXd t = (x.row(0).array() * 1.5).tanh() - 0.5 * x.row(1).array() * x.row(0).array();
  std::vector<double> theta;
  FitOptions o;
  o.max_iterations = 100;
  const FitSummary s = FitMlp(mlp, x, t, Eigen::VectorXd(), o, 3, theta);
  EXPECT_LT(s.final_cost, 1e-3 * s.initial_cost) << s.message;
}

TEST(FitMlp, LinearPathIsExactAfterLinearInitAndLbfgsMatches) {
  MlpArchitecture arch{3, {5}, 2, Activation::kTanh, true};
  const Mlp mlp(arch);
  const Eigen::MatrixXd x = RandomMatrix(3, 300, 12);
  Eigen::MatrixXd S(2, 3);
  S << 1, -2, 0.5, 0.25, 3, -1;
  const Eigen::MatrixXd t = (S * x).colwise() + Eigen::Vector2d(0.3, -0.7);
  for (const ceres::MinimizerType minimizer : {ceres::TRUST_REGION, ceres::LINE_SEARCH}) {
    std::vector<double> theta;
    FitOptions o;
    o.minimizer_type = minimizer;
    o.max_iterations = 30;
    const FitSummary s = FitMlp(mlp, x, t, Eigen::VectorXd(), o, 1, theta);
    EXPECT_EQ(s.minimizer, minimizer == ceres::TRUST_REGION ? "levenberg_marquardt" : "lbfgs");
    EXPECT_LT(s.final_cost, 1e-12) << s.minimizer << ": " << s.message;
    EXPECT_EQ(s.num_parameters, mlp.num_parameters());
    EXPECT_EQ(s.num_residuals, 600);
  }
}

// Options check themselves, as Ceres' Solver::Options does: a batch size of 0 used to make the
// gradient loop spin forever; now it is an error before any work.
TEST(FitOptions, IsValidRejectsWhatWouldHangOrFailInCeres) {
  FitOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.batch_size = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("batch_size"), std::string::npos);
  const Mlp mlp(MlpArchitecture{2, {3}, 1, Activation::kTanh, true});
  const Eigen::MatrixXd x = RandomMatrix(2, 50, 3), t = RandomMatrix(1, 50, 4);
  std::vector<double> theta;
  for (const ceres::MinimizerType m : {ceres::TRUST_REGION, ceres::LINE_SEARCH}) {
    o.minimizer_type = m;
    EXPECT_THROW(FitMlp(mlp, x, t, Eigen::VectorXd(), o, 0, theta), std::invalid_argument);
  }
  EXPECT_THROW(MlpLeastSquaresFunction(&mlp, &x, &t, nullptr, 0.0, 0), std::invalid_argument);
  o = FitOptions{};
  o.linear_solver_type = ceres::SPARSE_SCHUR;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("linear_solver"), std::string::npos);
  o = FitOptions{};
  o.function_tolerance = -1.0;  // Ceres' own check
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_FALSE(error.empty());
  PlantFitOptions p;
  EXPECT_TRUE(p.IsValid(&error));
  p.plant.substeps = 0;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("substeps"), std::string::npos);
}

TEST(PlantModel, TwoSampleFormPredictsThePlantExactly) {
  PdPlantOptions o;
  const PeriodMap<double> m = ComputePeriodMap<double>(100.0, 20.0, o);
  Eigen::Vector2d x(3, -1), v(40, 7), a0(10, 2), a1(12, 5), a2(0, 0);
  const Eigen::Vector2d x0 = x;
  PdPlantStep<double>(100.0, 20.0, o, a0, x, v);
  const Eigen::Vector2d x1 = x;
  PdPlantStep<double>(100.0, 20.0, o, a1, x, v);
  const Eigen::Array2d pred = PredictNextPosition<double, Eigen::Array2d>(m, x0.array(), a0.array(),
                                                                          x1.array(), a1.array());
  EXPECT_NEAR((pred.matrix() - x).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace pcid::predictors

namespace pcid::predictors {
namespace {

// The activation kernels give Eigen's array-expression bits on every lane and path: SSE2, AVX2
// and AVX-512F (where the processor has them) and the scalar last element, over the whole range an
// MLP sees, saturation and tiny values included.
TEST(Activation, KernelsAreBitIdenticalToEigenExpressions) {
  stats::Rng rng(99);
  std::vector<double> values = {0.0,    -0.0,  1e-300, -1e-300, 1e-17,  354.0, -354.0, 355.5,
                                -355.5, 709.0, -709.0, 720.0,   -720.0, 1e5,   -1e5};
  for (int i = 0; i < 200000; ++i) {
    const double scale = std::pow(10.0, rng.Uniform() * 6 - 4);  // 1e-4 .. 1e2
    values.push_back((2 * rng.Uniform() - 1) * scale);
  }
  for (const std::size_t n : {values.size(), values.size() - 1}) {  // even, and odd with a tail
    const Eigen::Map<const Eigen::ArrayXd> pre(values.data(), static_cast<Eigen::Index>(n));
    const Eigen::ArrayXd tanh_e = 1.0 - 2.0 / ((2.0 * pre).exp() + 1.0);
    const Eigen::ArrayXd tanh_slope_e = 1.0 - tanh_e.square();
    const Eigen::ArrayXd sig = 1.0 / (1.0 + (-pre).exp());
    const Eigen::ArrayXd silu_e = pre * sig;
    const Eigen::ArrayXd silu_slope_e = sig * (1.0 + pre * (1.0 - sig));
    Eigen::ArrayXd post(n), slope(n);
    auto same = [&](const Eigen::ArrayXd& a, const Eigen::ArrayXd& b) {
      return std::memcmp(a.data(), b.data(), n * sizeof(double)) == 0;
    };
    TanhActivation(values.data(), post.data(), slope.data(), n);
    EXPECT_TRUE(same(post, tanh_e)) << ActivationKernel() << " n = " << n;
    EXPECT_TRUE(same(slope, tanh_slope_e));
    SiluActivation(values.data(), post.data(), slope.data(), n);
    EXPECT_TRUE(same(post, silu_e));
    EXPECT_TRUE(same(slope, silu_slope_e));
    const std::size_t pairs = n / 2 * 2;
    Eigen::ArrayXd sse = tanh_e, avx = tanh_e;
    internal::TanhPairsSse2(values.data(), sse.data(), nullptr, pairs);
    EXPECT_TRUE(same(sse, tanh_e));
    internal::SiluPairsSse2(values.data(), sse.data(), nullptr, pairs);
    EXPECT_TRUE(std::memcmp(sse.data(), silu_e.data(), pairs * sizeof(double)) == 0);
    if (internal::HaveAvx2()) {
      internal::TanhPairsAvx2(values.data(), avx.data(), nullptr, pairs);
      EXPECT_TRUE(same(avx, tanh_e));
    }
    if (internal::HaveAvx512()) {
      Eigen::ArrayXd wide = tanh_e, wide_slope = tanh_slope_e;
      internal::TanhPairsAvx512(values.data(), wide.data(), wide_slope.data(), pairs);
      EXPECT_TRUE(same(wide, tanh_e));
      EXPECT_TRUE(same(wide_slope, tanh_slope_e));
      internal::SiluPairsAvx512(values.data(), wide.data(), wide_slope.data(), pairs);
      EXPECT_TRUE(std::memcmp(wide.data(), silu_e.data(), pairs * sizeof(double)) == 0);
      EXPECT_TRUE(std::memcmp(wide_slope.data(), silu_slope_e.data(), pairs * sizeof(double)) == 0);
    }
  }
}

}  // namespace
}  // namespace pcid::predictors
