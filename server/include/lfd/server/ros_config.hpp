#pragma once
// Names and rates of the ROS side (topics, controllers, services), from one JSON file with the PR2
// defaults (server/ros/pr2.json, PR2_FACTS.md §2). Read by the ros backend and by lfd-sim-ros.
#include <map>
#include <string>

namespace lfd::server {

struct RosConfig {
  std::string robot_description = "/robot_description";
  std::string joint_states = "/joint_states";
  std::string arm_controller[2] = {"r_arm_controller", "l_arm_controller"};
  std::string loose_controller[2] = {"r_arm_controller_loose", "l_arm_controller_loose"};
  std::string gripper_command[2] = {"/r_gripper_controller/command", "/l_gripper_controller/command"};
  std::string switch_controller = "/pr2_controller_manager/switch_controller";
  std::string list_controllers = "/pr2_controller_manager/list_controllers";
  std::string base_command = "/base_controller/command";
  double base_timeout = 0.2;      // s: the PR2 base controller zeroes its command after this
  double base_resend_rate = 20;   // Hz while the base moves (faster than 1 / base_timeout)
  std::string base_odometry = "/base_odometry/odom";  // nav_msgs/Odometry: the base's x, y, yaw in the state
  std::string marker_source = "ar_track_alvar";  // or "camera" (the project's ArUco detector) or "none"
  std::string marker_topic = "/ar_pose_marker";
  std::map<std::string, int> marker_ids = {{"green_block", 1}, {"blue_block", 5}};
  // markers.source "camera": the head camera's rectified image and its calibration (the Kinect as PR2
  // sites launch it, PR2_FACTS.md §2.8); the image's frame is looked up in tf relative to torso_lift_link.
  std::string camera_image = "/kinect_head/rgb/image_rect_color";
  std::string camera_info = "/kinect_head/rgb/camera_info";
  double camera_rate = 5;          // Hz: images detected at most this often (about 5 ms each)
  double table_height = 0.55;      // m: the table top along the base frame's z (the tags' plane follows)
  double block_size = 0.04;        // m: the blocks' edge
  std::map<std::string, double> tag_heights = {{"green_block", 0.06}, {"blue_block", 0.10}};  // m above each block's top
  std::string sound = "/robotsound";
  std::string voice = "voice_kal_diphone";
  double command_rate = 100;      // Hz of the streamed arm trajectories
  double command_horizon = 0.1;   // s: time_from_start of the streamed point
  double stale_after = 0.2;       // s: joint states older than this mean the robot is lost
  // lfd-sim-ros only (the simulated robot's scene, teacher and drawing)
  std::string sim_place_block = "/lfd_sim/place_block";
  std::string sim_teacher_prepare = "/lfd_sim/teacher/prepare";
  std::string sim_teacher_demonstrate = "/lfd_sim/teacher/demonstrate";
  std::string sim_drawing = "/lfd_sim/drawing";

  /// The arm controller's topic for trajectories, e.g. "/r_arm_controller/command".
  [[nodiscard]] std::string arm_command(int arm) const { return "/" + arm_controller[arm] + "/command"; }
};

/// Read a config file; keys left out keep their defaults. Throws lfd::Error naming the file and the
/// key that is wrong.
[[nodiscard]] RosConfig load_ros_config(const std::string& path = LFD_DEFAULT_ROS_CONFIG);

}  // namespace lfd::server
