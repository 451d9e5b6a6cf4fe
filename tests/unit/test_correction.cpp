#include <cmath>
#include <gtest/gtest.h>

#include "learn_fixture.hpp"
#include "lfd/correction.hpp"
#include "lfd/learn.hpp"
#include "lfd/skill.hpp"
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

// Issue 14's adaptive correction window: the stretch around t_cor over which the spread stays at most
// twice its value there (plus a floor), the full bias inside and a Gaussian edge outside.
TEST(Smoothing, TheAdaptiveWindowIsWhereTheSpreadStaysAsAtTheCorrection) {
  Eigen::VectorXd times(10), spread(10);
  for (int i = 0; i < 10; ++i) times[i] = i;
  spread << 5, 5, 4, 1, 1, 1.5, 1, 3, 5, 5;
  EXPECT_EQ(adaptive_window(times, spread, 4.2, 0.0), (std::pair<double, double>{3.0, 6.0}));  // 2 x 1: indices 3..6
  EXPECT_EQ(adaptive_window(times, spread, 0.0, 0.0), (std::pair<double, double>{0.0, 9.0}));  // 2 x 5: everything
  EXPECT_EQ(adaptive_window(times, spread, 4.0, 1.0), (std::pair<double, double>{3.0, 7.0}));  // 2 x 1 + 1 takes the 3
  Eigen::VectorXd p = Eigen::VectorXd::Constant(10, 5.0);
  window_bias(p, times, 3.0, 6.0, 10.0, 1.0, 12.0);
  for (int i = 3; i <= 6; ++i) EXPECT_DOUBLE_EQ(p[i], 12.0) << "full bias inside, clamped at p_max";
  EXPECT_DOUBLE_EQ(p[2], 5.0 + 10.0 * std::exp(-0.5));
  EXPECT_DOUBLE_EQ(p[7], 5.0 + 10.0 * std::exp(-0.5));
  EXPECT_DOUBLE_EQ(p[0], 5.0 + 10.0 * std::exp(-4.5));
  Eigen::VectorXd q = Eigen::VectorXd::Constant(10, 5.0);
  window_bias(q, times, 3.0, 6.0, -10.0, 1.0, 12.0);
  EXPECT_DOUBLE_EQ(q[4], 0.0) << "a lowering clamps at 0";
  EXPECT_THROW(window_bias(q, times, 3.0, 6.0, 1.0, 0.0, 12.0), Error);
  EXPECT_THROW((void)adaptive_window(times, Eigen::VectorXd(3), 1.0, 0.0), Error);
}

// In a skill: a correction that raises the blue block's frame, whose demonstrations agree only in the
// middle of the skill (its spread there a tenth of elsewhere). The fixed window (eq. 4.3, sigma 2.5 s)
// raises the whole 5 s skill; the adaptive one the middle, where the relation holds, and leaves the
// rest as it was.
TEST(Smoothing, AnAdaptiveCorrectionRaisesOnlyThePhaseWhereTheRelationHolds) {
  const TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.position", "right_hand.relative_position.blue_block"});
  const int n = 100;
  std::vector<Demonstration> demos;
  for (int k = 0; k < 4; ++k)
    demos.push_back(lfd::test::values_demonstration("demo-" + std::to_string(k + 1), pool, n, 5.0, [&](int t, auto row) {
      const double x = 0.02 * (k - 1.5);
      row(0) = 0.4 + x;
      row(3) = 0.1 + (t >= 30 && t <= 70 ? 0.1 : 1.0) * x;
    }));
  LearnOptions fixed;
  fixed.align = false;
  for (TaskKind k : {TaskKind::position, TaskKind::relative_position}) fixed.precision.of(k).sigma_max = 0.05;
  LearnOptions adaptive = fixed;
  adaptive.precision.correction_window = CorrectionWindow::adaptive;
  Skill a = learn_skill(pool, demos, fixed), b = learn_skill(pool, demos, adaptive);
  const Eigen::MatrixXd before = a.precision;
  Correction c;
  c.t = 2.5;
  c.desired = c.stopped = Eigen::VectorXd::Zero(pool.total_dim());
  c.verdict = {Violation::none, Violation::demonstration};  // raise the blue block's frame
  a.corrections.push_back(c);
  b.corrections.push_back(c);
  update_precision(a);
  update_precision(b);
  const double p_max = fixed.precision.of(TaskKind::relative_position).p_max;
  const Eigen::VectorXd times = b.times();
  const auto [lo, hi] = adaptive_window(times, task_std(b).col(1), 2.5, fixed.precision.of(TaskKind::relative_position).prior_std);
  EXPECT_NEAR(lo, 30 * 5.0 / 99, 0.2);
  EXPECT_NEAR(hi, 70 * 5.0 / 99, 0.2);
  EXPECT_DOUBLE_EQ(b.precision(50, 1), p_max);
  EXPECT_DOUBLE_EQ(a.precision(50, 1), p_max);
  for (int t : {5, 95}) {  // 0.25 s and 4.8 s: outside the middle by more than four edges
    EXPECT_NEAR(b.precision(t, 1), before(t, 1), 1e-3 * p_max) << t;
    EXPECT_GT(a.precision(t, 1), before(t, 1) + 0.3 * p_max) << t;
  }
  EXPECT_EQ(a.precision.col(0), before.col(0)) << "nothing else changes";
  EXPECT_EQ(skill_from_text(skill_to_json(b).dump()).precision_config.correction_window, CorrectionWindow::adaptive);
  EXPECT_THROW((void)correction_window_from_name("wide"), Error);
}

// The adaptive window of a decrease: where the teacher's corrected state breaks the relation. The hand's
// mean path goes 10 cm along x in 5 s; stopped at 1 s (x = 2 cm), the teacher puts it 2 cm further
// along. That is a violation (1 cm) of the plan until the path has come within 1 cm of it, at 1.5 s, and
// from the start on: the window is [0, 1.5 s], not the whole skill.
TEST(Smoothing, AnAdaptiveDecreaseLowersOnlyWhereTheCorrectionBreaksTheRelation) {
  const TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.position"});
  const TaskSpace& ts = pool.spaces()[0];
  const int n = 501;
  const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(n, 0.0, 5.0);
  Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(n, 3);
  mean.col(0) = 0.02 * times;
  // The plan at 1 s is the mean moved 1 mm up (a reproduction's conditioning); it is carried along.
  const Eigen::Vector3d desired(0.02, 0.0, 0.001), corrected(0.04, 0.0, 0.001);
  const auto [a, b] = broken_window(ts, times, mean, desired, corrected, 1.0, 0.01);
  EXPECT_DOUBLE_EQ(a, 0.0);
  EXPECT_NEAR(b, 1.5, 0.01 + 1e-12);
  // Put 2 cm back instead: broken from 1.5 s before it, the start, to 0.5 s.
  const auto [a2, b2] = broken_window(ts, times, mean, desired, Eigen::Vector3d(0.0, 0.0, 0.001), 1.0, 0.01);
  EXPECT_NEAR(a2, 0.5, 0.01 + 1e-12);
  EXPECT_DOUBLE_EQ(b2, 5.0);
  // 5 cm to the side breaks it everywhere.
  const auto [a3, b3] = broken_window(ts, times, mean, desired, Eigen::Vector3d(0.02, 0.05, 0.001), 1.0, 0.01);
  EXPECT_DOUBLE_EQ(a3, 0.0);
  EXPECT_DOUBLE_EQ(b3, 5.0);
  EXPECT_THROW((void)broken_window(ts, times, mean.leftCols(2), desired, corrected, 1.0, 0.01), Error);
  EXPECT_THROW((void)broken_window(ts, times, mean, Eigen::Vector2d(0, 0), corrected, 1.0, 0.01), Error);
}

// Two corrections with the adaptive window: each speaks for the times nearer to it than to the other. A
// first correction at 3.5 s raises the blue block's frame (over the whole skill, where its spread is as
// at 3.5 s); a second at 1 s, whose corrected state is 5 cm from the hand's (never moving) position,
// lowers that position where it breaks it — everywhere — but only up to the midpoint, 2.25 s: beyond it
// the precision is what the first correction left, before it what the second says.
TEST(Smoothing, AnAdaptiveCorrectionDoesNotReachPastTheMidpointToAnother) {
  const TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.position", "right_hand.relative_position.blue_block"});
  const int n = 100;
  std::vector<Demonstration> demos;
  for (int k = 0; k < 4; ++k)
    demos.push_back(lfd::test::values_demonstration("demo-" + std::to_string(k + 1), pool, n, 5.0, [&](int, auto row) {
      row(0) = 0.4 + 0.002 * (k - 1.5);
      row(3) = 0.1 + 0.02 * (k - 1.5);
    }));
  LearnOptions lo;
  lo.align = false;
  for (TaskKind k : {TaskKind::position, TaskKind::relative_position}) lo.precision.of(k).sigma_max = 0.05;
  lo.precision.correction_window = CorrectionWindow::adaptive;
  Skill s = learn_skill(pool, demos, lo);
  const double p_max = lo.precision.of(TaskKind::position).p_max;
  ASSERT_GT(s.precision.col(0).minCoeff(), 0.5 * p_max) << "the hand's position is precise before the corrections";
  const Eigen::MatrixXd before = s.precision;
  Correction first;
  first.t = 3.5;
  first.desired = first.stopped = Eigen::VectorXd::Zero(pool.total_dim());
  first.verdict = {Violation::none, Violation::demonstration};
  s.corrections.push_back(first);
  update_precision(s);
  const Eigen::MatrixXd after_first = s.precision;
  Correction second;
  second.t = 1.0;
  second.desired = second.stopped = Eigen::VectorXd::Zero(pool.total_dim());
  second.desired(0) = 0.4;
  CorrectionExample moved;
  moved.y = second.desired;
  moved.y(1) = 0.05;
  second.examples.push_back(moved);
  second.verdict = {Violation::corrected, Violation::none};
  s.corrections.push_back(second);
  update_precision(s);
  const Eigen::VectorXd times = s.times();
  for (int t = 0; t < n; ++t) {
    if (times[t] <= 2.25) {
      EXPECT_DOUBLE_EQ(s.precision(t, 0), 0.0) << times[t];
    }
    if (times[t] >= 2.25 + 4 * 0.25) {
      EXPECT_NEAR(s.precision(t, 0), after_first(t, 0), 1e-3 * p_max) << times[t];
      EXPECT_NEAR(s.precision(t, 1), after_first(t, 1), 1e-3 * p_max) << times[t];
    }
    // The first correction's raise of the frame (over the whole skill, where its spread is the same)
    // now stops at the midpoint too: before it the second correction, which left the frame alone, speaks.
    if (times[t] <= 2.25 - 4 * 0.25) {
      EXPECT_NEAR(s.precision(t, 1), before(t, 1), 1e-3 * p_max) << times[t];
    }
  }
  EXPECT_DOUBLE_EQ(after_first.col(1).minCoeff(), p_max) << "alone, the first raised the whole skill";
  // Without the first correction the same second one lowers the whole skill.
  s.corrections.erase(s.corrections.begin());
  update_precision(s);
  EXPECT_DOUBLE_EQ(s.precision.col(0).maxCoeff(), 0.0);
}
