#pragma once
// Policy learning and reproduction (thesis §5.4.3 - §5.4.5):
//   learn_skill: DTW aligns every demonstration to the first (one warping path for all task spaces,
//   Euclidean distance on the task-space vectors normalised per dimension), ridge regression per
//   demonstration and task space on the normalised Gaussian basis, then mu_w, Sigma_w per task space,
//   then the precision (eq. 4.1, 4.2, corrections with eq. 4.3).
//   plan_reproduction: condition each task space's ProMP on the current state at t = 0 (eq. 5.3 with a
//   small observation noise) and generate y*(t), yd*(t), ydd*(t) and the precision for the controller.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lfd/controller.hpp"
#include "lfd/demonstration.hpp"
#include "lfd/dtw.hpp"
#include "lfd/skill.hpp"

namespace lfd {

struct LearnOptions {
  BasisOptions basis;
  DtwOptions dtw{0.0, 250};
  bool align = true;           // false skips DTW (demonstrations are then only resampled)
  PrecisionConfig precision;
  Timing timing = Timing::reference;  // how a reproduction's time follows the skill (skill.hpp)
  Covariance covariance = Covariance::sample;  // what a reproduction conditions on (skill.hpp)
};

/// Learn a skill from demonstrations (all of the pool's task spaces). Importance labels and
/// corrections of `previous` (same pool) carry over. Throws lfd::Error on empty input or a
/// demonstration recorded with another task-space pool.
[[nodiscard]] Skill learn_skill(const TaskSpacePool& pool, const std::vector<Demonstration>& demos,
                                const LearnOptions& opt, const Skill* previous = nullptr);

/// An empty (unlearned) skill with the pool and options, all importance labels none.
[[nodiscard]] Skill empty_skill(const TaskSpacePool& pool, const LearnOptions& opt);

/// Aligned demonstrations (n_points x total_dim each), the first unchanged. warps (if given) gets, per
/// demonstration, the fractional row of its values matched to each row of the first (the DTW path as a
/// function; the first's is the identity).
[[nodiscard]] std::vector<Eigen::MatrixXd> align_demonstrations(const TaskSpacePool& pool,
                                                                const std::vector<Demonstration>& demos,
                                                                const DtwOptions& opt,
                                                                std::vector<Eigen::VectorXd>* warps = nullptr);

/// Skill::phase_rate from the DTW paths: demonstration k is at time w_k(i) / (n - 1) * duration_k when the
/// reference is at row i; the mean of those times over the demonstrations, differentiated in the phase
/// z = i / (n - 1) and smoothed (a Gaussian of 2 % of the phase), at least a fifth of the mean rate and
/// integrating to the mean duration. warps and durations: one per demonstration.
[[nodiscard]] Eigen::VectorXd phase_rate_from_warps(const std::vector<Eigen::VectorXd>& warps,
                                                    const std::vector<double>& durations);

/// Recompute skill.precision from the ProMPs, the importance labels and the corrections.
void update_precision(Skill& skill);

/// Per-time standard deviation of each task space (n_points x pool.size()).
[[nodiscard]] Eigen::MatrixXd task_std(const Skill& skill);

/// The sigma_max calibration of §6.1: "the highest standard deviation when moving the arm and the hand
/// six times randomly", reduced by `divisor` (5 in the thesis). The standard deviation is the one eq. 4.1
/// compares with sigma_max: task_std() of a skill learned from the motions (each resampled over its own
/// duration, not time-warped: random motions share no structure to align), i.e. per task space and time
/// the square root of the ProMP's variance averaged over the task space's dimensions. Per kind, the
/// largest over its task spaces and over time. A kind the pool lacks keeps opt's value.
/// Throws lfd::Error for fewer than two motions.
[[nodiscard]] std::array<double, kNumTaskKinds> calibrate_sigma_max(const TaskSpacePool& pool,
                                                                    const std::vector<Demonstration>& motions,
                                                                    const LearnOptions& opt, double divisor = 5.0);

/// Label the task spaces a selection addresses; returns their names. Recomputes the precision.
std::vector<std::string> set_importance(Skill& skill, const Selection& sel, Importance imp);

/// Judge a correction (§4.3.1), store it and recompute the precision. Returns the verdicts.
std::vector<Violation> add_correction(Skill& skill, Correction c);

/// Mean trajectory and +-2 sigma band of one task space for plotting (n_points x dim each).
struct TrajectoryBand {
  Eigen::VectorXd times;
  Eigen::MatrixXd mean, std;
};
[[nodiscard]] TrajectoryBand trajectory_band(const Skill& skill, int task_space);

struct ReproductionPlan {
  double duration = 0;              // s, the reproduction's (the skill's with Timing::reference)
  double skill_duration = 0;        // s, the skill's: row i is the skill's time i / (n - 1) * skill_duration
  bool uniform = true;              // times equally spaced (Timing::reference)
  Eigen::VectorXd times;            // (n) reproduction time of each row, increasing from 0 to duration
  Eigen::MatrixXd y, yd, ydd;       // (n x total_dim)
  Eigen::MatrixXd precision;        // (n x pool.size()), zero for unavailable task spaces
  std::vector<char> active;         // per task space
};

/// \param y0 current pool values (total_dim); \param available per task space (objects seen);
/// \param obs_std observation noise std of the conditioning, as a fraction of each kind's prior_std.
/// The rows are the skill's phase in both timings; with skill.timing == Timing::phase (and a phase_rate)
/// their times are phase_timing()'s and yd, ydd the derivatives in that time.
[[nodiscard]] ReproductionPlan plan_reproduction(const Skill& skill, const Eigen::VectorXd& y0,
                                                 const std::vector<char>& available, double obs_std = 1e-3);

/// Timing::phase: the reproduction's time per unit phase, dt/dz (n), z = i / (n - 1). The demonstrations'
/// mean timing (skill.phase_rate) stretched where the plan must cover more way than the demonstrations
/// did at that phase and shortened where less: per position-like task space (the hand's position,
/// absolute or relative to an object; objects keep still during a reproduction, so its speed is the
/// hand's), r_i(z) = (|dy_plan/dz| + e_i) / (|dy_mean/dz| + e_i), the plan's against the skill's
/// unconditioned mean, e_i a tenth of the mean's largest |dy/dz| (pauses do not count); r(z) is their mean
/// weighted by the plan's precision, smoothed like phase_rate, clamped to [1/2, 4] (1 where no such task
/// space has precision). So the hand moves at the demonstrations' speed profile along the planned path.
/// dy_dz: the plan's y differentiated in z (n x total_dim); d1: the basis' derivatives at the n rows
/// (basis_derivatives, as the plan has them).
[[nodiscard]] Eigen::VectorXd phase_timing(const Skill& skill, const Eigen::MatrixXd& dy_dz, const Eigen::MatrixXd& precision,
                                           const std::vector<char>& active, const Eigen::MatrixXd& d1);

/// Where a plan pulls a hand (the robot's base frame), row by row: the mean of its position-like task
/// spaces' planned values (its position, and its position relative to each object mapped through that
/// object's pose in `scene`), weighted by their precision at that row. So where one task space has all
/// the precision the path is its plan, and where the precision is shared the path lies between, as the
/// controller's weighted least squares trades them off. Rows where none has precision are left out.
/// What the dashboard's 3D view draws before "imitate".
struct PlannedPath {
  std::vector<double> times;            // reproduction time of each point (s)
  std::vector<Eigen::Vector3d> points;  // m, base frame
};
/// pool: the skill's (the plan's columns).
[[nodiscard]] std::array<PlannedPath, 2> planned_hand_paths(const TaskSpacePool& pool, const ReproductionPlan& plan, const Scene& scene);

/// Targets at time t (clamped to [0, duration]; after the end the final state with zero velocity).
void targets_at(const ReproductionPlan& plan, double t, ControlTargets& out);

/// The skill's time (what corrections and the precision rows refer to) at reproduction time t, and back.
[[nodiscard]] double skill_time_at(const ReproductionPlan& plan, double t);
[[nodiscard]] double reproduction_time_at(const ReproductionPlan& plan, double skill_t);

}  // namespace lfd
