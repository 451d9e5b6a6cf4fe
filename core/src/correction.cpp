#include "lfd/correction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lfd/error.hpp"

namespace lfd {

const char* violation_name(Violation v) {
  static constexpr const char* names[] = {"none", "corrected", "demonstration", "both"};
  return names[static_cast<int>(v)];
}

int violation_sign(Violation v) {
  switch (v) {
    case Violation::demonstration: return +1;
    case Violation::corrected:
    case Violation::both: return -1;
    default: return 0;
  }
}

std::optional<Eigen::VectorXd> worst_positive(const TaskSpace& ts, const Correction& c) {
  const Eigen::VectorXd des = c.desired.segment(ts.offset, ts.dim);
  std::optional<Eigen::VectorXd> worst;
  double d = -1;
  for (const auto& e : c.examples)
    if (e.positive) {
      const double de = task_distance(ts, e.y.segment(ts.offset, ts.dim), des);
      if (de > d) {
        d = de;
        worst = e.y.segment(ts.offset, ts.dim);
      }
    }
  return worst;
}

std::vector<Violation> judge(const TaskSpacePool& pool, const PrecisionConfig& cfg, const Correction& c) {
  const int D = pool.total_dim();
  if (c.desired.size() != D || c.stopped.size() != D)
    throw Error("correction: desired and stopped states must have the pool's dimension", std::to_string(D) + " values");
  for (const auto& e : c.examples)
    if (e.y.size() != D) throw Error("correction: an example has the wrong dimension", std::to_string(D) + " values");
  std::vector<Violation> out;
  for (const TaskSpace& ts : pool.spaces()) {
    const Eigen::VectorXd des = c.desired.segment(ts.offset, ts.dim);
    const std::optional<Eigen::VectorXd> worst = worst_positive(ts, c);
    const bool any_pos = worst.has_value();
    const double d_pos = any_pos ? task_distance(ts, *worst, des) : 0.0;           // worst positive example
    double d_neg = task_distance(ts, c.stopped.segment(ts.offset, ts.dim), des);  // closest negative
    for (const auto& e : c.examples)
      if (!e.positive) d_neg = std::min(d_neg, task_distance(ts, e.y.segment(ts.offset, ts.dim), des));
    const double v = cfg.of(ts.kind).violation;
    const bool pos_bad = any_pos && d_pos >= v;
    const bool neg_bad = d_neg >= v;
    Violation verdict;
    // Without positive examples d_pos counts as 0: all (no) good examples are closer than the bad ones.
    if (!pos_bad && !neg_bad) verdict = Violation::none;
    else if (pos_bad && !neg_bad) verdict = Violation::corrected;
    else if (!pos_bad && neg_bad) verdict = Violation::demonstration;
    else verdict = Violation::both;
    out.push_back(verdict);
  }
  return out;
}

namespace {
// The row of `times` (not empty) nearest to t.
Eigen::Index nearest_row(const Eigen::VectorXd& times, double t) {
  Eigen::Index k0 = 0;
  for (Eigen::Index k = 1; k < times.size(); ++k)
    if (std::abs(times[k] - t) < std::abs(times[k0] - t)) k0 = k;
  return k0;
}
}  // namespace

std::pair<double, double> adaptive_window(const Eigen::VectorXd& times, const Eigen::VectorXd& spread, double t_cor, double floor) {
  if (times.size() == 0 || spread.size() != times.size()) throw Error("adaptive_window: times and spread differ in length");
  const Eigen::Index k0 = nearest_row(times, t_cor);
  const double limit = 2 * spread[k0] + floor;
  Eigen::Index a = k0, b = k0;
  while (a > 0 && spread[a - 1] <= limit) --a;
  while (b + 1 < times.size() && spread[b + 1] <= limit) ++b;
  return {times[a], times[b]};
}

std::pair<double, double> broken_window(const TaskSpace& ts, const Eigen::VectorXd& times, const Eigen::MatrixXd& mean,
                                        const Eigen::VectorXd& desired, const Eigen::VectorXd& corrected, double t_cor, double v) {
  if (times.size() == 0 || mean.rows() != times.size() || mean.cols() != ts.dim || desired.size() != ts.dim || corrected.size() != ts.dim)
    throw Error("broken_window: times, mean, desired and corrected do not match the task space");
  const Eigen::Index k0 = nearest_row(times, t_cor);
  // The plan at time t: the mean through `desired` at t_cor (the conditioning's offset carried along).
  auto breaks = [&](Eigen::Index k) {
    const Eigen::VectorXd plan = desired + (mean.row(k) - mean.row(k0)).transpose();
    return task_distance(ts, corrected, plan) >= v;
  };
  Eigen::Index a = k0, b = k0;
  while (a > 0 && breaks(a - 1)) --a;
  while (b + 1 < times.size() && breaks(b + 1)) ++b;
  return {times[a], times[b]};
}

void window_bias(Eigen::VectorXd& p, const Eigen::VectorXd& times, double a, double b, double bias, double edge, double p_max) {
  if (p.size() != times.size()) throw Error("window_bias: precision and times differ in length");
  if (!(edge > 0)) throw Error("window_bias: the edge must be positive", "edge > 0 s");
  for (int t = 0; t < p.size(); ++t) {
    const double d = times[t] < a ? a - times[t] : times[t] > b ? times[t] - b : 0.0;
    p[t] = std::clamp(p[t] + bias * std::exp(-d * d / (2 * edge * edge)), 0.0, p_max);
  }
}

void smooth_bias(Eigen::VectorXd& p, const Eigen::VectorXd& times, double t_cor, double bias, double sigma, double p_max) {
  if (p.size() != times.size()) throw Error("smooth_bias: precision and times differ in length");
  if (!(sigma > 0)) throw Error("smooth_bias: sigma must be positive", "sigma > 0 s");
  for (int t = 0; t < p.size(); ++t) {
    const double dt = t_cor - times[t];
    p[t] = std::clamp(p[t] + bias * std::exp(-dt * dt / (2 * sigma * sigma)), 0.0, p_max);
  }
}

}  // namespace lfd
