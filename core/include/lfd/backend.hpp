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
  /// Relax an arm (gravity compensated, movable by hand): "" when it is relaxed from the next tick on,
  /// else why it cannot be (the robot is not connected, ...), and the arm is left as it was. A real
  /// robot may still fail to switch its controllers afterwards: that comes as a fault (take_faults).
  [[nodiscard]] virtual std::string relax_arm(Hand h) = 0;
  /// Hold an arm where it is (always possible: see the lifecycle contract).
  virtual void hold_arm(Hand h) = 0;
  /// Base twist; the backend zeroes it when no new command arrives within `deadman` seconds.
  virtual void command_base(const BaseTwist& twist, double deadman) = 0;
  /// Say a text to the people near the robot.
  virtual void say(const std::string& text) = 0;
  /// True when the backend commands torques (sim); false when it takes joint targets (ROS).
  [[nodiscard]] virtual bool torque_controlled() const = 0;
  /// What went wrong with the robot (or right again) since the last call, in words to say to the
  /// people near it: a controller that would not switch, a robot that stopped answering, a camera
  /// without calibration. The control loop takes them every tick.
  [[nodiscard]] virtual std::vector<std::string> take_faults() { return {}; }
};

}  // namespace lfd
