#include "lfd/sim/teacher.hpp"

#include <algorithm>
#include <cmath>

#include "lfd/synthetic.hpp"

namespace lfd::sim {

Eigen::Vector3d teacher_start_tip(const World& w) {
  // Beside the paper on the robot's right, 12 cm above the table.
  return w.paper().pose * Eigen::Vector3d(0.15, 0.40, 0.0) + Eigen::Vector3d(0, 0, 0.12);
}

Eigen::VectorXd posture_for_tip(const World& w, const Eigen::Vector3d& tip) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pencil_down();
  T.translation() = tip + Eigen::Vector3d(0, 0, w.options().pencil_length);
  Eigen::VectorXd seed = synthetic_start_posture();
  seed.segment<7>(0) << -0.6, 0.4, -0.8, -1.3, 0.3, -0.9, 0.2;
  return arm_ik(w.model(), w.options().torso, Hand::right, T, seed);
}

namespace {
double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}
}  // namespace

SimulatedTeacher::SimulatedTeacher(const World& w, const Eigen::Vector3d& target, std::mt19937& rng,
                                   const TeacherOptions& opt)
    : opt_(opt), pencil_length_(w.options().pencil_length) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto jitter = [&]() -> Eigen::Vector3d { return Eigen::Vector3d(u(rng), u(rng), u(rng)) * opt.path_jitter; };
  const Eigen::Vector3d start = teacher_start_tip(w);
  const Eigen::Vector3d above = target + Eigen::Vector3d(0, 0, opt.approach_height);
  const Eigen::Vector3d press = target - Eigen::Vector3d(0, 0, opt.press_depth);
  way_ = {start, above + jitter(), press, press, above + jitter(), start};
  const double base[] = {1.8, 1.0, opt.hold, 0.8, 1.8};
  times_ = {0.0};
  for (double b : base) times_.push_back(times_.back() + b * (1.0 + opt.timing_jitter * u(rng)));
  times_.push_back(times_.back() + 0.5);  // let the arm settle at the start before "stop demonstration"
  way_.push_back(start);
}

SimulatedTeacher SimulatedTeacher::move_tip(const World& w, const Eigen::Vector3d& to, double seconds,
                                            const TeacherOptions& opt) {
  SimulatedTeacher t(opt, w.options().pencil_length);
  t.way_ = {w.pencil_tip(), to, to};
  t.times_ = {0.0, seconds, seconds + 1e9};  // then hold until released
  return t;
}

Eigen::Vector3d SimulatedTeacher::tip_at(double t) const {
  if (t <= 0) return way_.front();
  for (size_t i = 0; i + 1 < times_.size(); ++i)
    if (t < times_[i + 1]) return way_[i] + min_jerk((t - times_[i]) / (times_[i + 1] - times_[i])) * (way_[i + 1] - way_[i]);
  return way_.back();
}

void SimulatedTeacher::apply(World& w, double t) const {
  const Eigen::Isometry3d T = w.tool_pose(Hand::right);
  Eigen::Vector3d v, om;
  w.tool_velocity(Hand::right, v, om);
  const double dt = 1e-3;
  const Eigen::Vector3d tool_des = tip_at(t) + Eigen::Vector3d(0, 0, pencil_length_);
  const Eigen::Vector3d vel_des = (tip_at(t + dt) - tip_at(t - dt)) / (2 * dt);
  Eigen::Vector3d f = opt_.stiffness * (tool_des - T.translation()) + opt_.damping * (vel_des - v);
  if (f.norm() > opt_.max_force) f *= opt_.max_force / f.norm();
  const Eigen::AngleAxisd err(pencil_down() * T.linear().transpose());
  Eigen::Vector3d tq = opt_.rot_stiffness * err.angle() * err.axis() - opt_.rot_damping * om;
  if (tq.norm() > opt_.max_torque) tq *= opt_.max_torque / tq.norm();
  w.set_hand_wrench(Hand::right, f, tq);
}

}  // namespace lfd::sim
