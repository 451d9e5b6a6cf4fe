#include <cmath>

#include <gtest/gtest.h>

#include "lfd/dtw.hpp"
#include "lfd/error.hpp"

using namespace lfd;

namespace {
// A three-dimensional signal on the phase s in [0, 1].
Eigen::Vector3d f(double s) { return {std::sin(2 * M_PI * s), std::cos(3 * M_PI * s), 2 * s * s}; }
// A known monotone warp and its inverse: b plays the signal with the timing w.
double w(double u) { return u + 0.15 * std::sin(M_PI * u); }
double w_inv(double s) {
  double lo = 0, hi = 1;
  for (int i = 0; i < 60; ++i) (w(0.5 * (lo + hi)) < s ? lo : hi) = 0.5 * (lo + hi);
  return 0.5 * (lo + hi);
}
Eigen::MatrixXd signal(int T, bool warped) {
  Eigen::MatrixXd x(3, T);
  for (int i = 0; i < T; ++i) {
    const double u = static_cast<double>(i) / (T - 1);
    x.col(i) = f(warped ? w(u) : u);
  }
  return x;
}
}  // namespace

TEST(Dtw, IdenticalSignalsGiveTheDiagonalAtZeroCost) {
  const Eigen::MatrixXd a = signal(200, false);
  const DtwResult r = dtw(a, a);
  EXPECT_NEAR(r.cost, 0.0, 1e-12);
  ASSERT_EQ(r.path.size(), 200u);
  for (size_t k = 0; k < r.path.size(); ++k) EXPECT_EQ(r.path[k], std::make_pair(int(k), int(k)));
}

TEST(Dtw, PathIsMonotoneAndConnectsTheCorners) {
  const DtwResult r = dtw(signal(150, false), signal(120, true));
  EXPECT_EQ(r.path.front(), std::make_pair(0, 0));
  EXPECT_EQ(r.path.back(), std::make_pair(149, 119));
  for (size_t k = 1; k < r.path.size(); ++k) {
    const int di = r.path[k].first - r.path[k - 1].first, dj = r.path[k].second - r.path[k - 1].second;
    EXPECT_TRUE((di == 1 || di == 0) && (dj == 1 || dj == 0) && di + dj >= 1);
  }
}

TEST(Dtw, RecoversAKnownMonotoneWarp) {
  const int T = 400;
  const Eigen::MatrixXd a = signal(T, false), b = signal(T, true);
  const Eigen::VectorXd warp = warp_function(dtw(a, b), T);
  double worst = 0;
  for (int i = 5; i < T - 5; ++i) {
    const double expected = (T - 1) * w_inv(static_cast<double>(i) / (T - 1));
    worst = std::max(worst, std::abs(warp[i] - expected));
  }
  EXPECT_LE(worst, 2.0) << "samples";
  // The warped b reproduces a.
  const Eigen::MatrixXd aligned = sample_rows(b.transpose(), warp).transpose();
  EXPECT_LE((aligned - a).cwiseAbs().maxCoeff(), 0.03);
  // Without alignment the difference is large.
  EXPECT_GE((b - a).cwiseAbs().maxCoeff(), 0.3);
}

TEST(Dtw, CoarseToFineRecoversTheWarpAtFullLength) {
  const int T = 1000;
  const Eigen::MatrixXd a = signal(T, false), b = signal(T, true);
  const Eigen::VectorXd warp = dtw_warp(a, b, DtwOptions{0.0, 200});
  ASSERT_EQ(warp.size(), T);
  double worst = 0;
  for (int i = 10; i < T - 10; ++i)
    worst = std::max(worst, std::abs(warp[i] - (T - 1) * w_inv(static_cast<double>(i) / (T - 1))));
  EXPECT_LE(worst, 8.0) << "samples of 1000";
  for (int i = 1; i < T; ++i) EXPECT_GE(warp[i], warp[i - 1]);
}

TEST(Dtw, SakoeChibaBandConstrainsThePath) {
  const int T = 300;
  const Eigen::MatrixXd a = signal(T, false), b = signal(T, true);
  const DtwResult free = dtw(a, b);
  const DtwResult wide = dtw(a, b, DtwOptions{0.2, 0});
  EXPECT_NEAR(wide.cost, free.cost, 1e-9);  // the true warp deviates < 0.15 from the diagonal
  const DtwResult narrow = dtw(a, b, DtwOptions{0.02, 0});
  EXPECT_GT(narrow.cost, free.cost * 1.5);
  for (auto [i, j] : narrow.path) EXPECT_LE(std::abs(double(i) / (T - 1) - double(j) / (T - 1)), 0.02 + 2.0 / T);
}

TEST(Dtw, RejectsMismatchedInput) {
  EXPECT_THROW((void)dtw(Eigen::MatrixXd::Zero(3, 10), Eigen::MatrixXd::Zero(2, 10)), Error);
  EXPECT_THROW((void)dtw(Eigen::MatrixXd::Zero(3, 0), Eigen::MatrixXd::Zero(3, 10)), Error);
}

TEST(Resample, LinearResamplingKeepsEndsAndLines) {
  Eigen::MatrixXd x(1, 5);
  x << 0, 1, 2, 3, 4;
  const Eigen::MatrixXd y = resample_cols(x, 9);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(y(0, i), 0.5 * i, 1e-12);
}
