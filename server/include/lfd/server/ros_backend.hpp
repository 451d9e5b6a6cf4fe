#pragma once
// The ros backend: lfd::Backend over a PR2's ROS1 interfaces (PR2_FACTS.md §2), names from RosConfig.
//   state:   /joint_states by joint name (never by index); markers from /ar_pose_marker
//            (ar_track_alvar_msgs/AlvarMarkers, in the model's base frame or torso_lift_link).
//   arms:    the session's joint targets streamed to <arm>_controller/command as a one-point
//            trajectory_msgs/JointTrajectory (stamp 0 = start now, time_from_start = command_horizon,
//            positions extrapolated by the horizon) at command_rate; an empty trajectory holds an arm.
//            Gripper targets go to <r|l>_gripper_controller/command (Pr2GripperCommand) at 10 Hz.
//   relax:   mannequin mode, as PR2 labs do it: pr2_controller_manager/switch_controller from the arm
//            controller to its low-gain *_loose controller (STRICT), and back to hold; a failed switch
//            is reported and the arm stays held.
//   base:    geometry_msgs/Twist on /base_controller/command, re-sent at base_resend_rate while the
//            dead-man time runs, zero on stop, on the dead-man timeout, on a lost robot and on shutdown.
//            Its pose in the state (x, y, yaw) is the base controller's odometry (nav_msgs/Odometry on
//            /base_odometry/odom).
//   say:     sound_play/SoundRequest (SAY, PLAY_ONCE, volume 1) on /robotsound.
// Faults: no master at start: state() is unhealthy with the reason and the backend retries every
// second (the server goes on serving); joint states older than stale_after: unhealthy (the session
// stops), arms held, base zeroed, and healthy again when they come back.
#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/backend.hpp"
#include "lfd/server/ros_config.hpp"

namespace lfd::server {

class RosBackend final : public Backend {
 public:
  /// Initialises ROS for this process (once; node name `node`) and connects in the background.
  /// Never blocks on the master.
  RosBackend(const RobotModel& model, RosConfig cfg, const std::string& node = "lfd_server");
  ~RosBackend() override;
  RosBackend(const RosBackend&) = delete;
  RosBackend& operator=(const RosBackend&) = delete;

  // Backend
  [[nodiscard]] RobotSnapshot state() const override;
  void command_torques(const Eigen::VectorXd& tau) override;  // throws: the PR2's arms take positions
  void command_joint_targets(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) override;
  [[nodiscard]] std::string relax_arm(Hand h) override;
  void hold_arm(Hand h) override;
  void command_base(const BaseTwist& twist, double deadman) override;
  void say(const std::string& text) override;
  [[nodiscard]] bool torque_controlled() const override { return false; }

  /// The robot's URDF from the parameter server, waiting up to `timeout` s for the master; nullopt
  /// when there is no master or no parameter.
  static std::optional<std::string> robot_description(const RosConfig& cfg, double timeout, const std::string& node = "lfd_server");

  [[nodiscard]] bool connected() const { return connected_; }
  /// What went wrong or came right since the last call (a failed controller switch, a lost robot, the
  /// robot back), to be said and shown.
  [[nodiscard]] std::vector<std::string> take_faults() override;
  /// Messages published so far on each commanded topic (for the dashboard and tests).
  [[nodiscard]] nlohmann::json counters() const;

  // The simulated robot (lfd-sim-ros) offers services beyond a PR2's: its scene, its teacher, and
  // what its pencil drew. Each returns an error text, or nullopt on success. Blocking: call them off
  // the control loop.
  std::optional<std::string> sim_place_block(const std::string& name, int column, int row);
  std::optional<std::string> sim_trigger(const std::string& service, double timeout, std::string* message = nullptr);
  /// The latest drawing report of lfd-sim-ros (its JSON; each stroke has its ROS start time), if any.
  [[nodiscard]] std::optional<nlohmann::json> sim_drawing() const;
  /// ROS wall time (s) when a marker of this object last came; 0 if never.
  [[nodiscard]] double marker_time(const std::string& name) const;
  /// ROS wall time now (s), the clock of the drawing report's stroke times.
  [[nodiscard]] static double ros_now();

 private:
  struct Node;
  struct CameraInput;  // an image and the tf buffer to place its frame
  void connect_loop();
  void camera_image(const CameraInput& in);  // markers.source "camera": detect the tags
  void command_loop();
  void switch_loop();
  void fault(const std::string& text);
  void fault_once(const std::string& key, const std::string& text);  // said the first time only (key kept in counters)
  double clock() const;

  const RobotModel& model_;
  RosConfig cfg_;
  std::unique_ptr<Node> node_;
  std::atomic<bool> running_{true}, connected_{false};
  mutable std::mutex mu_;
  std::condition_variable cv_;
  // state
  RobotSnapshot snapshot_;
  double last_joint_state_ = -1;  // clock() of the last /joint_states message
  bool lost_reported_ = false;
  std::string status_ = "connecting to the ROS master";
  std::map<std::string, std::pair<double, Eigen::Isometry3d>> markers_;  // name -> (clock, pose in base)
  std::map<std::string, double> marker_wall_;                            // name -> ROS wall time
  std::optional<nlohmann::json> drawing_;
  std::array<double, 4> camera_k_{};  // fx, fy, cx, cy from camera_info
  double last_detection_ = -1e9;     // clock() of the last detected image
  // arms: streaming joint targets, held, or relaxed (loose controller running)
  enum class Arm { held, streaming, relaxed };
  Arm arm_[2] = {Arm::held, Arm::held};
  bool hold_now_[2] = {true, true};  // an empty trajectory is due
  Eigen::VectorXd target_q_, target_qd_;
  double target_time_ = -1;
  std::deque<std::pair<int, bool>> switches_;  // (arm, relax) requests for the switch thread
  // base
  BaseTwist twist_;
  double twist_until_ = -1, next_twist_ = 0;
  bool base_moving_ = false;
  std::vector<std::string> faults_;
  nlohmann::json counters_ = nlohmann::json::object();
  std::thread connector_, commander_, switcher_;
};

}  // namespace lfd::server
