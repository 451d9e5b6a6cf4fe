#include <random>

#include <gtest/gtest.h>

#include "lfd/error.hpp"
#include "lfd/promp.hpp"

using namespace lfd;

namespace {
Eigen::VectorXd phase(int T) { return Eigen::VectorXd::LinSpaced(T, 0.0, 1.0); }
}

TEST(Basis, NormalisedRowsSumToOneAndPeakAtCentres) {
  BasisOptions opt;
  opt.num_basis = 10;
  const Eigen::MatrixXd Phi = basis_matrix(opt, phase(101));
  for (int t = 0; t < Phi.rows(); ++t) EXPECT_NEAR(Phi.row(t).sum(), 1.0, 1e-12);
  const Eigen::VectorXd c = basis_centres(opt);
  EXPECT_NEAR(c[0], 0.0, 1e-15);
  EXPECT_NEAR(c[9], 1.0, 1e-15);
  // Unnormalised eq. 3.4 at one spacing from a centre: exp(-1/2) with the default width.
  const double h = basis_width(opt);
  EXPECT_NEAR(h, 1.0 / 81.0, 1e-15);
}

TEST(Basis, DerivativesMatchFiniteDifferences) {
  BasisOptions opt;
  opt.num_basis = 8;
  const Eigen::VectorXd z = Eigen::VectorXd::LinSpaced(23, 0.02, 0.98);
  Eigen::MatrixXd d1, d2;
  basis_derivatives(opt, z, d1, d2);
  const double e = 1e-5;
  const Eigen::MatrixXd p = basis_matrix(opt, z.array() + e), m = basis_matrix(opt, z.array() - e), c = basis_matrix(opt, z);
  EXPECT_LE(((p - m) / (2 * e) - d1).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LE(((p - 2 * c + m) / (e * e) - d2).cwiseAbs().maxCoeff() / d2.cwiseAbs().maxCoeff(), 1e-4);
}

TEST(Regression, RecoversKnownWeightsOnNoiseFreeData) {
  BasisOptions opt;
  opt.num_basis = 15;
  const int T = 1000;
  const Eigen::MatrixXd Phi = basis_matrix(opt, phase(T));
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1);
  Eigen::VectorXd w(15);
  for (int i = 0; i < 15; ++i) w[i] = n(rng);
  const Eigen::VectorXd y = Phi * w;
  const Eigen::VectorXd got = regression_projection(Phi, 1e-12) * y;
  EXPECT_LE((got - w).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(ProMP, MeanAndCovarianceOfWeights) {
  Eigen::MatrixXd W(4, 3);  // d = 2, K = 2, N = 3
  W << 1, 2, 3, 0, 0, 0, -1, 1, 3, 5, 5, 5;
  const ProMP p = promp_from_weights(W, 2, 2, 0.0);
  EXPECT_TRUE(p.mu.isApprox(Eigen::Vector4d(2, 0, 1, 5)));
  EXPECT_NEAR(p.sigma(0, 0), 1.0, 1e-12);   // var(1,2,3)
  EXPECT_NEAR(p.sigma(2, 2), 4.0, 1e-12);   // var(-1,1,3)
  EXPECT_NEAR(p.sigma(0, 2), 2.0, 1e-12);
  EXPECT_NEAR(p.sigma(1, 1), 0.0, 1e-12);
  const ProMP one = promp_from_weights(W.leftCols(1), 2, 2, 1e-6);
  EXPECT_TRUE(one.sigma.isApprox(1e-6 * Eigen::MatrixXd::Identity(4, 4)));
  EXPECT_THROW((void)promp_from_weights(W, 3, 2, 0.0), Error);
}

TEST(ProMP, ConditioningPutsTheMeanThroughTheViaPointAndShrinksVariance) {
  BasisOptions opt;
  opt.num_basis = 12;
  const int T = 200, d = 2, K = 12, N = 6;
  const Eigen::MatrixXd Phi = basis_matrix(opt, phase(T));
  const Eigen::MatrixXd P = regression_projection(Phi, 1e-8);
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  Eigen::MatrixXd W(d * K, N);
  for (int k = 0; k < N; ++k) {
    Eigen::MatrixXd y(T, d);
    const double a = n(rng), b = n(rng);
    for (int t = 0; t < T; ++t) {
      const double z = double(t) / (T - 1);
      y(t, 0) = a * std::sin(3 * z) + z;
      y(t, 1) = b * z * z - a;
    }
    const Eigen::MatrixXd w = P * y;
    W.col(k) << w.col(0), w.col(1);
  }
  const ProMP p = promp_from_weights(W, d, K, 1e-6);
  const int tv = 120;
  const Eigen::Vector2d via(0.3, -0.7);
  const ProMP c = promp_condition(p, Phi.row(tv).transpose(), via, 1e-12 * Eigen::Matrix2d::Identity());
  const Eigen::MatrixXd mean = promp_mean(c, Phi);
  EXPECT_LE((mean.row(tv).transpose() - via).norm(), 1e-6);
  const Eigen::MatrixXd var0 = promp_variance(p, Phi), var1 = promp_variance(c, Phi);
  EXPECT_LT(var1(tv, 0), 1e-6 * var0(tv, 0));
  EXPECT_LT(var1(tv, 1), 1e-6 * var0(tv, 1));
  for (int t = 0; t < T; ++t) EXPECT_LE(var1(t, 0), var0(t, 0) + 1e-12);
  // Eq. 5.3 at t = 0 with N = 1: the prior variance alone lets the mean start at the observation.
  const ProMP one = promp_from_weights(W.leftCols(1), d, K, 1e-4);
  const ProMP c1 = promp_condition(one, Phi.row(0).transpose(), via, 1e-14 * Eigen::Matrix2d::Identity());
  EXPECT_LE((promp_mean(c1, Phi).row(0).transpose() - via).norm(), 1e-6);
}
