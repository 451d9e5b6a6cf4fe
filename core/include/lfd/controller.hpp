#pragma once
// Operational-space controller, thesis eq. 3.16, for both arms and grippers at once:
//
//   qdd* = argmin  w ||qdd - qdd_reg||^2_M  +  sum_i p_i(t) ||J_i qdd + Jdot_i qd - a_i||^2
//   a_i  = ydd*_i + kp (y*_i - y_i) + kd (yd*_i - J_i qd)        (desired task acceleration)
//   qdd_reg = -joint_damping * qd                                 (joint-space regulariser)
//   tau  = M qdd* + h(q, qd) + D qd - c G(q)                      (model: KDL mass matrix, RNE bias, URDF damping)
//
// tau is the motor torque. The PR2's arms carry a passive spring counterbalance: the motors' effort
// limits (30 Nm at the shoulder lift) are below the arm's own gravity torque (about 46 Nm with the arm
// stretched out), so the plant (ODE world, model loop) applies c G(q) itself and the controller
// commands the rest; c = ControllerConfig::counterbalance (1 on a PR2).
//
// The regulariser weighted by M is eq. 3.16's ||u - h||^2 with H = w M^-1 on torques. The precision
// p_i(t) is the metric C_i = p_i I. Joint limits are enforced here whatever the targets ask: per-joint
// acceleration bounds keep velocity within the URDF limit and let every joint brake before its
// position limit (minus a margin), and the motor torques M qdd + h stay within the effort limits; the
// problem with these bounds is solved exactly by an active-set method, so the accelerations the
// torques produce are the ones that respect the bounds.
#include <vector>

#include <Eigen/Cholesky>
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
  double max_accel = 60.0;      // rad/s^2 (m/s^2 for the grippers), a bound on every joint's acceleration
  double counterbalance = 1.0;  // fraction of the arms' gravity torque carried by the mechanism
};

/// Targets for every task space of the pool at one time.
struct ControlTargets {
  Eigen::VectorXd y, yd, ydd;   // (pool.total_dim())
  Eigen::VectorXd precision;    // (pool.size()); 0 switches a task space off
};

struct ControlOutput {
  Eigen::VectorXd qdd;          // (kNq) accelerations the torques produce (within the limit bounds)
  Eigen::VectorXd tau;          // (kNq) motor torques, within the effort limits
  int limited = 0;              // number of joints whose bound or effort limit was active
};

class Controller {
 public:
  Controller(const RobotModel& model, const TaskSpacePool& pool, ControllerConfig cfg = {});
  /// One tick. q, qd (kNq); scene: current object poses (missing objects switch their task spaces off).
  const ControlOutput& step(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Scene& scene,
                            const ControlTargets& targets);
  [[nodiscard]] const ControllerConfig& config() const { return cfg_; }
  /// Torso lift of the robot being controlled (m); 0 by default.
  void set_torso(double z) { data_.set_torso(z); }
  [[nodiscard]] const PoolValues& values() const { return now_; }
  /// Acceleration bounds [lo, hi] per joint from the velocity and position limits (exposed for tests).
  void acceleration_bounds(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::VectorXd& lo, Eigen::VectorXd& hi) const;

  using VecN = Eigen::Matrix<double, RobotModel::kNq, 1>;
  using MatN = Eigen::Matrix<double, RobotModel::kNq, RobotModel::kNq>;

 private:
  // The bounded problem's constraint k (see controller.cpp): its right-hand side, and its row g_k.
  [[nodiscard]] double bound(int k) const;
  void constraint_row(int k, Eigen::Ref<VecN> g) const;
  void solve_bounded();
  void active_set_qp(const MatN& Q, const Eigen::LLT<MatN>& chol, const VecN& c, const std::vector<char>& use, VecN& x);
  const RobotModel& model_;
  const TaskSpacePool& pool_;
  ControllerConfig cfg_;
  ModelData data_;
  PoolValues now_, ahead_;
  Eigen::MatrixXd M_, A_, Jw_;
  Eigen::VectorXd h_, g_, b_, a_, lo_, hi_, damping_;
  ControlOutput out_;
  std::vector<int> active_;
};

}  // namespace lfd
