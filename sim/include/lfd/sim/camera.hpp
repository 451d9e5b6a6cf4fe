#pragma once
// The PR2 head camera of the embedded simulator: a 640x480 image with Kinect-like intrinsics rendered
// from the head's RGB optical frame (the table, the graph paper and each block's tag board), and the
// blocks perceived in it by the marker detector (lfd/perception/markers.hpp, OpenCV only, which the
// ROS backend's camera source uses too).
#include <map>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "lfd/perception/markers.hpp"
#include "lfd/sim/world.hpp"

namespace lfd::sim {

using perception::CameraOptions;
using perception::detect_blocks;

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

/// Render and detect in one go (about 17 ms on this project's machine).
[[nodiscard]] Scene perceive_blocks(const CameraView& v, const CameraOptions& opt, unsigned seed = 0);
[[nodiscard]] Scene perceive_blocks(const World& w, const CameraOptions& opt, unsigned seed = 0);

}  // namespace lfd::sim
