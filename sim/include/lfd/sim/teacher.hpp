#pragma once
// The simulated teacher: a person moving the relaxed right arm by its hand, as in kinesthetic
// teaching. The "hand" is a bounded impedance (spring-damper) on the tool frame pulling it along a
// path of the pencil tip and a pencil orientation: from where the arm is, over a via point, above the
// target, down until the pencil marks the paper (a small press below the surface), a short hold, up,
// and back to the start pose.
//
// Two teachers share this code and differ only in their TeacherOptions:
//  - precise_teacher(): the first version's, more precise than any person: it presses exactly on the
//    target with the pencil exactly upright, only the approach waypoints vary (+-3 mm) and the timing
//    (+-20 %).
//  - human_teacher(x): variability where a person has it (see TeacherOptions), every spread scaled by x
//    (1 = the documented defaults).
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lfd/sim/world.hpp"

namespace lfd::sim {

struct TeacherOptions {
  // The hand: a bounded spring-damper on the tool frame.
  double stiffness = 900.0;      // N/m
  double damping = 60.0;         // N s/m
  double max_force = 40.0;       // N
  double rot_stiffness = 12.0;   // Nm/rad, holds the pencil at the intended orientation
  double rot_damping = 1.2;      // Nm s/rad
  double max_torque = 6.0;       // Nm
  // The path.
  double approach_height = 0.08; // m above the paper
  double press_depth = 0.003;    // m below the paper surface for the tip target
  double hold = 0.4;             // s pressing at the bottom
  // Variability per demonstration (drawn from the demonstration's seed).
  double timing_jitter = 0.2;    // relative, uniform +- on each segment's duration
  double path_jitter = 0.003;    // m, uniform +- per axis on the approach and retreat waypoints
  double aim_sd = 0.0;           // m, Gaussian per paper axis: where the pencil lands around the aimed point
  double start_sd = 0.0;         // m, Gaussian per axis: the start (and return) pose of the tip
  double via_sd = 0.0;           // m, Gaussian per axis: the via points between start and target (a person's
                                 //    path bends by centimetres); 0 = no via point
  double tilt_sd = 0.0;          // rad, Gaussian per horizontal axis: the pencil's tilt from upright, per waypoint
  double pause_max = 0.0;        // s, uniform [0, pause_max]: a pause above the target before going down
};

/// The first version's teacher (see the header comment).
[[nodiscard]] TeacherOptions precise_teacher();
/// A person's variability, every spread (aim, start, via, tilt, timing, pause) scaled by `variability`.
/// Defaults at 1 (why: README, "The simulated teacher"): aim 4 mm, start 1.5 cm, via points 2 cm,
/// tilt 1 degree, timing +-30 %, pauses up to 0.4 s.
[[nodiscard]] TeacherOptions human_teacher(double variability = 1.0);

/// The start pose of the pencil tip, at the robot's right above the table (base frame).
[[nodiscard]] Eigen::Vector3d teacher_start_tip(const World& w);
/// Where this teacher's hand starts a demonstration: teacher_start_tip plus the start spread.
[[nodiscard]] Eigen::Vector3d teacher_start_tip(const World& w, std::mt19937& rng, const TeacherOptions& opt);
/// The arm posture (kNq) with the pencil upright and its tip at `tip`.
[[nodiscard]] Eigen::VectorXd posture_for_tip(const World& w, const Eigen::Vector3d& tip);

class SimulatedTeacher {
 public:
  /// A demonstration: target is the point to draw (base frame, on the paper); the hand starts where
  /// the pencil is now.
  SimulatedTeacher(const World& w, const Eigen::Vector3d& target, std::mt19937& rng, const TeacherOptions& opt = human_teacher());
  /// A correction: move the pencil tip from where it is to `to` (upright) within `seconds`, then hold there.
  static SimulatedTeacher move_tip(const World& w, const Eigen::Vector3d& to, double seconds, const TeacherOptions& opt = {});
  /// One random motion of the arm and hand for the sigma_max calibration (thesis §6.1): from where the
  /// pencil is, through `waypoints` points drawn uniformly in the space the right hand reaches in front
  /// of the robot (0.35..0.85 m from the shoulder, down to 25 cm below the table top beside it, never
  /// into the table), each with a random hand orientation (tilt up to 0.6 rad, turn about the pencil
  /// up to 0.6 rad), about 1.6 s apart: a person moving the relaxed arm and hand around at random.
  static SimulatedTeacher random_motion(const World& w, std::mt19937& rng, int waypoints = 5, const TeacherOptions& opt = {});
  [[nodiscard]] double duration() const { return times_.back(); }
  /// Desired tip position at time t (s since the teacher began).
  [[nodiscard]] Eigen::Vector3d tip_at(double t) const;
  /// Desired tool orientation at time t.
  [[nodiscard]] Eigen::Quaterniond orientation_at(double t) const;
  /// Push the hand toward the path at time t (call before every world step while the arm is relaxed).
  void apply(World& w, double t) const;

 private:
  SimulatedTeacher(const TeacherOptions& opt, double pencil_length) : opt_(opt), pencil_length_(pencil_length) {}
  [[nodiscard]] int segment(double t, double& s) const;
  TeacherOptions opt_;
  double pencil_length_;
  std::vector<Eigen::Vector3d> way_;
  std::vector<Eigen::Quaterniond> rot_;  // tool orientation at each waypoint
  std::vector<double> times_;            // arrival time at each waypoint
};

}  // namespace lfd::sim
