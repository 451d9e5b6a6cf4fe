#include <gtest/gtest.h>

#include "lfd/correction.hpp"
#include "lfd/error.hpp"

using namespace lfd;

namespace {
// A pool with one 3-d task space and a violation threshold of 0.01.
struct CorrectionFixture : ::testing::Test {
  TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.position"});
  PrecisionConfig cfg;
  Correction c;
  void SetUp() override {
    cfg.of(TaskKind::position).violation = 0.01;
    c.desired = Eigen::Vector3d(0.5, 0.0, 0.6);
  }
  Violation verdict(double d_stopped, std::vector<std::pair<double, bool>> ex) {
    c.stopped = c.desired + Eigen::Vector3d(d_stopped, 0, 0);
    c.examples.clear();
    for (auto [d, pos] : ex) c.examples.push_back({c.desired + Eigen::Vector3d(0, d, 0), pos});
    return judge(pool, cfg, c).at(0);
  }
};
}  // namespace

TEST_F(CorrectionFixture, FourCasesOfTheViolationCriterion) {
  // 1. Nothing violated: no change.
  EXPECT_EQ(verdict(0.002, {{0.003, true}}), Violation::none);
  EXPECT_EQ(violation_sign(Violation::none), 0);
  // 2. The corrected state violates the desired one, the robot's did not: decrease.
  EXPECT_EQ(verdict(0.002, {{0.05, true}}), Violation::corrected);
  EXPECT_EQ(violation_sign(Violation::corrected), -1);
  // 3. The robot violated it, the correction does not: increase.
  EXPECT_EQ(verdict(0.05, {{0.002, true}}), Violation::demonstration);
  EXPECT_EQ(violation_sign(Violation::demonstration), +1);
  // 4. Violated either way: decrease.
  EXPECT_EQ(verdict(0.05, {{0.04, true}}), Violation::both);
  EXPECT_EQ(violation_sign(Violation::both), -1);
}

TEST_F(CorrectionFixture, WorstPositiveAndClosestNegativeCount) {
  // The worst good example counts: one bad positive turns an increase into "both".
  EXPECT_EQ(verdict(0.05, {{0.001, true}, {0.03, true}}), Violation::both);
  // A negative example close to the desired state (this task space not addressed) blocks the raise.
  EXPECT_EQ(verdict(0.05, {{0.001, true}, {0.002, false}}), Violation::none);
  // Negative examples far from the desired state, with the stopped state: raise.
  EXPECT_EQ(verdict(0.05, {{0.001, true}, {0.08, false}}), Violation::demonstration);
  // Only "not like this", far away: the desired state is supported -> raise.
  EXPECT_EQ(verdict(0.05, {{0.06, false}}), Violation::demonstration);
}

TEST_F(CorrectionFixture, WrongSizesAreRejected) {
  c.stopped = Eigen::Vector2d(0, 0);
  EXPECT_THROW((void)judge(pool, cfg, c), Error);
}

TEST(Smoothing, Equation43PeaksAtTheCorrectionWithTheConfiguredWidth) {
  const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(1001, 0.0, 10.0);  // 10 ms steps
  Eigen::VectorXd p = Eigen::VectorXd::Constant(1001, 20.0);
  smooth_bias(p, times, 6.0, 50.0, 2.5, 100.0);
  Eigen::Index peak;
  p.maxCoeff(&peak);
  EXPECT_NEAR(times[peak], 6.0, 1e-9);
  EXPECT_NEAR(p[600], 70.0, 1e-9);
  EXPECT_NEAR(p[350], 20.0 + 50.0 * std::exp(-0.5), 1e-9);  // one sigma (2.5 s) earlier
  EXPECT_NEAR(p[850], 20.0 + 50.0 * std::exp(-0.5), 1e-9);
  EXPECT_NEAR(p[100], 20.0 + 50.0 * std::exp(-0.5 * 4.0), 1e-9);  // two sigma
  // A negative bias lowers it, clamped at 0; a large positive one is clamped at p_max.
  Eigen::VectorXd q = Eigen::VectorXd::Constant(1001, 20.0);
  smooth_bias(q, times, 6.0, -100.0, 2.5, 100.0);
  EXPECT_DOUBLE_EQ(q[600], 0.0);
  EXPECT_GT(q[0], 0.0);
  Eigen::VectorXd r = Eigen::VectorXd::Constant(1001, 90.0);
  smooth_bias(r, times, 6.0, 100.0, 2.5, 100.0);
  EXPECT_DOUBLE_EQ(r.maxCoeff(), 100.0);
  EXPECT_THROW(smooth_bias(r, times, 6.0, 1.0, 0.0, 100.0), Error);
}
