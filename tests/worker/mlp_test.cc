#include "worker/mlp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace mcsweep {
namespace {

using MatrixD = Mlp<double>::Matrix;

MatrixD RandomMatrix(int rows, int cols, Rng& rng) {
  MatrixD m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = rng.Uniform(-1.5, 1.5);
  return m;
}

// loss = sum(weights .* outputs over the first k columns): its gradient wrt the outputs is
// `weights`, so Backward(weights) must give d(loss)/d(params).
double Loss(Mlp<double>& net, const MatrixD& x, const MatrixD& weights) {
  const auto out = net.Forward(x);
  return (out.leftCols(weights.cols()).array() * weights.array()).sum();
}

void CheckGradients(Activation hidden, Activation output, int k_cols) {
  Rng rng(11);
  Mlp<double> net({3, 7, 5, 2}, hidden, output, rng);
  // Non-zero biases so every term of the gradient is exercised.
  for (int64_t i = 0; i < net.num_params(); ++i) net.params()[i] += rng.Uniform(-0.1, 0.1);
  const MatrixD x = RandomMatrix(3, 6, rng);
  const MatrixD weights = RandomMatrix(2, k_cols, rng);

  Loss(net, x, weights);
  net.Backward(weights);
  const Mlp<double>::Vector analytic = net.grads();
  const MatrixD input_grad = net.InputGrad();

  constexpr double kH = 1e-6;
  for (int64_t i = 0; i < net.num_params(); ++i) {
    const double saved = net.params()[i];
    net.params()[i] = saved + kH;
    const double up = Loss(net, x, weights);
    net.params()[i] = saved - kH;
    const double down = Loss(net, x, weights);
    net.params()[i] = saved;
    const double numeric = (up - down) / (2 * kH);
    ASSERT_NEAR(analytic[i], numeric, 1e-6 * std::max(1.0, std::fabs(numeric))) << "param " << i;
  }
  for (int j = 0; j < k_cols; ++j) {
    for (int r = 0; r < 3; ++r) {
      MatrixD xp = x, xm = x;
      xp(r, j) += kH;
      xm(r, j) -= kH;
      const double numeric = (Loss(net, xp, weights) - Loss(net, xm, weights)) / (2 * kH);
      ASSERT_NEAR(input_grad(r, j), numeric, 1e-6 * std::max(1.0, std::fabs(numeric)));
    }
  }
}

TEST(MlpGradientTest, ReluHiddenLinearHeadMatchesFiniteDifferences) {
  CheckGradients(Activation::kRelu, Activation::kIdentity, 6);
}

TEST(MlpGradientTest, EluHiddenLinearHeadMatchesFiniteDifferences) {
  CheckGradients(Activation::kElu, Activation::kIdentity, 6);
}

TEST(MlpGradientTest, EluOutputMatchesFiniteDifferences) {
  CheckGradients(Activation::kElu, Activation::kElu, 6);
}

TEST(MlpGradientTest, ReluOutputMatchesFiniteDifferences) {
  CheckGradients(Activation::kIdentity, Activation::kRelu, 6);
}

TEST(MlpGradientTest, BackwardOverTheFirstColumnsIgnoresTheRest) {
  CheckGradients(Activation::kElu, Activation::kIdentity, 2);
}

TEST(MlpTest, ForwardComputesTheLayersByHand) {
  Rng rng(1);
  Mlp<double> net({2, 2, 1}, Activation::kRelu, Activation::kIdentity, rng);
  // W1 = [[1, -1], [2, 0.5]] (column-major), b1 = [0.5, -3], W2 = [1, -2], b2 = 0.25.
  net.params() << 1, 2, -1, 0.5, 0.5, -3, 1, -2, 0.25;
  MatrixD x(2, 2);
  x << 1, -2, 3, 0;
  const auto out = net.Forward(x);
  // column 0: z1 = [1 - 3 + 0.5, 2 + 1.5 - 3] = [-1.5, 0.5] -> relu [0, 0.5] -> 0 - 1 + 0.25
  // column 1: z1 = [-2 + 0.5, -4 - 3] = [-1.5, -7] -> relu [0, 0] -> 0.25
  EXPECT_DOUBLE_EQ(out(0, 0), -0.75);
  EXPECT_DOUBLE_EQ(out(0, 1), 0.25);
}

TEST(MlpTest, EluIsExpm1BelowZero) {
  Rng rng(1);
  Mlp<double> net({1, 1}, Activation::kIdentity, Activation::kElu, rng);
  net.params() << 1, 0;
  MatrixD x(1, 2);
  x << -0.5, 2;
  const auto out = net.Forward(x);
  EXPECT_DOUBLE_EQ(out(0, 0), std::expm1(-0.5));
  EXPECT_DOUBLE_EQ(out(0, 1), 2.0);
}

TEST(MlpTest, AlternatingBatchSizesGiveTheSameOutputs) {
  Rng rng(5);
  Mlp<float> net({2, 24, 48, 3}, Activation::kRelu, Activation::kIdentity, rng);
  Mlp<float>::Matrix big = Mlp<float>::Matrix::Random(2, 120), one = big.col(7);
  const Mlp<float>::Matrix first = net.Forward(big);
  const Mlp<float>::Matrix single = net.Forward(one);
  const Mlp<float>::Matrix again = net.Forward(big);
  EXPECT_EQ(first, again);
  EXPECT_NEAR(single(1, 0), first(1, 7), 1e-5);
}

TEST(MlpTest, GlorotInitIsWithinItsLimitAndBiasesAreZero) {
  Rng rng(2);
  Mlp<double> net({2, 24, 3}, Activation::kRelu, Activation::kIdentity, rng);
  const double limit1 = std::sqrt(6.0 / 26), limit2 = std::sqrt(6.0 / 27);
  for (int i = 0; i < 48; ++i) EXPECT_LE(std::fabs(net.params()[i]), limit1);
  for (int i = 48; i < 72; ++i) EXPECT_EQ(net.params()[i], 0.0);
  for (int i = 72; i < 144; ++i) EXPECT_LE(std::fabs(net.params()[i]), limit2);
  EXPECT_EQ(net.num_params(), 2 * 24 + 24 + 24 * 3 + 3);
}

TEST(AdamTest, MatchesTwoStepsComputedByHand) {
  Adam<double> adam(2, 0.1);
  Eigen::VectorXd p(2), g(2);
  p << 1.0, -2.0;
  g << 0.5, -1.0;
  adam.Step(p, g);
  // Step 1: m_hat = g, v_hat = g^2, so each parameter moves by lr * g / (|g| + eps).
  EXPECT_DOUBLE_EQ(p[0], 1.0 - 0.1 * 0.5 / (0.5 + 1e-8));
  EXPECT_DOUBLE_EQ(p[1], -2.0 + 0.1 * 1.0 / (1.0 + 1e-8));
  g << 0.5, 1.0;
  adam.Step(p, g);
  // Step 2, parameter 0: m = 0.9*0.05 + 0.1*0.5 = 0.095, v = 0.999*0.00025 + 0.001*0.25.
  const double m0 = 0.095 / (1 - 0.81), v0 = (0.999 * 0.00025 + 0.00025) / (1 - 0.998001);
  // Parameter 1: m = 0.9*(-0.1) + 0.1*1 = 0.01, v = 0.999*0.001 + 0.001*1.
  const double m1 = 0.01 / (1 - 0.81), v1 = (0.999 * 0.001 + 0.001) / (1 - 0.998001);
  EXPECT_NEAR(p[0], 1.0 - 0.1 * 0.5 / (0.5 + 1e-8) - 0.1 * m0 / (std::sqrt(v0) + 1e-8), 1e-12);
  EXPECT_NEAR(p[1], -2.0 + 0.1 / (1 + 1e-8) - 0.1 * m1 / (std::sqrt(v1) + 1e-8), 1e-12);
  EXPECT_NEAR(m0, 0.5, 1e-12);
  EXPECT_EQ(adam.steps(), 2);
}

TEST(AdamTest, Avx2AndBaselineKernelsAgreeBitForBit) {
  if (!KernelsWiderThanSse2()) GTEST_SKIP() << "the products run SSE2 here (no AVX2, or MCSWEEP_KERNELS=sse2)";
  Rng rng(8);
  constexpr int kN = 1003;  // not a multiple of any vector width: the tails run too
  std::vector<float> g(kN), p1(kN), m1(kN), v1(kN);
  for (int i = 0; i < kN; ++i) {
    g[i] = float(rng.Uniform(-3, 3));
    p1[i] = float(rng.Uniform(-1, 1));
    m1[i] = float(rng.Uniform(-0.1, 0.1));
    v1[i] = float(rng.Uniform(0, 0.01));
  }
  std::vector<float> p2 = p1, m2 = m1, v2 = v1;
  for (int step = 0; step < 3; ++step) {
    AdamKernel<float>(true, kN, p1.data(), g.data(), m1.data(), v1.data(), 0.9f, 0.999f, 0.01f,
                      1.7f, 1e-8f);
    AdamKernel<float>(false, kN, p2.data(), g.data(), m2.data(), v2.data(), 0.9f, 0.999f, 0.01f,
                      1.7f, 1e-8f);
  }
  EXPECT_EQ(p1, p2);
  EXPECT_EQ(m1, m2);
  EXPECT_EQ(v1, v2);
}

// BackwardAdam is Backward then Step, fused: the same parameters and moments, bit for bit, for one
// column (the weight gradient formed inside the update) and for several.
void ExpectFusedStepMatches(Activation hidden, int cols) {
  Rng rng(21);
  Mlp<float> a({3, 40, 17, 2}, hidden, Activation::kIdentity, rng);
  Mlp<float> b = a;
  Adam<float> adam_a(a.num_params(), 0.01f), adam_b(b.num_params(), 0.01f);
  for (int step = 0; step < 4; ++step) {
    Mlp<float>::Matrix x(3, cols), grad(2, cols);
    for (int j = 0; j < cols; ++j) {
      for (int r = 0; r < 3; ++r) x(r, j) = float(rng.Uniform(-2, 2));
      for (int r = 0; r < 2; ++r) grad(r, j) = float(rng.Uniform(-1, 1));
    }
    a.Forward(x);
    a.Backward(grad);
    adam_a.Step(a.params(), a.grads());
    b.Forward(x);
    b.BackwardAdam(grad, adam_b);
  }
  ASSERT_EQ(a.num_params(), b.num_params());
  EXPECT_EQ(std::memcmp(a.params().data(), b.params().data(), a.num_params() * sizeof(float)), 0);
  CheckpointWriter wa, wb;
  adam_a.Save(wa);
  adam_b.Save(wb);
  EXPECT_EQ(wa.Finish("adam"), wb.Finish("adam"));
}

TEST(AdamTest, BackwardAdamIsBackwardThenStepBitForBitOnOneColumn) {
  ExpectFusedStepMatches(Activation::kElu, 1);
  ExpectFusedStepMatches(Activation::kRelu, 1);
}

TEST(AdamTest, BackwardAdamIsBackwardThenStepBitForBitOnSeveralColumns) {
  ExpectFusedStepMatches(Activation::kElu, 3);
  ExpectFusedStepMatches(Activation::kRelu, 9);
}

}  // namespace
}  // namespace mcsweep
