#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "fixture.hpp"
#include "lfd/config.hpp"
#include "lfd/learn.hpp"
#include "lfd/sim/camera.hpp"

using namespace lfd;
using namespace lfd::sim;
using lfd::test::pr2;

TEST(Camera, LooksAtThePaperWithKinectIntrinsics) {
  World w(pr2());
  const CameraOptions opt;
  const cv::Mat img = render_head_camera(w, opt);
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 480);
  // The paper's centre projects near the image centre.
  const Eigen::Isometry3d cam = camera_pose(pr2(), w.options().torso, opt);
  const Eigen::Vector3d c = cam.inverse() * (w.paper().pose * Eigen::Vector3d(0.15, 0.125, 0));
  EXPECT_GT(c.z(), 0.8);
  EXPECT_NEAR(opt.fx * c.x() / c.z() + opt.cx, 320, 80);
  EXPECT_NEAR(opt.fy * c.y() / c.z() + opt.cy, 240, 80);
}

TEST(Camera, MarkerPosesAgreeWithTheSimulatorOnEveryCell) {
  World w(pr2());
  const CameraOptions opt;
  double worst = 0, worst_yaw = 0;
  for (int col = 1; col <= 5; ++col)
    for (int row = 1; row <= 5; ++row) {
      if (col == 1 && row == 5) continue;  // next to the green block's cell is fine, its own cell is taken
      w.place_block("blue_block", col, row);
      const Scene truth = w.objects(), seen = perceive_blocks(w, opt, static_cast<unsigned>(col * 10 + row));
      ASSERT_EQ(seen.count("blue_block"), 1u) << col << "," << row;
      // Next to the green block the blue block's board hides the green tag (as a real one would):
      // then the green block is simply not seen.
      const bool near_green = (truth.at("blue_block").translation() - truth.at("green_block").translation()).norm() < 0.08;
      if (!near_green) {
        ASSERT_EQ(seen.count("green_block"), 1u) << col << "," << row;
      }
      for (const char* b : {"blue_block", "green_block"}) {
        if (!seen.count(b)) continue;
        worst = std::max(worst, (seen.at(b).translation() - truth.at(b).translation()).norm());
        worst_yaw = std::max(worst_yaw, Eigen::AngleAxisd(seen.at(b).linear().transpose() * truth.at(b).linear()).angle());
      }
      // The tag is at least 50 px across in the image.
      const Eigen::Isometry3d cam = camera_pose(pr2(), w.options().torso, opt);
      const Eigen::Vector3d a = cam.inverse() * (truth.at("blue_block") * Eigen::Vector3d(-0.05, 0, 0.12));
      const Eigen::Vector3d b = cam.inverse() * (truth.at("blue_block") * Eigen::Vector3d(0.05, 0, 0.12));
      EXPECT_GE(std::hypot(opt.fx * (a.x() / a.z() - b.x() / b.z()), opt.fy * (a.y() / a.z() - b.y() / b.z())), 50.0);
    }
  EXPECT_LT(worst, 0.005) << "m";
  EXPECT_LT(worst_yaw, 0.07) << "rad";
}

TEST(Camera, AnUnseenBlockIsMissingAndItsTaskSpacesAreSwitchedOff) {
  World w(pr2());
  CameraOptions opt;
  opt.tag_ids.erase("green_block");  // its tag is not one the detector knows: it is not seen
  const Scene seen = perceive_blocks(w, opt);
  EXPECT_EQ(seen.count("green_block"), 0u);
  EXPECT_EQ(seen.count("blue_block"), 1u);
  CameraOptions away;
  away.head_pan = 1.5;  // looking to the left: nothing on the paper is in view
  EXPECT_TRUE(perceive_blocks(w, away).empty());
  // The reproduction plan switches the green block's task spaces off.
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  ModelData data(pr2());
  PoolValues pv;
  evaluate(pr2(), data, pool, w.q(), seen, nullptr, pv, false);
  for (int i = 0; i < pool.size(); ++i)
    EXPECT_EQ(pv.available[i] == 0, pool.spaces()[i].object == "green_block") << pool.spaces()[i].name;
}
