#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "fixture.hpp"
#include "lfd/error.hpp"
#include "lfd/sim/sim_backend.hpp"

using namespace lfd;
using namespace lfd::sim;
using lfd::test::pr2;

namespace {
Eigen::Vector3d tool(const SimBackend& b, Hand h) {
  ModelData d(pr2());
  d.set_torso(b.state().torso);
  HandKinematics hk;
  hand_kinematics(pr2(), d, h, b.state().q, hk, false);
  return hk.pose.translation();
}
void run(SimBackend& b, double seconds, const Eigen::Vector3d& push = Eigen::Vector3d::Zero()) {
  for (int k = 0; k < static_cast<int>(seconds * 1000); ++k) {
    if (!push.isZero()) b.world().set_hand_wrench(Hand::right, push, Eigen::Vector3d::Zero());
    b.step();
  }
}
}  // namespace

TEST(SimBackend, SnapshotsCarryJointsObjectsAndTime) {
  SimBackend b(pr2());
  const RobotSnapshot s = b.state();
  EXPECT_EQ(s.joint_names, pr2().joint_names());
  EXPECT_EQ(s.q.size(), 16);
  EXPECT_EQ(s.objects.count("blue_block"), 1u);  // seen by the camera
  EXPECT_EQ(s.objects.count("green_block"), 1u);
  EXPECT_TRUE(b.torque_controlled());
  run(b, 0.1);
  EXPECT_NEAR(b.state().time, 0.1, 1e-9);
  const cv::Mat img = b.camera_image();
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 480);
}

TEST(SimBackend, RelaxedArmFloatsAndFollowsTheHandHeldArmResists) {
  SimBackend b(pr2());
  EXPECT_EQ(b.relax_arm(Hand::right), "");
  const Eigen::Vector3d p0 = tool(b, Hand::right);
  run(b, 2.0);
  EXPECT_LT((tool(b, Hand::right) - p0).norm(), 1e-3);  // relaxed, counterbalanced: stays
  EXPECT_TRUE(b.state().arm_relaxed[0]);
  run(b, 0.5, {0, 0, -10});  // a person pushes the hand down
  const Eigen::Vector3d moved = tool(b, Hand::right);
  EXPECT_LT(moved.z(), p0.z() - 0.02);
  b.hold_arm(Hand::right);
  run(b, 0.2);
  const Eigen::Vector3d held = tool(b, Hand::right);
  run(b, 1.0, {0, 0, -10});  // the same push against the held arm
  EXPECT_LT((tool(b, Hand::right) - held).norm(), 0.01);
  EXPECT_FALSE(b.state().arm_relaxed[0]);
}

TEST(SimBackend, TorquesAndJointTargetsMoveTheArm) {
  SimBackend b(pr2());
  const Eigen::VectorXd q0 = b.state().q;
  Eigen::VectorXd target = q0;
  target[3] += 0.2;  // elbow
  b.command_joint_targets(target, Eigen::VectorXd::Zero(16));
  run(b, 1.5);
  EXPECT_NEAR(b.state().q[3], target[3], 0.01);
  EXPECT_THROW(b.command_torques(Eigen::VectorXd::Zero(3)), Error);
}

TEST(SimBackend, BaseTwistMovesTheSceneAndStopsAtTheDeadMan) {
  SimBackendOptions opt;
  opt.truth_poses = true;
  SimBackend b(pr2(), opt);
  const double x0 = b.state().objects.at("blue_block").translation().x();
  b.command_base({0.1, 0, 0}, 0.2);  // 0.1 m/s forward, no new command after this one
  run(b, 1.0);
  const double x1 = b.state().objects.at("blue_block").translation().x();
  EXPECT_NEAR(x0 - x1, 0.1 * 0.2, 2e-3);  // moved for the 0.2 s of the dead-man timeout only
  EXPECT_NEAR(b.state().base_pose.x(), 0.02, 2e-3);
  EXPECT_THROW(b.command_base({NAN, 0, 0}, 0.2), Error);
  b.say("You have my attention.");
  EXPECT_EQ(b.said().back(), "You have my attention.");
}

TEST(SimBackend, AsyncPerceptionFollowsTheSceneWithoutStallingTheStep) {
  SimBackendOptions o;
  o.async_perception = true;
  SimBackend b(pr2(), o);
  b.world().place_block("blue_block", 3, 2);
  const Eigen::Vector3d truth = b.world().objects().at("blue_block").translation();
  // Step in real time for 0.6 s: the camera looks every 0.2 s on its own thread; no step waits for it.
  double slowest = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 600; ++k) {
    const auto s0 = std::chrono::steady_clock::now();
    b.step();
    slowest = std::max(slowest, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0).count());
    std::this_thread::sleep_until(t0 + std::chrono::milliseconds(k + 1));
  }
  const RobotSnapshot s = b.state();
  ASSERT_EQ(s.objects.count("blue_block"), 1u);
  EXPECT_LT((s.objects.at("blue_block").translation() - truth).norm(), 0.005);
  EXPECT_LT(slowest, 10.0);  // a synchronous detection takes about 17 ms
  // refresh_perception() looks at once, whatever the thread is doing.
  b.world().place_block("blue_block", 2, 4);
  b.refresh_perception();
  EXPECT_LT((b.state().objects.at("blue_block").translation() - b.world().objects().at("blue_block").translation()).norm(), 0.005);
}
