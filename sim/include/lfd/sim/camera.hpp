#pragma once
// The PR2 head camera and marker perception (thesis §5.1.2 used ALVAR tags; here OpenCV ArUco, 4.6 API):
// a 640x480 image with Kinect-like intrinsics is rendered from the head's RGB optical frame (the
// table, the graph paper and each block's tag board), markers are detected with sub-pixel corners and
// their corners cast onto the known plane of the tag boards, and the block poses follow in the base frame.
//
// Tag boards: at the PR2 head's ~1.2 m from the table a 4 cm tag is ~17 px wide, far below the ~50 px
// that ArUco needs for millimetre poses, so each block carries a 10 cm tag board 6 cm above its top
// (visual only: the board is not in the physics, the arm draws below it). The boards stand at different
// heights; the blue one is highest.
#include <map>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "lfd/sim/world.hpp"

namespace lfd::sim {

struct CameraOptions {
  int width = 640, height = 480;
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
  double head_pan = -0.2, head_tilt = 1.15;  // rad, looking at the paper
  double tag_size = 0.10;                    // m, black border included
  // m above each block's top face: different heights, so that a board nearer the camera never hides
  // the blue block's (the higher board is in front); the green tag can still be hidden next to it.
  std::map<std::string, double> tag_heights{{"green_block", 0.06}, {"blue_block", 0.10}};
  std::map<std::string, int> tag_ids{{"green_block", 1}, {"blue_block", 5}};  // Table 5.2: artag_1, artag_5
  double noise_std = 2.0;                    // grey levels of sensor noise (seeded)
};

/// Camera pose (optical frame: z forward, x right, y down) in the base frame for the head angles.
[[nodiscard]] Eigen::Isometry3d camera_pose(const RobotModel& model, double torso, const CameraOptions& opt);

/// What the head camera sees of a world at one instant, cheap to copy: rendering and detection can
/// then run on another thread while the world steps on.
struct CameraView {
  const RobotModel* model = nullptr;
  double torso = 0, block_size = 0.04;
  Paper paper;
  Scene objects;
};
[[nodiscard]] CameraView camera_view(const World& w);

/// Render the head camera image (BGR) of the world's scene.
[[nodiscard]] cv::Mat render_head_camera(const CameraView& v, const CameraOptions& opt, unsigned seed = 0);
[[nodiscard]] cv::Mat render_head_camera(const World& w, const CameraOptions& opt, unsigned seed = 0);

/// Detect the tags in an image and return the blocks' poses in the base frame (missing blocks are
/// simply absent): the block's centre, z along the table normal `up`, yaw from the tag; the table top
/// lies at `table_height` along `up`.
[[nodiscard]] Scene detect_blocks(const cv::Mat& image, const Eigen::Isometry3d& camera, const CameraOptions& opt,
                                  double block_size, const Eigen::Vector3d& up, double table_height);

/// Render and detect in one go (about 17 ms on this project's machine).
[[nodiscard]] Scene perceive_blocks(const CameraView& v, const CameraOptions& opt, unsigned seed = 0);
[[nodiscard]] Scene perceive_blocks(const World& w, const CameraOptions& opt, unsigned seed = 0);

}  // namespace lfd::sim
