// pcid's normal-equations Levenberg-Marquardt (predictors/levenberg_marquardt.h): the Gram
// kernels against a plain sum, the normal equations against Ceres' residual blocks, and the
// minimizer against ceres::Solve on the same problem.
#include "predictors/levenberg_marquardt.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <vector>

#include "predictors/activation.h"
#include "predictors/fit.h"
#include "predictors/kernels.h"
#include "predictors/mlp_cost.h"
#include "stats/random.h"

namespace pcid::predictors {
namespace {

Eigen::MatrixXd RandomMatrix(int rows, int cols, std::uint64_t seed) {
  stats::Rng rng(seed);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.Normal();
  return m;
}

// Every kernel the processor runs gives, for i <= j, the plain sum over k in order added to what
// C held, bit for bit, and leaves the lower triangle outside the 4 x 4 diagonal blocks alone.
TEST(GramKernel, EveryKernelGivesThePlainOrderedSumBitForBit) {
  std::vector<std::pair<std::string, internal::GramKernel>> kernels = {
      {"sse2", internal::GramUpperSse2}};
  if (internal::HaveAvx2()) kernels.emplace_back("avx2", internal::GramUpperAvx2);
  if (internal::HaveAvx512()) kernels.emplace_back("avx512", internal::GramUpperAvx512);
  for (const int cols : {1, 2, 3, 5, 8, 13, 19, 37}) {
    for (const int rows : {1, 7, 64}) {
      const int ld = cols + 3;  // a leading dimension wider than the block
      const Eigen::MatrixXd J = RandomMatrix(rows, ld, 100 + cols * 7 + rows);  // J[k ld + i]
      const Eigen::MatrixXd start = RandomMatrix(cols, cols, 5);
      Eigen::MatrixXd expected = start;  // row-major reading: C[i ldc + j] = expected(j, i)
      for (int i = 0; i < cols; ++i) {
        for (int j = i; j < cols; ++j) {
          double s = 0.0;
          for (int k = 0; k < rows; ++k) s += J.data()[k * ld + i] * J.data()[k * ld + j];
          expected(j, i) = start(j, i) + s;
        }
      }
      for (const auto& [name, kernel] : kernels) {
        Eigen::MatrixXd c = start;
        kernel(J.data(), ld, rows, cols, c.data(), cols);
        for (int i = 0; i < cols; ++i) {
          for (int j = 0; j < cols; ++j) {
            if (j >= i) {
              EXPECT_EQ(c(j, i), expected(j, i)) << name << " " << rows << "x" << cols;
            } else if (j < i / 4 * 4) {
              EXPECT_EQ(c(j, i), start(j, i)) << name << " wrote below its diagonal blocks";
            }
          }
        }
      }
    }
  }
}

// Every kernel's C = A B (+ C) against the plain sum in T, in the order of p, bit for bit, for
// column-major and transposed B, m across vectors and (for floats) the 64-row panels, the
// packed path (k <= 512) and the unpacked one.
template <typename T, typename Kernel>
void ExpectPlainOrderedSums(const std::vector<std::pair<std::string, Kernel>>& kernels,
                            std::initializer_list<int> ms, int k) {
  using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  for (const int m : ms) {
    for (const int n : {1, 5, 8}) {
      for (const bool transposed : {false, true}) {
        const int lda = m + 2, ldc = m + 1;
        const Matrix A = RandomMatrix(lda, k, 7 + m).cast<T>();
        const Matrix B = (transposed ? RandomMatrix(n, k, 9) : RandomMatrix(k, n, 9)).cast<T>();
        const std::ptrdiff_t rs = transposed ? n : 1, cs = transposed ? 1 : k;
        const Matrix start = RandomMatrix(ldc, n, 3).cast<T>();
        for (const bool accumulate : {false, true}) {
          Matrix want = start;
          for (int i = 0; i < m; ++i) {
            for (int c = 0; c < n; ++c) {
              T s = 0;
              for (int p = 0; p < k; ++p) {
                const T product = A(i, p) * B.data()[p * rs + c * cs];
                s = s + product;
              }
              want(i, c) = accumulate ? start(i, c) + s : s;
            }
          }
          for (const auto& [name, kernel] : kernels) {
            Matrix c = start;
            kernel(m, n, k, A.data(), lda, B.data(), rs, cs, accumulate, c.data(), ldc);
            for (Eigen::Index i = 0; i < c.size(); ++i) {
              ASSERT_EQ(c.data()[i], want.data()[i]) << name << " m " << m << " n " << n;
            }
          }
        }
      }
    }
  }
}

TEST(GemmKernel, EveryKernelGivesThePlainOrderedSumBitForBit) {
  std::vector<std::pair<std::string, internal::GemmKernel>> kernels = {
      {"sse2", internal::GemmSse2}};
  if (internal::HaveAvx2()) kernels.emplace_back("avx2", internal::GemmAvx2);
  if (internal::HaveAvx512()) kernels.emplace_back("avx512", internal::GemmAvx512);
  ExpectPlainOrderedSums<double>(kernels, {1, 3, 8, 13, 33}, 11);
}

// The float product of FloatLeastSquares (mlp_float.h).
TEST(SgemmKernel, EveryKernelGivesThePlainOrderedFloatSumBitForBit) {
  std::vector<std::pair<std::string, internal::SgemmKernel>> kernels = {
      {"sse2", internal::SgemmSse2}};
  if (internal::HaveAvx2()) kernels.emplace_back("avx2", internal::SgemmAvx2);
  ExpectPlainOrderedSums<float>(kernels, {1, 7, 16, 21, 70}, 11);  // packed panels
  ExpectPlainOrderedSums<float>(kernels, {13, 70}, 600);           // k > 512: unpacked
}

// The blocked normal equations equal those of Ceres' problem (MlpBatchCost and L2Cost).
TEST(MlpNormalEquations, EqualCeresResidualBlocksJacobian) {
  const Mlp mlp(MlpArchitecture{3, {6}, 2, Activation::kTanh, true});
  const int n = 150;  // two full chunks and a partial one
  const Eigen::MatrixXd x = RandomMatrix(3, n, 1), t = RandomMatrix(2, n, 2);
  const Eigen::VectorXd sqrt_w = Eigen::Vector2d(1.0, 1.3);
  const double l2 = 1e-3;
  const Eigen::VectorXd theta = 0.5 * RandomMatrix(mlp.num_parameters(), 1, 3);
  const int P = mlp.num_parameters();

  MlpBatchCost cost(&mlp, x, t, &sqrt_w);
  Eigen::VectorXd r(2 * n);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(2 * n, P);
  const double* params[] = {theta.data()};
  double* jacobians[] = {J.data()};
  ASSERT_TRUE(cost.Evaluate(params, r.data(), jacobians));
  const double want_cost = 0.5 * r.squaredNorm() + 0.5 * l2 * theta.squaredNorm();
  const Eigen::VectorXd want_g = J.transpose() * r + l2 * theta;
  Eigen::MatrixXd want_h = J.transpose() * J;
  want_h.diagonal().array() += l2;

  MlpNormalEquations problem(&mlp, &x, &t, &sqrt_w, l2);
  double c = 0.0, c_only = 0.0;
  Eigen::VectorXd g;
  Eigen::MatrixXd h;
  ASSERT_TRUE(problem.Linearize(theta.data(), &c, g, h));
  ASSERT_TRUE(problem.Cost(theta.data(), &c_only));
  EXPECT_NEAR(c, want_cost, 1e-12 * want_cost);
  EXPECT_EQ(c, c_only);
  EXPECT_LT((g - want_g).lpNorm<Eigen::Infinity>(), 1e-11 * want_g.lpNorm<Eigen::Infinity>());
  const Eigen::MatrixXd lower = h.triangularView<Eigen::Lower>();
  const Eigen::MatrixXd want_lower = want_h.triangularView<Eigen::Lower>();
  EXPECT_LT((lower - want_lower).lpNorm<Eigen::Infinity>(),
            1e-11 * want_h.lpNorm<Eigen::Infinity>());
}

// A network fit from one start by ceres::Solve and by pcid's loop: Ceres' method step for step,
// so the costs after each step try agree until rounding parts them, and both converge to the
// same cost.
TEST(SolveLevenbergMarquardt, TracksCeresStepForStepAndConverges) {
  const Mlp mlp(MlpArchitecture{2, {8}, 2, Activation::kTanh, true});
  const Eigen::MatrixXd x = RandomMatrix(2, 400, 14);
  Eigen::MatrixXd t(2, 400);
  t.row(0) = (x.row(0).array() * 1.5).tanh() - 0.5 * x.row(1).array() * x.row(0).array();
  t.row(1) = (x.row(1).array() - 0.3 * x.row(0).array()).sin();
  FitOptions o;
  o.l2 = 1e-4;
  o.max_iterations = 300;
  std::vector<std::vector<double>> costs(2);
  std::vector<FitSummary> summaries;
  for (const char* solver : {"ceres", "pcid"}) {
    o.trust_region_solver = solver;
    auto& trace = costs[summaries.size()];
    std::vector<double> theta;
    summaries.push_back(FitMlp(mlp, x, t, Eigen::VectorXd(), o, 3, theta, [&](int, double cost) {
      trace.push_back(cost);
      return true;
    }));
  }
  for (const FitSummary& s : summaries) {
    EXPECT_EQ(s.termination, "CONVERGENCE") << s.message;
    EXPECT_EQ(s.minimizer, "levenberg_marquardt");
    EXPECT_LT(s.final_cost, 1e-2 * s.initial_cost);
  }
  EXPECT_EQ(summaries[0].initial_cost, summaries[1].initial_cost);
  // On this problem the two agree to 1e-9 over the first 40 step tries (rejected ones among
  // them) and end by the function tolerance after 113 step tries each.
  ASSERT_GE(costs[0].size(), 40u);
  ASSERT_GE(costs[1].size(), 40u);
  for (std::size_t i = 0; i < 40; ++i) {
    EXPECT_NEAR(costs[1][i], costs[0][i], 1e-8 * costs[0][i]) << "step try " << i;
  }
  EXPECT_EQ(summaries[1].iterations, summaries[0].iterations);
  EXPECT_NEAR(summaries[1].final_cost, summaries[0].final_cost, 1e-6 * summaries[0].final_cost);
}

TEST(SolveLevenbergMarquardt, StopsWhenTheCallbackSaysSo) {
  const Mlp mlp(MlpArchitecture{2, {4}, 1, Activation::kTanh, true});
  const Eigen::MatrixXd x = RandomMatrix(2, 100, 4), t = RandomMatrix(1, 100, 5);
  std::vector<double> theta;
  const FitSummary s = FitMlp(mlp, x, t, Eigen::VectorXd(), FitOptions{}, 0, theta,
                              [](int iteration, double) { return iteration < 3; });
  EXPECT_EQ(s.termination, "USER_FAILURE");
  EXPECT_EQ(s.iterations, 3);
  FitOptions bad;
  bad.trust_region_solver = "eigen";
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("trust_region_solver"), std::string::npos);
}

}  // namespace
}  // namespace pcid::predictors
