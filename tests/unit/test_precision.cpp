#include <gtest/gtest.h>

#include "lfd/error.hpp"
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

TEST(Calibration, LargestStdOverRandomMotionDividedByFive) {
  const TaskSpacePool pool = TaskSpacePool::from_names({"right_hand.position", "right_hand.gripper"});
  // Three "random motions", 2 time steps, dims: position x y z, gripper.
  std::vector<Eigen::MatrixXd> tr(3, Eigen::MatrixXd::Zero(2, 4));
  tr[0](1, 0) = 1.0;
  tr[1](1, 0) = 2.0;
  tr[2](1, 0) = 3.0;  // std 1 at t = 1 in x
  tr[0](0, 3) = 0.1;
  tr[1](0, 3) = 0.1;
  tr[2](0, 3) = 0.4;  // std 0.1732 in the gripper
  const auto s = calibrate_sigma_max(pool, tr, 5.0);
  EXPECT_NEAR(s[static_cast<int>(TaskKind::position)], 1.0 / 5.0, 1e-12);
  EXPECT_NEAR(s[static_cast<int>(TaskKind::gripper)], std::sqrt(0.03) / 5.0, 1e-12);
  EXPECT_THROW((void)calibrate_sigma_max(pool, {tr[0]}), Error);
}
