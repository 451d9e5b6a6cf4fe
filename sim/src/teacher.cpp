#include "lfd/sim/teacher.hpp"

#include <algorithm>
#include <cmath>

#include "lfd/synthetic.hpp"

namespace lfd::sim {

TeacherOptions precise_teacher() { return TeacherOptions{}; }

TeacherOptions human_teacher(double x) {
  TeacherOptions o;
  x = std::max(0.0, x);
  o.timing_jitter = std::min(0.6, 0.3 * x);
  o.path_jitter = 0.01 * x;
  o.aim_sd = 0.004 * x;
  o.start_sd = 0.015 * x;
  o.via_sd = 0.02 * x;
  o.tilt_sd = 0.017 * x;  // 1 degree (3 degrees: the spoken condition 1.5-2 cm at N = 3-4, README)
  o.pause_max = 0.4 * x;
  return o;
}

Eigen::Vector3d teacher_start_tip(const World& w) {
  // Beside the paper on the robot's right, 12 cm above the table.
  return w.paper().pose * Eigen::Vector3d(0.15, 0.40, 0.0) + Eigen::Vector3d(0, 0, 0.12);
}

namespace {
Eigen::Vector3d gauss3(std::mt19937& rng, double sd) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double a = n(rng), b = n(rng), c = n(rng);  // in this order on every platform
  return Eigen::Vector3d(a, b, c) * sd;
}
}  // namespace

Eigen::Vector3d teacher_start_tip(const World& w, std::mt19937& rng, const TeacherOptions& opt) {
  return teacher_start_tip(w) + gauss3(rng, opt.start_sd);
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

// The pencil upright, tilted by the small rotation (a, b) about the base's horizontal axes and turned
// by c about the pencil.
Eigen::Quaterniond tilted(double a, double b, double c = 0.0) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(c, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix() *
                            pencil_down();
  return Eigen::Quaterniond(R);
}
}  // namespace

SimulatedTeacher::SimulatedTeacher(const World& w, const Eigen::Vector3d& target, std::mt19937& rng,
                                   const TeacherOptions& opt)
    : opt_(opt), pencil_length_(w.options().pencil_length) {
  // Every random number is drawn in a fixed order, so one seed gives one demonstration.
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  auto jitter = [&]() -> Eigen::Vector3d {
    const double a = u(rng), b = u(rng), c = u(rng);
    return Eigen::Vector3d(a, b, c) * opt.path_jitter;
  };
  auto tilt = [&]() {
    const double a = n(rng) * opt.tilt_sd, b = n(rng) * opt.tilt_sd;
    return tilted(a, b);
  };
  const Eigen::Vector3d start = w.pencil_tip();
  const Eigen::Vector3d home = teacher_start_tip(w, rng, opt);
  // Where the pencil lands: the aimed point missed in the paper plane.
  const Eigen::Vector3d miss = gauss3(rng, opt.aim_sd);
  const Eigen::Vector3d aim = target + w.paper().pose.linear() * Eigen::Vector3d(miss.x(), miss.y(), 0.0);
  const Eigen::Vector3d above = aim + Eigen::Vector3d(0, 0, opt.approach_height);
  const Eigen::Vector3d press = aim - Eigen::Vector3d(0, 0, opt.press_depth);
  const Eigen::Quaterniond up = tilted(0, 0);
  const Eigen::Quaterniond down_tilt = tilt();
  const double pause = opt.pause_max > 0 ? std::uniform_real_distribution<double>(0.0, opt.pause_max)(rng) : 0.0;
  // (point, orientation, seconds to get there from the previous point)
  struct Way {
    Eigen::Vector3d p;
    Eigen::Quaterniond q;
    double dt;
  };
  std::vector<Way> ways;
  ways.push_back({start, up, 0.0});
  if (opt.via_sd > 0) {
    const Eigen::Vector3d via = 0.5 * (start + above) + Eigen::Vector3d(0, 0, 0.03) + gauss3(rng, opt.via_sd);
    ways.push_back({via, tilt(), 0.9});
    ways.push_back({above + jitter(), down_tilt, 0.9});
  } else {
    ways.push_back({above + jitter(), up, 1.8});
  }
  if (pause > 0) ways.push_back({ways.back().p, ways.back().q, pause});
  ways.push_back({press, down_tilt, 1.0});
  ways.push_back({press, down_tilt, opt.hold});
  ways.push_back({above + jitter(), opt.via_sd > 0 ? tilt() : up, 0.8});
  if (opt.via_sd > 0) {
    const Eigen::Vector3d via = 0.5 * (home + above) + Eigen::Vector3d(0, 0, 0.03) + gauss3(rng, opt.via_sd);
    ways.push_back({via, tilt(), 0.9});
    ways.push_back({home, up, 0.9});
  } else {
    ways.push_back({home, up, 1.8});
  }
  times_ = {0.0};
  for (size_t i = 0; i < ways.size(); ++i) {
    way_.push_back(ways[i].p);
    rot_.push_back(ways[i].q);
    if (i > 0) times_.push_back(times_.back() + ways[i].dt * (1.0 + opt.timing_jitter * u(rng)));
  }
  // Let the arm settle at the start before "stop demonstration".
  way_.push_back(home);
  rot_.push_back(up);
  times_.push_back(times_.back() + 0.5);
}

SimulatedTeacher SimulatedTeacher::move_tip(const World& w, const Eigen::Vector3d& to, double seconds,
                                            const TeacherOptions& opt) {
  SimulatedTeacher t(opt, w.options().pencil_length);
  const Eigen::Quaterniond up = tilted(0, 0);
  t.way_ = {w.pencil_tip(), to, to};
  t.rot_ = {up, up, up};
  t.times_ = {0.0, seconds, seconds + 1e9};  // then hold until released
  return t;
}

SimulatedTeacher SimulatedTeacher::random_motion(const World& w, std::mt19937& rng, int waypoints, const TeacherOptions& opt) {
  SimulatedTeacher t(opt, w.options().pencil_length);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Quaterniond up = tilted(0, 0);
  // The right shoulder (r_shoulder_pan_joint in core/urdf/pr2.urdf: torso_lift_joint at (-0.05, 0,
  // 0.739675) + torso, the shoulder 0.188 m to the right of it) and the table top.
  const Eigen::Vector3d shoulder(-0.05, -0.188, 0.739675 + w.options().torso);
  const double table_z = w.paper().pose.translation().z();
  const Eigen::Vector3d paper_far = w.paper().pose * Eigen::Vector3d(-0.05, -0.05, 0.0);
  const Eigen::Vector3d paper_near = w.paper().pose * Eigen::Vector3d(0.35, 0.45, 0.0);
  const Eigen::Vector3d table_lo = paper_far.cwiseMin(paper_near), table_hi = paper_far.cwiseMax(paper_near);
  t.way_ = {w.pencil_tip()};
  t.rot_ = {up};
  t.times_ = {0.0};
  for (int k = 0; k < waypoints; ++k) {
    Eigen::Vector3d p;
    for (;;) {  // a point the hand reaches, in front of the robot, not in the table
      p = shoulder + Eigen::Vector3d(0.15 + 0.75 * u(rng), -0.75 + 1.05 * u(rng), -0.45 + 0.95 * u(rng));
      const double r = (p - shoulder).norm();
      const bool over_table = p.x() > table_lo.x() && p.x() < table_hi.x() && p.y() > table_lo.y() && p.y() < table_hi.y();
      if (r > 0.35 && r < 0.85 && p.z() > table_z - 0.25 && !(over_table && p.z() < table_z + 0.03)) break;
    }
    const double a = 0.6 * (2 * u(rng) - 1), b = 0.6 * (2 * u(rng) - 1), c = 0.6 * (2 * u(rng) - 1);
    const double dt = 1.6 * (0.8 + 0.4 * u(rng));
    t.way_.push_back(p);
    t.rot_.push_back(tilted(a, b, c));
    t.times_.push_back(t.times_.back() + dt);
  }
  t.way_.push_back(t.way_.back());
  t.rot_.push_back(t.rot_.back());
  t.times_.push_back(t.times_.back() + 0.3);
  return t;
}

int SimulatedTeacher::segment(double t, double& s) const {
  for (size_t i = 0; i + 1 < times_.size(); ++i)
    if (t < times_[i + 1]) {
      s = min_jerk((t - times_[i]) / (times_[i + 1] - times_[i]));
      return static_cast<int>(i);
    }
  s = 1.0;
  return static_cast<int>(times_.size()) - 2;
}

Eigen::Vector3d SimulatedTeacher::tip_at(double t) const {
  if (t <= 0) return way_.front();
  double s = 0;
  const int i = segment(t, s);
  return way_[i] + s * (way_[i + 1] - way_[i]);
}

Eigen::Quaterniond SimulatedTeacher::orientation_at(double t) const {
  if (t <= 0) return rot_.front();
  double s = 0;
  const int i = segment(t, s);
  return rot_[i].slerp(s, rot_[i + 1]);
}

void SimulatedTeacher::apply(World& w, double t) const {
  const Eigen::Isometry3d T = w.tool_pose(Hand::right);
  Eigen::Vector3d v, om;
  w.tool_velocity(Hand::right, v, om);
  const double dt = 1e-3;
  // The tool frame sits pencil_length behind the tip along the pencil (the tool's x axis).
  auto tool_at = [&](double s) {
    return Eigen::Vector3d(tip_at(s) - orientation_at(s).toRotationMatrix().col(0) * pencil_length_);
  };
  const Eigen::Matrix3d R_des = orientation_at(t).toRotationMatrix();
  const Eigen::Vector3d tool_des = tool_at(t);
  const Eigen::Vector3d vel_des = (tool_at(t + dt) - tool_at(t - dt)) / (2 * dt);
  Eigen::Vector3d f = opt_.stiffness * (tool_des - T.translation()) + opt_.damping * (vel_des - v);
  if (f.norm() > opt_.max_force) f *= opt_.max_force / f.norm();
  const Eigen::AngleAxisd err(R_des * T.linear().transpose());
  Eigen::Vector3d tq = opt_.rot_stiffness * err.angle() * err.axis() - opt_.rot_damping * om;
  if (tq.norm() > opt_.max_torque) tq *= opt_.max_torque / tq.norm();
  w.set_hand_wrench(Hand::right, f, tq);
}

}  // namespace lfd::sim
