#include <gtest/gtest.h>

#include "fixture.hpp"
#include "lfd/error.hpp"
#include "lfd/sim/world.hpp"
#include "lfd/synthetic.hpp"

using namespace lfd;
using namespace lfd::sim;
using lfd::test::pr2;

namespace {
Eigen::VectorXd posture() {
  Eigen::VectorXd q = synthetic_start_posture();  // the left arm raised, clear of the table
  q.segment<7>(0) << -0.6, 0.4, -0.8, -1.3, 0.3, -0.9, 0.2;
  q[14] = 0.02;
  q[15] = 0.02;
  return q;
}
Eigen::Isometry3d model_tool(const Eigen::VectorXd& q, Hand h, double torso) {
  ModelData d(pr2());
  d.set_torso(torso);
  HandKinematics hk;
  hand_kinematics(pr2(), d, h, q, hk, false);
  return hk.pose;
}
}  // namespace

TEST(World, BodiesMatchTheModelAfterReset) {
  World w(pr2());
  const Eigen::VectorXd q = posture();
  w.reset(q);
  EXPECT_LT((w.q() - q).cwiseAbs().maxCoeff(), 1e-12);
  for (Hand h : {Hand::right, Hand::left}) {
    const Eigen::Isometry3d a = w.tool_pose(h), b = model_tool(q, h, w.options().torso);
    EXPECT_LT((a.translation() - b.translation()).norm(), 1e-9);
    EXPECT_LT((a.linear() - b.linear()).norm(), 1e-9);
  }
}

TEST(World, JointReadingsFollowTheModelWhileMoving) {
  World w(pr2());
  w.reset(posture());
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(16);
  tau[3] = 2.0;   // elbow flex, positive
  tau[14] = 5.0;  // right gripper opens
  for (int k = 0; k < 300; ++k) {
    w.set_torques(tau);
    w.step();
  }
  const Eigen::VectorXd q = w.q();
  EXPECT_GT(q[3], posture()[3] + 0.01);
  EXPECT_GT(q[14], posture()[14] + 0.001);
  // The simulated tool frame is where the model puts it for the simulated joint angles.
  EXPECT_LT((w.tool_pose(Hand::right).translation() - model_tool(q, Hand::right, w.options().torso).translation()).norm(), 2e-4);
}

TEST(World, RelaxedArmUnderGravityCompensationDriftsLessThanOneMillimetreInTenSeconds) {
  World w(pr2());
  w.reset(posture());
  const Eigen::Vector3d p0 = w.tool_pose(Hand::right).translation(), l0 = w.tool_pose(Hand::left).translation();
  for (int k = 0; k < 10000; ++k) w.step();  // no torques: the counterbalance alone
  EXPECT_LT((w.tool_pose(Hand::right).translation() - p0).norm(), 1e-3);
  EXPECT_LT((w.tool_pose(Hand::left).translation() - l0).norm(), 1e-3);
  EXPECT_NEAR(w.time(), 10.0, 1e-9);
}

TEST(World, PencilDrawsOnlyWhereItTouchesThePaper) {
  World w(pr2());
  const Paper& paper = w.paper();
  const Eigen::Vector3d c = paper.cell_center(3, 3);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pencil_down();
  T.translation() = c + Eigen::Vector3d(0, 0, w.options().pencil_length + 0.02);  // tip 2 cm above
  const Eigen::VectorXd q = arm_ik(pr2(), w.options().torso, Hand::right, T, posture());
  w.reset(q);
  EXPECT_NEAR((w.pencil_tip() - (c + Eigen::Vector3d(0, 0, 0.02))).norm(), 0, 2e-4);  // IK tolerance
  // Hovering: nothing drawn.
  for (int k = 0; k < 500; ++k) w.step();
  EXPECT_TRUE(w.strokes().empty());
  EXPECT_FALSE(drawing_metrics(w.strokes(), paper.cell_center_paper(3, 3)).drawn);
  // Pressed down by a hand: marks where the tip is (the relaxed arm may slide a little while pressed).
  for (int k = 0; k < 1500; ++k) {
    w.set_hand_wrench(Hand::right, {0, 0, -8.0}, Eigen::Vector3d::Zero());
    w.step();
    if (!w.strokes().empty() && w.pencil_force() > w.options().press_threshold) {
      const Eigen::Vector2d tip = paper.to_paper(w.pencil_tip());
      ASSERT_LT((w.strokes().back().points.back() - tip).norm(), w.options().pencil_radius + 1e-3) << "step " << k;
    }
  }
  ASSERT_FALSE(w.strokes().empty());
  const DrawingMetrics m = drawing_metrics(w.strokes(), paper.cell_center_paper(3, 3));
  EXPECT_TRUE(m.drawn);
  EXPECT_LT(m.d_min, 0.02);
  EXPECT_GT(w.pencil_force(), w.options().press_threshold);
  // Lifted: the drawing stays, no new points.
  const int before = m.points;
  for (int k = 0; k < 800; ++k) {
    w.set_hand_wrench(Hand::right, {0, 0, 10.0}, Eigen::Vector3d::Zero());
    w.step();
  }
  EXPECT_EQ(drawing_metrics(w.strokes(), paper.cell_center_paper(3, 3)).points, before);
  EXPECT_GT(w.pencil_tip().z(), paper.pose.translation().z() + 0.005);
}

// The pencil is held compliantly (WorldOptions::pencil_stiffness): pressed by a hand and at rest, the
// contact carries the hand's force and the tip stands in the paper by force / stiffness (4 N: 1.33 mm);
// the rigid pencil (stiffness 0) stops on the surface.
TEST(World, ACompliantPencilPressesIntoThePaperByForceOverStiffness) {
  for (const double k : {3000.0, 0.0}) {
    WorldOptions o;
    o.pencil_stiffness = k;
    World w(pr2(), o);
    const Paper& paper = w.paper();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = pencil_down();
    T.translation() = paper.cell_center(3, 3) + Eigen::Vector3d(0, 0, o.pencil_length + 0.005);
    w.reset(arm_ik(pr2(), o.torso, Hand::right, T, posture()));
    double depth = 0;
    for (int i = 0; i < 3000; ++i) {  // 3 s: down onto the paper, then at rest pressing
      w.set_hand_wrench(Hand::right, {0, 0, -4.0}, Eigen::Vector3d::Zero());
      w.step();
      depth = paper.pose.translation().z() - w.pencil_tip().z();
    }
    std::printf("k %.0f N/m: force %.2f N, depth %.3f mm\n", k, w.pencil_force(), 1000 * depth);
    EXPECT_NEAR(w.pencil_force(), 4.0, 0.1) << "k " << k;
    if (k > 0) {
      EXPECT_NEAR(depth, w.pencil_force() / k, 0.05 * w.pencil_force() / k) << "Hooke's law at rest";
      EXPECT_GT(depth, 0.5e-3);
    } else {
      EXPECT_LT(depth, 0.1e-3) << "a rigid pencil stops on the surface";
    }
  }
}

TEST(World, BlocksStandOnCellsAndBadCellsAreRejected) {
  World w(pr2());
  w.place_block("blue_block", 2, 5);
  const Scene s = w.objects();
  const Eigen::Vector3d expect = w.paper().cell_center(2, 5) + Eigen::Vector3d(0, 0, 0.02);
  EXPECT_LT((s.at("blue_block").translation() - expect).norm(), 1e-12);
  EXPECT_THROW(w.place_block("blue_block", 0, 1), Error);
  EXPECT_THROW(w.place_block("blue_block", 1, 6), Error);  // the green block is there
  EXPECT_THROW(w.place_block("red_block", 1, 1), Error);
  // Several at once: all or nothing; a swap is one move.
  EXPECT_THROW(w.place_blocks({{"blue_block", {3, 3}}, {"green_block", {9, 9}}}), Error);
  EXPECT_EQ(w.block_cell("blue_block"), (std::array<int, 2>{2, 5}));
  EXPECT_THROW(w.place_blocks({{"blue_block", {1, 6}}}), Error);
  w.place_blocks({{"blue_block", {1, 6}}, {"green_block", {2, 5}}});
  EXPECT_EQ(w.block_cell("blue_block"), (std::array<int, 2>{1, 6}));
  EXPECT_EQ(w.block_cell("green_block"), (std::array<int, 2>{2, 5}));
  EXPECT_FALSE(w.target_cell()) << "no cell below the last row";
  w.place_blocks({{"blue_block", {2, 5}}, {"green_block", {1, 6}}});
  // The target is the cell below the blue block.
  EXPECT_EQ(w.target_cell(), (std::array<int, 2>{2, 6}));
  EXPECT_EQ(target_cell(w.paper(), {5, 1}), (std::array<int, 2>{5, 2}));
  EXPECT_FALSE(target_cell(w.paper(), {3, 6}));
  // Driving the base forward 10 cm brings the scene 10 cm closer.
  w.move_base(0.1, 0, 0);
  EXPECT_NEAR(w.objects().at("blue_block").translation().x(), expect.x() - 0.1, 1e-12);
}

TEST(DrawingMetrics, NearestFurthestAndLength) {
  std::vector<Stroke> s(1);
  s[0].points = {{0.0, 0.0}, {0.03, 0.0}, {0.03, 0.04}};
  const DrawingMetrics m = drawing_metrics(s, {0.0, 0.01});
  EXPECT_NEAR(m.d_min, 0.01, 1e-12);
  EXPECT_NEAR(m.d_max, std::hypot(0.03, 0.03), 1e-12);
  EXPECT_NEAR(m.length, 0.05, 1e-12);
  EXPECT_FALSE(drawing_metrics({}, {0, 0}).drawn);
}

TEST(World, JointStopsHoldTheUrdfLimits) {
  World w(pr2());
  Eigen::VectorXd q = posture();
  q[3] = -0.3;  // elbow near its 0 upper limit
  w.reset(q);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(16);
  tau[3] = 15.0;  // pushes the elbow open, past the limit
  double worst = -1e9;
  for (int k = 0; k < 1500; ++k) {
    w.set_torques(tau);
    w.step();
    worst = std::max(worst, w.q()[3]);
  }
  EXPECT_LT(worst, 0.01);  // the stop holds (a soft constraint: millimetres of give)
  EXPECT_GT(w.q()[3], -0.05);
}
