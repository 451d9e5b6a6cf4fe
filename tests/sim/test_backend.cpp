#include <chrono>
#include <condition_variable>
#include <mutex>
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
  // The real detector behind a gate the test opens, on the perception thread only: while a detection
  // is held there, the world steps on (600 steps, three perception periods); once it is let through,
  // the next step publishes what it saw. A step that waited for the camera would never return here (the
  // gate's one-minute limit then fails the test), whatever the machine's speed.
  std::mutex m;
  std::condition_variable cv;
  bool open = false, timed_out = false;
  int started = 0, finished = 0;
  const auto test_thread = std::this_thread::get_id();
  SimBackendOptions o;
  o.async_perception = true;
  o.detect = [&](const CameraView& v, const CameraOptions& c, unsigned seed) {
    if (std::this_thread::get_id() == test_thread) return perceive_blocks(v, c, seed);
    {
      std::unique_lock<std::mutex> lock(m);
      ++started;
      if (!cv.wait_for(lock, std::chrono::minutes(1), [&] { return open; })) timed_out = true;
    }
    Scene seen = perceive_blocks(v, c, seed);
    std::lock_guard<std::mutex> lock(m);
    ++finished;
    cv.notify_all();
    return seen;
  };
  const auto count = [&](const auto& n) {
    std::lock_guard<std::mutex> lock(m);
    return n;
  };
  const auto wait_finished = [&](int n) {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return finished == n; });
  };
  SimBackend b(pr2(), o);  // looks once on this thread, then hands the first period's view to its thread
  const Eigen::Vector3d before = b.state().objects.at("blue_block").translation();
  b.world().place_block("blue_block", 3, 2);
  const Eigen::Vector3d truth = b.world().objects().at("blue_block").translation();
  ASSERT_GT((truth - before).norm(), 0.02);
  for (int k = 0; k < 600; ++k) b.step();
  EXPECT_EQ(count(started), 1);  // one view in flight; the periods that fell due meanwhile queued no more
  EXPECT_EQ(count(finished), 0);
  {
    std::lock_guard<std::mutex> lock(m);
    open = true;
  }
  cv.notify_all();
  wait_finished(1);
  b.step();  // publishes the held view's result: the scene as it was before the block moved
  EXPECT_LT((b.state().objects.at("blue_block").translation() - before).norm(), 1e-9);
  // The next period's view is of the moved block.
  for (int k = 0; k < 1000 && count(started) < 2; ++k) b.step();
  ASSERT_EQ(count(started), 2);
  wait_finished(2);
  // The thread stores its result just after the detector returns; the step after that publishes it.
  const auto seen_moved = [&] {
    const RobotSnapshot s = b.state();
    return s.objects.count("blue_block") == 1 && (s.objects.at("blue_block").translation() - truth).norm() < 0.005;
  };
  const auto limit = std::chrono::steady_clock::now() + std::chrono::minutes(1);  // a hang limit, not a speed
  while (!seen_moved() && std::chrono::steady_clock::now() < limit) {
    std::this_thread::yield();
    b.step();
  }
  EXPECT_TRUE(seen_moved());
  EXPECT_FALSE(count(timed_out));
  // refresh_perception() looks at once, on the caller's thread, whatever the perception thread is doing.
  b.world().place_block("blue_block", 2, 4);
  b.refresh_perception();
  EXPECT_LT((b.state().objects.at("blue_block").translation() - b.world().objects().at("blue_block").translation()).norm(), 0.005);
}
