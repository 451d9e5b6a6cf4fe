#pragma once
// The simulated teacher: a person moving the relaxed right arm by its hand, as in kinesthetic
// teaching. The "hand" is a bounded impedance (spring-damper) on the tool frame pulling it along a
// human-like path of the pencil tip: from the start pose at the robot's right, above the target, down
// until the pencil marks the paper (a small press below the surface), a short hold, up, and back.
// Timing varies by about +-20 % and the waypoints by a few millimetres, from the seed.
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lfd/sim/world.hpp"

namespace lfd::sim {

struct TeacherOptions {
  double stiffness = 900.0;      // N/m
  double damping = 60.0;         // N s/m
  double max_force = 40.0;       // N
  double rot_stiffness = 12.0;   // Nm/rad, keeps the pencil upright
  double rot_damping = 1.2;      // Nm s/rad
  double max_torque = 6.0;       // Nm
  double timing_jitter = 0.2;    // relative, uniform +-
  double path_jitter = 0.003;    // m, uniform +- on the approach and retreat waypoints
  double approach_height = 0.08; // m above the paper
  double press_depth = 0.003;    // m below the paper surface for the tip target
  double hold = 0.4;             // s pressing at the bottom
};

/// The start pose of the pencil tip, at the robot's right above the table (base frame).
[[nodiscard]] Eigen::Vector3d teacher_start_tip(const World& w);
/// The arm posture (kNq) with the pencil upright and its tip at `tip`.
[[nodiscard]] Eigen::VectorXd posture_for_tip(const World& w, const Eigen::Vector3d& tip);

class SimulatedTeacher {
 public:
  /// target: the point to draw (base frame, on the paper).
  SimulatedTeacher(const World& w, const Eigen::Vector3d& target, std::mt19937& rng, const TeacherOptions& opt = {});
  /// A correction: move the pencil tip from where it is to `to` (pressing `press_depth` below it when it
  /// is on the paper) within `seconds`, then hold there.
  static SimulatedTeacher move_tip(const World& w, const Eigen::Vector3d& to, double seconds, const TeacherOptions& opt = {});
  [[nodiscard]] double duration() const { return times_.back(); }
  /// Desired tip position at time t (s since the teacher began).
  [[nodiscard]] Eigen::Vector3d tip_at(double t) const;
  /// Push the hand toward the path at time t (call before every world step while the arm is relaxed).
  void apply(World& w, double t) const;

 private:
  SimulatedTeacher(const TeacherOptions& opt, double pencil_length) : opt_(opt), pencil_length_(pencil_length) {}
  TeacherOptions opt_;
  double pencil_length_;
  std::vector<Eigen::Vector3d> way_;
  std::vector<double> times_;  // arrival time at each waypoint
};

}  // namespace lfd::sim
