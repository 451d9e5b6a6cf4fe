#pragma once
// A learned skill: one ProMP per task space, the precision of each task space over time, the spoken
// importance labels and the corrections, and the ids of the demonstrations it was learned from.
// Serialised as versioned JSON (format documented in the README, "Skill format").
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "lfd/correction.hpp"
#include "lfd/precision.hpp"
#include "lfd/promp.hpp"
#include "lfd/task_space.hpp"

namespace lfd {

/// How a reproduction's time follows the skill's phase.
///   reference: the thesis: every demonstration is warped onto the first's timing (DTW), and the skill
///              is played over the mean duration at that timing.
///   phase:     the demonstrations' mean timing per phase (from the DTW paths, Skill::phase_rate),
///              stretched where the planned path is longer than the demonstrated one at that phase, so a
///              far target is reached at the demonstrations' speed, not by compressing the motion
///              (phase_timing() in learn.hpp).
enum class Timing { reference, phase };
[[nodiscard]] const char* timing_name(Timing t);
/// "reference" or "phase"; throws lfd::Error naming the accepted ones.
[[nodiscard]] Timing timing_from_name(const std::string& s);

/// Which covariance a reproduction conditions each ProMP on (eq. 5.3).
///   sample:    the weights' sample covariance (the thesis).
///   shrinkage: the same with its correlations shrunk towards 0 by Schafer & Strimmer's intensity
///              (shrinkage_intensity() in promp.hpp, ProMP::shrinkage, computed when learning). With few
///              demonstrations against 20 weights per dimension the sample covariance's correlations are
///              mostly noise: four demonstrations whose three start offsets span the 3D start space fit
///              any start exactly and the conditioned mean extrapolates their noise to starts outside
///              them (the pencil several cm off at N = 4 and 5). The precision's variances keep the sample
///              covariance.
enum class Covariance { sample, shrinkage };
[[nodiscard]] const char* covariance_name(Covariance c);
/// "sample" or "shrinkage"; throws lfd::Error naming the accepted ones.
[[nodiscard]] Covariance covariance_from_name(const std::string& s);

struct Skill {
  static constexpr int kFormatVersion = 1;
  static constexpr int kMaxPoints = 100000;  // n_points accepted from a file
  std::string robot = "pr2";
  TaskSpacePool pool;
  BasisOptions basis;
  PrecisionConfig precision_config;
  int n_points = 1000;                     // time steps of the precision trajectories
  double duration = 0;                     // s, mean duration of the demonstrations
  std::vector<ProMP> promps;               // per task space (empty before the first demonstration)
  std::vector<Importance> importance;      // per task space
  Eigen::MatrixXd precision;               // n_points x pool.size()
  // Selection leave_one_out: per time and task space, the RMS error of predicting each held-out
  // demonstration (n_points x pool.size(); columns of task spaces it does not compare are 0). Empty
  // for the other rules and for one demonstration.
  Eigen::MatrixXd loo_error;
  Timing timing = Timing::reference;
  // The demonstrations' mean time per unit phase (n_points; s): d/dz of the mean over demonstrations of
  // the time at which each is at the reference's row z (n - 1) (phase_rate_from_warps). Integrates to
  // duration. Empty before the first demonstration.
  Eigen::VectorXd phase_rate;
  std::vector<Correction> corrections;
  std::vector<std::string> demonstrations; // ids, in the order learned (the first is the DTW reference)
  // task_std() of the ProMPs, kept by learn_skill (a label, a correction or a new sigma_max recomputes
  // the precision from it without the ProMPs' variance: 3 ms of a 3.2 ms update for 14 task spaces).
  // Not stored; whoever changes promps clears it (empty: task_std() computes it).
  Eigen::MatrixXd std_dev;

  [[nodiscard]] bool learned() const { return !promps.empty(); }
  /// Times of the precision rows: n_points values from 0 to duration.
  [[nodiscard]] Eigen::VectorXd times() const;
};

[[nodiscard]] nlohmann::json skill_to_json(const Skill& s);
/// Throws lfd::Error naming the problem: wrong format_version, a missing field, wrong sizes.
[[nodiscard]] Skill skill_from_json(const nlohmann::json& j);
/// Parse text; malformed JSON is an lfd::Error with the parser's position.
[[nodiscard]] Skill skill_from_text(const std::string& text);
[[nodiscard]] Skill load_skill_file(const std::string& path);
/// Write to path atomically (temporary file in the same directory, then rename).
void save_skill_file(const Skill& s, const std::string& path);
/// Atomic, durable replace of a file's whole content (shared by the skill, demonstration and token
/// writers): created 0600, fsync of the file before the rename and of its directory after it.
void write_file_atomic(const std::string& path, const std::string& content);

nlohmann::json precision_config_to_json(const PrecisionConfig& c);
[[nodiscard]] PrecisionConfig precision_config_from_json(const nlohmann::json& j);

}  // namespace lfd
