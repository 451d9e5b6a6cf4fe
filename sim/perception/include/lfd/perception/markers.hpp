#pragma once
// Marker perception, OpenCV only (no simulator, no ROS): the blocks' tag boards detected in a camera
// image with OpenCV ArUco (4.6 API) and their poses in the base frame. The embedded simulator's head
// camera (lfd::sim::render_head_camera) and the ROS backend's camera source (a real PR2's head camera,
// or lfd-sim-ros's) both use it. Thesis §5.1.2 used ALVAR tags.
//
// Tag boards: at the PR2 head's ~1.2 m from the table a 4 cm tag is ~17 px wide, far below the ~50 px
// that ArUco needs for millimetre poses, so each block carries a 10 cm tag board 6 cm above its top
// (visual only: the board is not in the physics, the arm draws below it). The boards stand at different
// heights; the blue one is highest.
#include <map>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>

namespace lfd::perception {

/// The camera (pinhole intrinsics, and for the simulator's rendering its head angles and noise) and
/// the tag boards it looks for.
struct CameraOptions {
  int width = 640, height = 480;
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;  // Kinect-like
  double head_pan = -0.2, head_tilt = 1.15;  // rad, looking at the paper (the simulator's head)
  double tag_size = 0.10;                    // m, black border included
  // m above each block's top face: different heights, so that a board nearer the camera never hides
  // the blue block's (the higher board is in front); the green tag can still be hidden next to it.
  std::map<std::string, double> tag_heights{{"green_block", 0.06}, {"blue_block", 0.10}};
  std::map<std::string, int> tag_ids{{"green_block", 1}, {"blue_block", 5}};  // Table 5.2: artag_1, artag_5
  // A tag no block above carries is reported as "marker_<id>" (lfd::marker_key: a new object the
  // teacher can name), its board taken to stand this high (m above its block's top; the simulator's
  // third block has its board there).
  bool report_unnamed = true;
  double unnamed_tag_height = 0.08;
  double noise_std = 2.0;                    // grey levels of sensor noise (the simulator's, seeded)
};

/// The tags' dictionary (4x4 bits, 50 ids).
[[nodiscard]] cv::Ptr<cv::aruco::Dictionary> marker_dictionary();

/// Detect the tags in an image (grey or BGR) seen from `camera` (its optical frame in the base frame:
/// z forward, x right, y down) and return the blocks' poses in the base frame (missing blocks are
/// simply absent): the block's centre, z along the table normal `up`, yaw from the tag; the table top
/// lies at `table_height` along `up`.
[[nodiscard]] std::map<std::string, Eigen::Isometry3d> detect_blocks(const cv::Mat& image, const Eigen::Isometry3d& camera,
                                                                     const CameraOptions& opt, double block_size,
                                                                     const Eigen::Vector3d& up, double table_height);

}  // namespace lfd::perception
