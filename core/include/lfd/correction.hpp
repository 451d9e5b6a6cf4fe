#pragma once
// Correction instruction (thesis §4.3, §5.4.4): the violation criterion decides per task space whether
// a correction raises or lowers its precision, and the Gaussian temporal smoothing of eq. 4.3 spreads
// the bias (+-p_max) around the correction time t_cor.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lfd/precision.hpp"
#include "lfd/task_space.hpp"

namespace lfd {

/// One corrected state given by the teacher ("like this" = positive, "not like this" = negative).
struct CorrectionExample {
  Eigen::VectorXd y;  // pool values (total_dim)
  bool positive = true;
};

/// The four cases of §4.3.1, per task space, from d_pos (distance of the worst positive example to the
/// desired state) and d_neg (distance of the closest negative example, the stopped state included):
///   none          d_pos <  v and d_neg <  v : nothing violated, nothing changes
///   corrected     d_pos >= v and d_neg <  v : the correction violates the desired state -> decrease
///   demonstration d_pos <  v and d_neg >= v : the reproduction violated it, the correction does not -> increase
///   both          d_pos >= v and d_neg >= v : violated either way, more precision cannot help -> decrease
/// where v is the kind's violation threshold.
enum class Violation { none = 0, corrected = 1, demonstration = 2, both = 3 };
[[nodiscard]] const char* violation_name(Violation v);
/// +1 (increase), -1 (decrease) or 0.
[[nodiscard]] int violation_sign(Violation v);

struct Correction {
  double t = 0;                 // s, skill time of the "stop"
  Hand hand = Hand::right;      // the relaxed, corrected arm
  Eigen::VectorXd desired;      // y*(t_cor), pool values
  Eigen::VectorXd stopped;      // the robot's state when stopped (a negative example)
  std::vector<CorrectionExample> examples;
  std::vector<Violation> verdict;  // per task space, filled by judge()
};

/// The task space's value (ts.dim) in the positive example farthest from c.desired (the one whose
/// distance is the verdict's d_pos); none without positive examples.
[[nodiscard]] std::optional<Eigen::VectorXd> worst_positive(const TaskSpace& ts, const Correction& c);

/// Apply the violation criterion to every task space of the pool. Without positive examples d_pos is 0.
[[nodiscard]] std::vector<Violation> judge(const TaskSpacePool& pool, const PrecisionConfig& cfg, const Correction& c);

/// Eq. 4.3: p_t += bias * exp(-(t_cor - t)^2 / (2 sigma^2)), then clamp to [0, p_max].
/// (The thesis writes 2 sigma; with sigma a standard deviation in seconds the square is meant.)
void smooth_bias(Eigen::VectorXd& p, const Eigen::VectorXd& times, double t_cor, double bias, double sigma, double p_max);

/// The adaptive window (CorrectionWindow::adaptive): the stretch [a, b] of `times` around t_cor over
/// which spread (the task space's sigma per time, >= 0) stays at most twice its value at t_cor plus
/// `floor`; returned as the times a and b.
[[nodiscard]] std::pair<double, double> adaptive_window(const Eigen::VectorXd& times, const Eigen::VectorXd& spread, double t_cor, double floor);
/// The adaptive window of a decrease (a verdict of corrected or both: the teacher's corrected state
/// breaks the task space's relation): the stretch [a, b] of `times` around t_cor over which `corrected`
/// (the task space's value in the worst positive example) stays at least v (the kind's violation
/// threshold) from the plan, the skill's mean trajectory `mean` (n x dim) moved to pass through `desired`
/// at t_cor. A correction that breaks the pencil's orientation in the approach, where the demonstrations
/// tilt it, but holds it as they did at the press lowers the orientation in the approach only. At t_cor
/// itself the verdict says it breaks it; the stretch is at least that time.
[[nodiscard]] std::pair<double, double> broken_window(const TaskSpace& ts, const Eigen::VectorXd& times, const Eigen::MatrixXd& mean,
                                                      const Eigen::VectorXd& desired, const Eigen::VectorXd& corrected, double t_cor, double v);
/// p_t += bias inside [a, b], bias * exp(-d^2 / (2 edge^2)) at the distance d outside, then clamp to [0, p_max].
void window_bias(Eigen::VectorXd& p, const Eigen::VectorXd& times, double a, double b, double bias, double edge, double p_max);

}  // namespace lfd
