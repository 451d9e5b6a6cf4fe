#pragma once
// Precision of each task space over time (thesis §4.2, §5.4.4): the variance-based rule of eq. 4.1,
// the spoken importance bias p_min of eq. 4.2, and the scoping of spoken selections to task spaces
// (Tables 5.1, 5.2).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lfd/task_space.hpp"

namespace lfd {

/// Parameters of one task-map kind.
struct KindParams {
  double p_max = 100.0;     // maximum precision (bounded by what the controller tolerates)
  double sigma_max = 0.02;  // std at and above which the automatic precision is 0 (task-space units)
  double prior_std = 1e-4;  // prior std of the ProMP weights (lets conditioning work with N = 1)
  double violation = 0.01;  // distance above which a correction counts a task space as violated (§4.3.1)
};

/// How the automatic precision of concurrent task spaces is decided (the thesis's rule stays the default).
///   thesis:           eq. 4.1 per task space, each sigma compared only with its kind's sigma_max (§4.2).
///   inverse_variance: eq. 4.1, then, among the unlabelled task spaces of one hand that encode the same
///                     quantity (its position: absolute or relative to any object; its orientation:
///                     absolute or aligned with any object), each is scaled at every time by
///                     (sigma_min / sigma)^2, sigma_min the smallest sigma among them then: the weights of a
///                     product of Gaussians, so the frame that explains the demonstrations best keeps its
///                     precision and the others lose it in proportion. Equal sigmas (the object never
///                     moved) leave eq. 4.1's values unchanged; labelled task spaces keep the thesis rule.
///   leave_one_out:    the same groups and weights, but each frame is judged by how well it predicts a
///                     demonstration it has not seen: for each demonstration, the ProMP of the others
///                     conditioned on its start (as a reproduction is, eq. 5.3), and the error of that
///                     prediction (RMS over the held-out demonstrations, per time; Skill::loo_error) takes
///                     sigma's place in (e_min / e)^2. One demonstration predicts nothing: the thesis rule.
enum class SelectionRule { thesis, inverse_variance, leave_one_out };
[[nodiscard]] const char* selection_name(SelectionRule r);
/// "thesis", "inverse_variance" or "leave_one_out"; throws lfd::Error naming the accepted ones.
[[nodiscard]] SelectionRule selection_from_name(const std::string& s);

/// Over which stretch of the skill a correction raises or lowers a task space's precision.
///   fixed:    eq. 4.3, a Gaussian of smoothing_sigma seconds around t_cor (the thesis).
///   adaptive: an increase (the reproduction broke the relation, the correction keeps it): the stretch
///             around t_cor over which the task space's spread stays within twice its spread at t_cor
///             plus the kind's prior_std (the phase of the skill in which its relation is as tight as
///             where it was corrected: the drawing phase for the blue block's frame); a decrease (the
///             correction breaks it): the stretch over which the corrected state stays a violation away
///             from the plan (correction.hpp, broken_window); either bounded by the midpoints to the
///             skill's other corrections (each speaks for the times nearer to it than to any other, so a
///             later correction does not undo an earlier one where that one was made); full bias
///             inside, a Gaussian edge of smoothing_sigma / 10 outside.
enum class CorrectionWindow { fixed, adaptive };
[[nodiscard]] const char* correction_window_name(CorrectionWindow w);
/// "fixed" or "adaptive"; throws lfd::Error naming the accepted ones.
[[nodiscard]] CorrectionWindow correction_window_from_name(const std::string& s);

struct PrecisionConfig {
  std::array<KindParams, kNumTaskKinds> kinds{};
  double smoothing_sigma = 2.5;  // s, the Gaussian of eq. 4.3
  SelectionRule selection = SelectionRule::thesis;
  CorrectionWindow correction_window = CorrectionWindow::fixed;
  [[nodiscard]] const KindParams& of(TaskKind k) const { return kinds[static_cast<int>(k)]; }
  KindParams& of(TaskKind k) { return kinds[static_cast<int>(k)]; }
};

enum class Importance { none = 0, important = 1, very_important = 2, unimportant = 3 };
[[nodiscard]] const char* importance_name(Importance i);
[[nodiscard]] std::optional<Importance> importance_from_name(const std::string& s);

/// The bias p_min of eq. 4.2: important = p_max / 2, very important = 3/4 p_max, otherwise 0.
[[nodiscard]] double importance_bias(Importance i, double p_max);

/// Eq. 4.1 (Importance::none), eq. 4.2 (important, very important); 0 for unimportant (discarded).
/// \param sigma the standard deviation of the task space at one time step (>= 0).
[[nodiscard]] double precision_value(double sigma, double p_max, double sigma_max, Importance imp);

/// Precision trajectory from the per-time standard deviation.
[[nodiscard]] Eigen::VectorXd precision_trajectory(const Eigen::VectorXd& sigma, const KindParams& kp, Importance imp);

/// A spoken selection: a subject (hand or object name) and an optional kind scope (Table 5.1).
struct Selection {
  std::string subject;             // "right_hand", "left_hand" or an object of the pool
  std::optional<TaskKind> kind;    // scope: position, orientation, relative_position, alignment, gripper
};

/// Indices of the pool's task spaces that a selection addresses. A hand subject matches its own task
/// spaces; an object subject matches every task space that refers to it. With a scope, only that kind
/// matches; for an object, "position" also means relative_position and "orientation" alignment (the
/// object's position and orientation maps). Throws lfd::Error when nothing matches, listing subjects.
[[nodiscard]] std::vector<int> select(const TaskSpacePool& pool, const Selection& sel);

}  // namespace lfd
