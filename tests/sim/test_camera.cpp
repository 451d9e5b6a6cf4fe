#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "fixture.hpp"
#include "lfd/config.hpp"
#include "lfd/error.hpp"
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

// A third block whose marker no configured object carries is seen as "marker_<id>" (a new object the
// teacher can name) where it really is, on every cell, beside the blue and green blocks.
TEST(Camera, AThirdBlocksMarkerIsSeenAsANewObjectOnEveryCell) {
  WorldOptions wo;
  wo.third_block_marker = 3;
  World w(pr2(), wo);
  // A tag board's square in the image (scale 1: the marker's own black square, 1.2 with the margin).
  const auto board_in_image = [&](const Eigen::Isometry3d& block, double height, double scale) {
    const CameraOptions o;
    const Eigen::Isometry3d cam = camera_pose(pr2(), w.options().torso, o);
    const double s = o.tag_size * scale / 2, z = w.options().block_size / 2 + height;
    std::vector<cv::Point2f> px;
    for (const auto& c : {Eigen::Vector3d(-s, s, z), Eigen::Vector3d(s, s, z), Eigen::Vector3d(s, -s, z), Eigen::Vector3d(-s, -s, z)}) {
      const Eigen::Vector3d p = cam.inverse() * (block * c);
      px.emplace_back(static_cast<float>(o.fx * p.x() / p.z() + o.cx), static_cast<float>(o.fy * p.y() / p.z() + o.cy));
    }
    return px;
  };
  const auto overlap = [](const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
    std::vector<cv::Point2f> both;
    return cv::intersectConvexConvex(a, b, both);
  };
  ASSERT_EQ(w.blocks(), (std::vector<std::string>{"blue_block", "green_block", "marker_3"}));
  EXPECT_EQ(w.block_cell("marker_3"), (std::array<int, 2>{5, 1}));
  const CameraOptions opt;
  double worst = 0;
  int seen_on = 0, cells = 0;
  for (int col = 1; col <= 5; ++col)
    for (int row = 1; row <= 6; ++row) {
      if ((col == 1 && row == 6) || (col == 2 && row == 3)) continue;  // the green and the blue blocks' cells
      w.place_block("marker_3", col, row);
      const Scene truth = w.objects(), seen = perceive_blocks(w, opt, static_cast<unsigned>(col * 10 + row));
      ++cells;
      // The blue block's board stands higher: where the two boards overlap in the image, the third
      // block's marker is (partly) hidden, as a real one would be.
      const bool behind_blue = overlap(board_in_image(truth.at("marker_3"), opt.unnamed_tag_height, 1.0),
                                       board_in_image(truth.at("blue_block"), opt.tag_heights.at("blue_block"), 1.2)) > 0;
      if (!seen.count("marker_3")) {
        EXPECT_TRUE(behind_blue) << "not seen at " << col << "," << row;
        continue;
      }
      ++seen_on;
      worst = std::max(worst, (seen.at("marker_3").translation() - truth.at("marker_3").translation()).norm());
      EXPECT_EQ(seen.count("blue_block"), 1u) << col << "," << row;
    }
  std::printf("the third block seen on %d of %d free cells\n", seen_on, cells);
  EXPECT_GE(seen_on, cells / 2);  // measured: 16 of 28 cells with the blue block at (2,3), the rest behind its board
  EXPECT_LT(worst, 0.005) << "m";
  // Not reported when the camera is told to look for the named blocks only.
  CameraOptions named_only;
  named_only.report_unnamed = false;
  w.place_block("marker_3", 5, 1);
  EXPECT_EQ(perceive_blocks(w, named_only).count("marker_3"), 0u);
  // The target may be below it; a block the world does not have cannot be the target.
  w.set_target_block("marker_3");
  EXPECT_EQ(w.target_cell(), (std::optional<std::array<int, 2>>{{5, 2}}));
  EXPECT_THROW(w.set_target_block("red_block"), Error);
  EXPECT_THROW(w.place_block("red_block", 1, 1), Error);
}
