#pragma once
// Operational-space controller, thesis eq. 3.16, for both arms and grippers at once:
//
//   qdd* = argmin  w ||qdd - qdd_reg||^2_M  +  sum_i p_i(t) ||J_i qdd + Jdot_i qd - a_i||^2
//   a_i  = ydd*_i + kp (y*_i - y_i) + kd (yd*_i - J_i qd)        (desired task acceleration)
//   qdd_reg = -joint_damping * qd                                 (joint-space regulariser)
//   tau  = M qdd* + h(q, qd) + D qd                               (model: KDL mass matrix, RNE bias, URDF damping)
//
// The regulariser weighted by M is eq. 3.16's ||u - h||^2 with H = w M^-1 on torques. The precision
// p_i(t) is the metric C_i = p_i I. Joint limits are enforced here whatever the targets ask: per-joint
// acceleration bounds keep velocity within the URDF limit and let every joint brake before its
// position limit (minus a margin); the bounded problem is solved by fixing clamped joints and solving
// again for the rest; torques are finally clamped to the effort limits.
#include <Eigen/Core>

#include "lfd/robot_model.hpp"
#include "lfd/task_space.hpp"

namespace lfd {

struct ControllerConfig {
  double kp = 200.0;            // 1/s^2, task-space stiffness
  double kd = 28.0;             // 1/s, task-space damping
  double regulariser = 1.0;     // w
  double joint_damping = 10.0;  // 1/s, drives qdd_reg
  double dt = 0.001;            // s, control period used by the limit bounds
  double limit_margin = 0.01;   // rad or m inside the position limits
  double brake_accel = 10.0;    // rad/s^2 assumed available to stop before a position limit
};

/// Targets for every task space of the pool at one time.
struct ControlTargets {
  Eigen::VectorXd y, yd, ydd;   // (pool.total_dim())
  Eigen::VectorXd precision;    // (pool.size()); 0 switches a task space off
};

struct ControlOutput {
  Eigen::VectorXd qdd;          // (kNq) commanded accelerations after the limit bounds
  Eigen::VectorXd tau;          // (kNq) torques after the effort clamp
  int limited = 0;              // number of joints whose bound or effort limit was active
};

class Controller {
 public:
  Controller(const RobotModel& model, const TaskSpacePool& pool, ControllerConfig cfg = {});
  /// One tick. q, qd (kNq); scene: current object poses (missing objects switch their task spaces off).
  const ControlOutput& step(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Scene& scene,
                            const ControlTargets& targets);
  [[nodiscard]] const ControllerConfig& config() const { return cfg_; }
  [[nodiscard]] const PoolValues& values() const { return now_; }
  /// Acceleration bounds [lo, hi] per joint from the velocity and position limits (exposed for tests).
  void acceleration_bounds(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::VectorXd& lo, Eigen::VectorXd& hi) const;

 private:
  const RobotModel& model_;
  const TaskSpacePool& pool_;
  ControllerConfig cfg_;
  ModelData data_;
  PoolValues now_, ahead_;
  Eigen::MatrixXd M_, A_, Jw_;
  Eigen::VectorXd h_, b_, a_, lo_, hi_, damping_;
  ControlOutput out_;
};

}  // namespace lfd
