// SelectivePredictor against Mlp::Predict: the selected outputs bit for bit, on dense and
// horizon-causal networks, and the kernels of every instruction set against one another.
#include "predictors/selective_predict.h"

#include <gtest/gtest.h>

#include <cstring>

#include "predictors/activation.h"
#include "predictors/causal_mlp.h"
#include "predictors/kernels.h"
#include "stats/random.h"

namespace pcid::predictors {
namespace {

std::vector<double> RandomTheta(const Mlp& mlp, stats::Rng& rng) {
  std::vector<double> theta(static_cast<std::size_t>(mlp.num_parameters()));
  for (double& t : theta) t = 0.6 * rng.Normal();
  return theta;
}

Eigen::MatrixXd RandomInputs(int rows, int cols, stats::Rng& rng) {
  Eigen::MatrixXd x(rows, cols);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = 2.0 * rng.Normal();
  return x;
}

// A random nonempty subset of 0..n-1 (or every row).
std::vector<int> RandomRows(int n, stats::Rng& rng) {
  std::vector<int> rows;
  for (int r = 0; r < n; ++r) {
    if (rng.Uniform() < 0.3) rows.push_back(r);
  }
  if (rows.empty()) rows.push_back(static_cast<int>(rng.Uniform() * n) % n);
  return rows;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// Every selected entry equals Predict's bit for bit; every other entry keeps its sentinel.
void ExpectSelectedBits(const Mlp& mlp, const std::vector<double>& theta, const Eigen::MatrixXd& x,
                        const std::vector<std::vector<int>>& rows) {
  Eigen::MatrixXd full(mlp.architecture().outputs, x.cols());
  Mlp::Workspace ws;
  mlp.Predict(theta.data(), x, full, ws);
  SelectivePredictor selective(mlp, theta.data(), rows);
  const double sentinel = -12345.0;
  Eigen::MatrixXd y = Eigen::MatrixXd::Constant(full.rows(), full.cols(), sentinel);
  selective.Predict(x, y);
  int differing = 0, selected = 0;
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    std::vector<bool> chosen(static_cast<std::size_t>(full.rows()), false);
    for (int r : rows[static_cast<std::size_t>(c)]) chosen[static_cast<std::size_t>(r)] = true;
    for (Eigen::Index r = 0; r < full.rows(); ++r) {
      if (chosen[static_cast<std::size_t>(r)]) {
        ++selected;
        differing += !SameBits(y(r, c), full(r, c));
      } else {
        EXPECT_EQ(y(r, c), sentinel) << "unselected (" << r << ", " << c << ") was written";
      }
    }
  }
  EXPECT_GT(selected, 0);
  EXPECT_EQ(differing, 0) << "of " << selected << " selected outputs";
  // The batch along the rows: the same bits, the same entries written.
  const Eigen::MatrixXd xt = x.transpose();
  Eigen::MatrixXd yt = Eigen::MatrixXd::Constant(full.cols(), full.rows(), sentinel);
  selective.PredictTransposed(xt, yt);
  EXPECT_TRUE(std::memcmp(yt.data(), Eigen::MatrixXd(y.transpose()).data(),
                          sizeof(double) * y.size()) == 0);
}

// Dense networks of every shape the project uses (no hidden layer, one, two; tanh and silu; with
// and without the linear path), batches of 1 to 44 columns, random selections.
TEST(SelectivePredictor, SelectedOutputsHavePredictsBitsOnDenseNetworks) {
  stats::Rng rng(7);
  const std::vector<MlpArchitecture> archs = {
      {4, {8}, 2, Activation::kTanh, true},    {4, {}, 2, Activation::kTanh, true},
      {6, {5, 3}, 4, Activation::kSilu, true}, {66, {32}, 64, Activation::kTanh, true},
      {9, {16}, 3, Activation::kTanh, false},  {3, {4}, 5, Activation::kSilu, false},
  };
  // Batches where the selective path cannot give Predict's bits are skipped; every architecture
  // must still be checked on some batch, so that the skips cannot empty the test.
  int checked = 0;
  for (const MlpArchitecture& arch : archs) {
    const Mlp mlp(arch);
    const std::vector<double> theta = RandomTheta(mlp, rng);
    int checked_here = 0;
    for (int batch : {1, 2, 7, 25, 32, 44}) {
      if (!SelectivePredictor::GivesPredictBits(mlp, batch)) continue;
      const Eigen::MatrixXd x = RandomInputs(arch.inputs, batch, rng);
      std::vector<std::vector<int>> rows(static_cast<std::size_t>(batch));
      for (auto& r : rows) r = RandomRows(arch.outputs, rng);
      SCOPED_TRACE("inputs " + std::to_string(arch.inputs) + ", batch " + std::to_string(batch));
      ExpectSelectedBits(mlp, theta, x, rows);
      ++checked_here;
    }
    EXPECT_GT(checked_here, 0) << "no batch checked for architecture " << &arch - archs.data();
    checked += checked_here;
  }
  EXPECT_GT(checked, 0);
}

// A horizon-causal network (causal_mlp.h) read one block per column, as d_consist reads it: the
// same bits as a full call, with the inputs past the block's horizon never read and far less
// work than a full evaluation of every column.
TEST(SelectivePredictor, CausalBlocksHavePredictsBitsAndSkipTheRest) {
  stats::Rng rng(11);
  const HorizonLayout layout{2, 2, 32};
  const Mlp mlp(MlpArchitecture{layout.inputs(), {32}, layout.outputs(), Activation::kTanh, true});
  std::vector<double> theta = RandomTheta(mlp, rng);
  const std::vector<std::uint8_t> mask = HorizonCausalMask(mlp, layout);
  for (std::size_t i = 0; i < theta.size(); ++i) theta[i] *= mask[i];
  ASSERT_TRUE(IsHorizonCausal(mlp, theta, layout));
  const int batch = 44;
  ASSERT_TRUE(SelectivePredictor::GivesPredictBits(mlp, batch));
  Eigen::MatrixXd x = RandomInputs(layout.inputs(), batch, rng);
  std::vector<std::vector<int>> rows(batch);
  for (int c = 0; c < batch; ++c) {
    const int h = 1 + c % 8;  // horizons 1..8
    rows[static_cast<std::size_t>(c)] = {2 * (h - 1), 2 * (h - 1) + 1};
  }
  ExpectSelectedBits(mlp, theta, x, rows);
  SelectivePredictor selective(mlp, theta.data(), rows);
  for (int c = 0; c < batch; ++c) {
    const int h = 1 + c % 8;
    EXPECT_EQ(selective.inputs_read(static_cast<std::size_t>(c)),
              layout.state_dim + h * layout.command_dim);
  }
  // Commands past horizon 8 are never read: NaN there changes nothing.
  Eigen::MatrixXd poisoned = x;
  poisoned.bottomRows(layout.inputs() - (2 + 8 * 2)).setConstant(std::nan(""));
  Eigen::MatrixXd y1 = Eigen::MatrixXd::Zero(layout.outputs(), batch), y2 = y1;
  selective.Predict(x, y1);
  selective.Predict(poisoned, y2);
  EXPECT_TRUE(std::memcmp(y1.data(), y2.data(), sizeof(double) * y1.size()) == 0);
  const long full = static_cast<long>(batch) * (32 * layout.inputs() + layout.outputs() * 32 +
                                                layout.outputs() * layout.inputs());
  EXPECT_LT(selective.multiply_adds(), full / 10) << "full evaluation: " << full;
}

TEST(SelectivePredictor, RejectsRepeatedOrNonexistentRows) {
  const Mlp mlp(MlpArchitecture{3, {4}, 2, Activation::kTanh, true});
  const std::vector<double> theta(static_cast<std::size_t>(mlp.num_parameters()), 0.1);
  EXPECT_THROW(SelectivePredictor(mlp, theta.data(), {{0, 0}}), std::invalid_argument);
  EXPECT_THROW(SelectivePredictor(mlp, theta.data(), {{2}}), std::invalid_argument);
  EXPECT_THROW(SelectivePredictor(mlp, theta.data(), {{-1}}), std::invalid_argument);
}

// Every instruction set's row-sum kernels give the bits of the scalar definition, with and
// without the bias and the accumulation: lanes over a batch of 42 (a partly filled last vector
// on AVX2 and AVX-512), and lanes over 21 rows of one column. Rows taken together past their own
// prefix add exact zeros only.
TEST(SelectivePredictor, RowSumKernelsAgreeOnEveryInstructionSet) {
  stats::Rng rng(5);
  const int inputs = 29, ld = 42, count = 21, np = 32;
  std::vector<int> prefix(count);
  for (int i = 0; i < count; ++i) prefix[static_cast<std::size_t>(i)] = (i * 7) % (inputs + 1);
  std::vector<double> packed(static_cast<std::size_t>(np * inputs), 0.0), bias(np, 0.0);
  for (int i = 0; i < count; ++i) {  // zeros past each row's prefix, as packed by the predictor
    for (int k = 0; k < prefix[static_cast<std::size_t>(i)]; ++k) {
      packed[static_cast<std::size_t>(k * np + i)] = rng.Normal();
    }
    bias[static_cast<std::size_t>(i)] = rng.Normal();
  }
  const Eigen::MatrixXd X = RandomInputs(ld, inputs, rng);  // column k: input k over the batch
  const Eigen::MatrixXd before = RandomInputs(ld, count, rng);
  using Kernels = std::tuple<const char*, internal::RowSumsKernel, internal::RowSumsAcrossKernel>;
  std::vector<Kernels> kernels = {{"sse2", internal::RowSumsSse2, internal::RowSumsAcrossSse2}};
  if (internal::HaveAvx2()) {
    kernels.emplace_back("avx2", internal::RowSumsAvx2, internal::RowSumsAcrossAvx2);
  }
  if (internal::HaveAvx512()) {
    kernels.emplace_back("avx512", internal::RowSumsAvx512, internal::RowSumsAcrossAvx512);
  }
  for (const bool with_bias : {false, true}) {
    for (const bool accumulate : {false, true}) {
      Eigen::MatrixXd expected(ld, count);  // the scalar definition
      for (int i = 0; i < count; ++i) {
        for (int c = 0; c < ld; ++c) {
          double s = 0.0;
          for (int k = 0; k < prefix[static_cast<std::size_t>(i)]; ++k) {
            s = s + packed[static_cast<std::size_t>(k * np + i)] * X(c, k);
          }
          if (with_bias) s = s + bias[static_cast<std::size_t>(i)];
          if (accumulate) s = before(c, i) + s;
          expected(c, i) = s;
        }
      }
      const double* b = with_bias ? bias.data() : nullptr;
      for (const auto& [name, lanes_over_batch, lanes_over_rows] : kernels) {
        Eigen::MatrixXd out = before;
        lanes_over_batch(packed.data(), np, prefix.data(), count, X.data(), ld, b, accumulate,
                         out.data());
        EXPECT_TRUE(std::memcmp(out.data(), expected.data(), sizeof(double) * out.size()) == 0)
            << name << " bias " << with_bias << " accumulate " << accumulate;
        const int c = 5;
        const Eigen::VectorXd x = X.row(c).transpose();
        Eigen::VectorXd one = before.row(c).transpose();
        lanes_over_rows(packed.data(), np, prefix.data(), count, x.data(), b, accumulate,
                        one.data());
        const Eigen::VectorXd want = expected.row(c).transpose();
        EXPECT_TRUE(std::memcmp(one.data(), want.data(), sizeof(double) * count) == 0)
            << name << " across rows, bias " << with_bias << " accumulate " << accumulate;
      }
    }
  }
}

}  // namespace
}  // namespace pcid::predictors
