#pragma once
// The Backend interface (DESIGN §4): what the teaching session and the controller need from a robot.
// Implemented by the sim backend (in-process ODE world) and the ros backend (real PR2); a fake for
// tests lives in tests/.
//
// Lifecycle contract: a backend is constructed ready to be read; state() may be called from any thread
// and returns a copy; commands take effect from the next control tick; every command may be issued at
// any time, and hold_arm() / command_base(zero) must always succeed in bringing the robot to rest.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lfd/robot_model.hpp"
#include "lfd/task_space.hpp"

namespace lfd {

struct RobotSnapshot {
  double time = 0;                       // s, backend clock
  std::vector<std::string> joint_names;  // RobotModel::joint_names() order
  Eigen::VectorXd q, qd;                 // (kNq)
  Eigen::VectorXd effort;                // (kNq) measured or applied
  double torso = 0;                      // m
  Scene objects;                         // objects currently seen, base frame
  Eigen::Vector3d base_pose{0, 0, 0};    // x, y, yaw of the base in the world (odometry)
  bool arm_relaxed[2] = {false, false};
  bool healthy = true;                   // false when the robot stopped answering (stale state)
  std::string status;                    // human-readable reason when not healthy
};

struct BaseTwist {
  double vx = 0, vy = 0, wz = 0;  // m/s, m/s, rad/s in the base frame
};

class Backend {
 public:
  virtual ~Backend() = default;
  [[nodiscard]] virtual RobotSnapshot state() const = 0;
  /// Joint torques (kNq) for the next tick; ignored for a relaxed arm.
  virtual void command_torques(const Eigen::VectorXd& tau) = 0;
  /// Joint position/velocity targets (kNq each) for position-controlled robots.
  virtual void command_joint_targets(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) = 0;
  /// Relax an arm (gravity compensated, movable by hand) or hold it where it is.
  virtual void relax_arm(Hand h) = 0;
  virtual void hold_arm(Hand h) = 0;
  /// Base twist; the backend zeroes it when no new command arrives within `deadman` seconds.
  virtual void command_base(const BaseTwist& twist, double deadman) = 0;
  /// Say a text to the people near the robot.
  virtual void say(const std::string& text) = 0;
  /// True when the backend commands torques (sim); false when it takes joint targets (ROS).
  [[nodiscard]] virtual bool torque_controlled() const = 0;
};

}  // namespace lfd
