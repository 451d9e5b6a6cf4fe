#include <cmath>
#include <gtest/gtest.h>

#include "learn_fixture.hpp"
#include "lfd/error.hpp"
#include "lfd/learn.hpp"
#include "lfd/skill.hpp"
#include "lfd/precision.hpp"

using namespace lfd;

// Eq. 4.1 / 4.2 with p_max = 80, sigma_max = 0.04.
TEST(Precision, ExactValuesOfEquations41And42) {
  const double pm = 80, sm = 0.04;
  // No label: eq. 4.1.
  EXPECT_DOUBLE_EQ(precision_value(0.0, pm, sm, Importance::none), 80.0);
  EXPECT_DOUBLE_EQ(precision_value(0.02, pm, sm, Importance::none), 40.0);
  EXPECT_DOUBLE_EQ(precision_value(0.04, pm, sm, Importance::none), 0.0);
  EXPECT_DOUBLE_EQ(precision_value(0.5, pm, sm, Importance::none), 0.0);
  // Important: p_min = p_max / 2, capped at p_max.
  EXPECT_DOUBLE_EQ(precision_value(0.0, pm, sm, Importance::important), 80.0);
  EXPECT_DOUBLE_EQ(precision_value(0.02, pm, sm, Importance::important), 80.0);
  EXPECT_DOUBLE_EQ(precision_value(0.03, pm, sm, Importance::important), 60.0);
  EXPECT_DOUBLE_EQ(precision_value(0.04, pm, sm, Importance::important), 40.0);
  EXPECT_DOUBLE_EQ(precision_value(1.0, pm, sm, Importance::important), 40.0);
  // Very important: p_min = 3/4 p_max.
  EXPECT_DOUBLE_EQ(precision_value(0.0, pm, sm, Importance::very_important), 80.0);
  EXPECT_DOUBLE_EQ(precision_value(0.02, pm, sm, Importance::very_important), 80.0);
  EXPECT_DOUBLE_EQ(precision_value(0.035, pm, sm, Importance::very_important), 70.0);
  EXPECT_DOUBLE_EQ(precision_value(0.04, pm, sm, Importance::very_important), 60.0);
  // Unimportant: discarded for every sigma.
  EXPECT_DOUBLE_EQ(precision_value(0.0, pm, sm, Importance::unimportant), 0.0);
  EXPECT_DOUBLE_EQ(precision_value(0.02, pm, sm, Importance::unimportant), 0.0);
  EXPECT_DOUBLE_EQ(precision_value(0.1, pm, sm, Importance::unimportant), 0.0);
  EXPECT_DOUBLE_EQ(importance_bias(Importance::important, 100), 50.0);
  EXPECT_DOUBLE_EQ(importance_bias(Importance::very_important, 100), 75.0);
  EXPECT_DOUBLE_EQ(importance_bias(Importance::none, 100), 0.0);
}

TEST(Precision, TrajectoryAppliesTheRulePerTimeStep) {
  KindParams kp;
  kp.p_max = 10;
  kp.sigma_max = 1;
  const Eigen::VectorXd sigma = Eigen::Vector4d(0, 0.25, 0.5, 2);
  EXPECT_TRUE(precision_trajectory(sigma, kp, Importance::none).isApprox(Eigen::Vector4d(10, 7.5, 5, 0)));
  EXPECT_TRUE(precision_trajectory(sigma, kp, Importance::important).isApprox(Eigen::Vector4d(10, 10, 10, 5)));
}

TEST(Selection, ScopesFollowTables51And52) {
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  auto names = [&](const std::vector<int>& idx) {
    std::vector<std::string> v;
    for (int i : idx) v.push_back(pool.spaces()[i].name);
    return v;
  };
  // "the position of the right hand": only the hand's position map.
  EXPECT_EQ(names(select(pool, {"right_hand", TaskKind::position})), (std::vector<std::string>{"right_hand.position"}));
  // "the right hand": every task space of that hand.
  EXPECT_EQ(select(pool, {"right_hand", std::nullopt}).size(), 7u);
  // "the blue block": every task space that refers to it, both hands.
  EXPECT_EQ(names(select(pool, {"blue_block", std::nullopt})),
            (std::vector<std::string>{"right_hand.relative_position.blue_block", "right_hand.alignment.blue_block",
                                      "left_hand.relative_position.blue_block", "left_hand.alignment.blue_block"}));
  // "the relative position of the green block" and "the relative orientation of ..." (alignment).
  EXPECT_EQ(names(select(pool, {"green_block", TaskKind::relative_position})),
            (std::vector<std::string>{"right_hand.relative_position.green_block", "left_hand.relative_position.green_block"}));
  EXPECT_EQ(names(select(pool, {"green_block", TaskKind::alignment})),
            (std::vector<std::string>{"right_hand.alignment.green_block", "left_hand.alignment.green_block"}));
  // "the position of the blue block" means its relative position; "orientation" its alignment.
  EXPECT_EQ(select(pool, {"blue_block", TaskKind::position}), select(pool, {"blue_block", TaskKind::relative_position}));
  EXPECT_EQ(select(pool, {"blue_block", TaskKind::orientation}), select(pool, {"blue_block", TaskKind::alignment}));
  // "the orientation of the left hand" is the quaternion map.
  EXPECT_EQ(names(select(pool, {"left_hand", TaskKind::orientation})), (std::vector<std::string>{"left_hand.orientation"}));
  try {
    (void)select(pool, {"red_block", std::nullopt});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("red_block"), std::string::npos);
    EXPECT_NE(e.accepted().find("blue_block"), std::string::npos);
  }
  EXPECT_THROW((void)select(pool, {"blue_block", TaskKind::gripper}), Error);
}

TEST(Calibration, ReproducesAKnownStdFromSyntheticMotions) {
  // Three "random motions" with a known spread: x = a_k sin(pi s), y = z = 0, gripper = b_k, s in [0, 1].
  // The sample std of a = (0.1, 0.2, 0.3) is 0.1, largest at s = 1/2; eq. 4.1's sigma of the position
  // task space averages the variance over its 3 dimensions: 0.1 / sqrt(3). The gripper's b = (0.1, 0.1,
  // 0.4) has std sqrt(0.03) everywhere. Divided by five (§6.1).
  const TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.position", "right_hand.gripper"});
  LearnOptions opt;
  opt.precision.of(TaskKind::position).prior_std = 1e-5;
  opt.precision.of(TaskKind::gripper).prior_std = 1e-5;
  opt.precision.of(TaskKind::orientation).sigma_max = 0.123;
  const int n = 200;
  std::vector<Demonstration> motions;
  const double a[] = {0.1, 0.2, 0.3}, b[] = {0.1, 0.1, 0.4};
  for (int k = 0; k < 3; ++k)  // each resampled over its own duration
    motions.push_back(lfd::test::values_demonstration("motion-" + std::to_string(k + 1), pool, n, 5.0 + k, [&](int t, auto row) {
      row(0) = a[k] * std::sin(M_PI * t / (n - 1.0));
      row(3) = b[k];
    }));
  const auto s = calibrate_sigma_max(pool, motions, opt, 5.0);
  EXPECT_NEAR(s[static_cast<int>(TaskKind::position)], 0.1 / std::sqrt(3.0) / 5.0, 2e-4);
  EXPECT_NEAR(s[static_cast<int>(TaskKind::gripper)], std::sqrt(0.03) / 5.0, 2e-4);
  // A kind the pool lacks keeps the configured value.
  EXPECT_EQ(s[static_cast<int>(TaskKind::orientation)], 0.123);
  // It is the same sigma eq. 4.1 compares with: the skill learned from the motions (not time-warped)
  // has, at its largest, five times the calibrated sigma_max.
  LearnOptions plain = opt;
  plain.align = false;
  const Eigen::MatrixXd sd = task_std(learn_skill(pool, motions, plain));
  EXPECT_NEAR(sd.col(0).maxCoeff() / 5.0, s[static_cast<int>(TaskKind::position)], 1e-12);
  EXPECT_THROW((void)calibrate_sigma_max(pool, {motions[0]}, opt), Error);
  EXPECT_THROW((void)calibrate_sigma_max(pool, motions, opt, 0.0), Error);
}

namespace {
// Three concurrent frames of the right hand: absolute, relative to the blue block, relative to the
// green block (fixed: as the hand). In demonstration k (of `count`) the hand is offset by 1 cm times
// (k - 1.5) times a sine over the skill (~1.3 cm spread for four), the blue block's frame by
// blue_spread times that; 100 samples over 5 s.
const TaskSpacePool kConcurrent = TaskSpacePool::from_names(
    {"right_hand.position", "right_hand.relative_position.blue_block", "right_hand.relative_position.green_block"});
std::vector<Demonstration> concurrent_motions(double blue_spread, int count = 4) {
  std::vector<Demonstration> out;
  const int n = 100;
  for (int k = 0; k < count; ++k)
    out.push_back(lfd::test::values_demonstration("demo-" + std::to_string(k + 1), kConcurrent, n, 5.0, [&](int t, auto row) {
      const double s = std::sin(M_PI * t / (n - 1.0)), x = 0.01 * (k - 1.5) * s;
      row(0) = 0.4 + x;
      row(3) = 0.1 + blue_spread * x;
      row(6) = -0.2 + x;
      for (int c : {2, 5, 8}) row(c) = 0.05 * s;
    }));
  return out;
}
}  // namespace

// Issue 14's inverse-variance selection (PrecisionConfig::selection): among a hand's unlabelled
// concurrent task spaces, each is scaled by (sigma_min / sigma)^2 at every time; equal spreads (the
// object never moved) give exactly the thesis's eq. 4.1; labelled task spaces keep the thesis rule.
TEST(Selection, InverseVarianceWeighsConcurrentTaskSpacesAgainstEachOther) {
  const TaskSpacePool& pool = kConcurrent;
  auto motions = [](double blue_spread) { return concurrent_motions(blue_spread); };
  LearnOptions thesis;
  thesis.align = false;
  thesis.precision.of(TaskKind::position).sigma_max = 0.05;
  thesis.precision.of(TaskKind::relative_position).sigma_max = 0.05;
  LearnOptions plus = thesis;
  plus.precision.selection = SelectionRule::inverse_variance;
  // Nothing distinguishes the frames: the same precision as the thesis's rule (to rounding: the frames'
  // offsets change the regression's last bits).
  {
    const Skill a = learn_skill(pool, motions(1.0), thesis), b = learn_skill(pool, motions(1.0), plus);
    EXPECT_LT((a.precision - b.precision).cwiseAbs().maxCoeff(), 1e-9);
  }
  // The blue block's frame spreads a fifth as much: it keeps its precision, the others lose (1/5)^2-ish.
  const Skill a = learn_skill(pool, motions(0.2), thesis);
  Skill b = learn_skill(pool, motions(0.2), plus);
  const Eigen::MatrixXd sd = task_std(a);
  const int t = 50;
  EXPECT_DOUBLE_EQ(b.precision(t, 1), a.precision(t, 1));
  for (int i : {0, 2}) {
    const double w = (sd(t, 1) / sd(t, i)) * (sd(t, 1) / sd(t, i));
    EXPECT_NEAR(b.precision(t, i), a.precision(t, i) * w, 1e-9);
    EXPECT_LT(b.precision(t, i), 0.2 * a.precision(t, i));
  }
  // Spoken labels override it: the labelled task space has the thesis rule's value again.
  Skill c = a;
  set_importance(b, {"green_block", TaskKind::relative_position}, Importance::important);
  set_importance(c, {"green_block", TaskKind::relative_position}, Importance::important);
  EXPECT_DOUBLE_EQ(b.precision(t, 2), c.precision(t, 2));
  // Stored and read back with the skill.
  EXPECT_EQ(skill_from_text(skill_to_json(b).dump()).precision_config.selection, SelectionRule::inverse_variance);
  EXPECT_THROW((void)selection_from_name("best"), Error);
}

// Issue 14's second candidate, leave-one-out (PrecisionConfig::selection): each frame is judged by how
// well the others' ProMP, conditioned on a held-out demonstration's start, predicts it.
TEST(Selection, LeaveOneOutJudgesEachFrameByItsHeldOutPrediction) {
  const TaskSpacePool& pool = kConcurrent;
  const int n = 100;
  auto motions = [](double blue_spread, int count) { return concurrent_motions(blue_spread, count); };
  LearnOptions thesis;
  thesis.align = false;
  thesis.precision.of(TaskKind::position).sigma_max = 0.05;
  thesis.precision.of(TaskKind::relative_position).sigma_max = 0.05;
  LearnOptions loo = thesis;
  loo.precision.selection = SelectionRule::leave_one_out;
  const int t = 50;
  const double s50 = std::sin(M_PI * t / (n - 1.0));
  // Two demonstrations: each is predicted by the other alone (its ProMP only the prior's spread, so the
  // start tells nothing more), 1 cm times the sine apart in one of three dimensions.
  {
    const Skill two = learn_skill(pool, motions(1.0, 2), loo);
    ASSERT_EQ(two.loo_error.rows(), n);
    EXPECT_NEAR(two.loo_error(t, 0), 0.01 * s50 / std::sqrt(3.0), 0.01 * two.loo_error(t, 0));
  }
  // Nothing distinguishes the frames (the object never moved): the thesis rule's precision.
  {
    const Skill a = learn_skill(pool, motions(1.0, 4), thesis), b = learn_skill(pool, motions(1.0, 4), loo);
    EXPECT_LT((a.precision - b.precision).cwiseAbs().maxCoeff(), 1e-9);
  }
  // The blue block's frame varies a fifth as much and predicts the held-out demonstrations better: it
  // keeps its precision, the others lose (e_min / e)^2.
  const Skill a = learn_skill(pool, motions(0.2, 4), thesis);
  const Skill b = learn_skill(pool, motions(0.2, 4), loo);
  EXPECT_LT(b.loo_error(t, 1), 0.25 * b.loo_error(t, 0));
  EXPECT_NEAR(b.loo_error(t, 2), b.loo_error(t, 0), 1e-12);
  EXPECT_DOUBLE_EQ(b.precision(t, 1), a.precision(t, 1));
  for (int i : {0, 2}) {
    const double w = (b.loo_error(t, 1) / b.loo_error(t, i)) * (b.loo_error(t, 1) / b.loo_error(t, i));
    EXPECT_NEAR(b.precision(t, i), a.precision(t, i) * w, 1e-9);
    EXPECT_LT(b.precision(t, i), 0.07 * a.precision(t, i));
  }
  // One demonstration predicts nothing: exactly the thesis rule.
  {
    const Skill one = learn_skill(pool, motions(0.2, 1), loo), ref = learn_skill(pool, motions(0.2, 1), thesis);
    EXPECT_EQ(one.loo_error.size(), 0);
    EXPECT_EQ(one.precision, ref.precision);
  }
  // Spoken labels override it; the errors are stored with the skill and give the same precision back.
  Skill c = b, d = a;
  set_importance(c, {"green_block", TaskKind::relative_position}, Importance::important);
  set_importance(d, {"green_block", TaskKind::relative_position}, Importance::important);
  EXPECT_DOUBLE_EQ(c.precision(t, 2), d.precision(t, 2));
  Skill back = skill_from_text(skill_to_json(b).dump());
  EXPECT_EQ(back.precision_config.selection, SelectionRule::leave_one_out);
  EXPECT_LT((back.loo_error - b.loo_error).cwiseAbs().maxCoeff(), 1e-12);
  update_precision(back);
  EXPECT_LT((back.precision - b.precision).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(selection_from_name("leave_one_out"), SelectionRule::leave_one_out);
}
