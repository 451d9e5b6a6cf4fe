#include "lfd/learn.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lfd/error.hpp"

namespace lfd {

namespace {

// Flip quaternion segments of y (T x D) to the sign of ref row by row (sign continuity across demos).
void match_quaternion_signs(const TaskSpacePool& pool, const Eigen::MatrixXd& ref, Eigen::MatrixXd& y) {
  for (const TaskSpace& ts : pool.spaces()) {
    if (ts.kind != TaskKind::orientation) continue;
    for (Eigen::Index t = 0; t < y.rows(); ++t)
      if (y.row(t).segment<4>(ts.offset).dot(ref.row(t).segment<4>(ts.offset)) < 0) y.row(t).segment<4>(ts.offset) *= -1;
  }
}

Eigen::MatrixXd resample_rows(const Eigen::MatrixXd& y, int n) {
  if (y.rows() == n) return y;
  return resample_cols(y.transpose(), n).transpose();
}

// The quantity a concurrent task space encodes: 0 the hand's position (absolute or relative to an
// object), 1 its orientation (absolute or aligned with an object); -1 neither.
int concurrent_quantity(TaskKind k) {
  if (k == TaskKind::position || k == TaskKind::relative_position) return 0;
  if (k == TaskKind::orientation || k == TaskKind::alignment) return 1;
  return -1;
}

// The task spaces the inverse-variance and leave-one-out rules compare: per hand, its unlabelled
// task spaces of one quantity make a group (2 hand + quantity); -1 for none.
std::vector<int> concurrent_groups(const Skill& s) {
  std::vector<int> group(s.pool.size(), -1);
  if (s.precision_config.selection == SelectionRule::thesis) return group;
  for (int i = 0; i < s.pool.size(); ++i) {
    const TaskSpace& ts = s.pool.spaces()[i];
    const int q = concurrent_quantity(ts.kind);
    if (s.importance[i] == Importance::none && q >= 0) group[i] = 2 * static_cast<int>(ts.hand) + q;
  }
  return group;
}

// Skill::loo_error of the position-like and orientation-like task spaces: for each demonstration j,
// the ProMP of the others' weights conditioned on j's start (as plan_reproduction conditions on the
// current state), and per time the squared error of its mean against j (averaged over the task space's
// dimensions); the root of the mean over j. W: each demonstration's weights (K x D).
Eigen::MatrixXd leave_one_out_error(const Skill& s, const std::vector<Eigen::MatrixXd>& W) {
  const int N = static_cast<int>(W.size()), K = s.basis.num_basis, n = s.n_points;
  const Eigen::MatrixXd Phi = basis_matrix(s.basis, Eigen::VectorXd::LinSpaced(n, 0.0, 1.0));
  Eigen::MatrixXd err = Eigen::MatrixXd::Zero(n, s.pool.size());
  for (int i = 0; i < s.pool.size(); ++i) {
    const TaskSpace& ts = s.pool.spaces()[i];
    if (concurrent_quantity(ts.kind) < 0) continue;
    const double prior = s.precision_config.of(ts.kind).prior_std;
    const double obs = 1e-3 * prior;  // plan_reproduction's observation noise
    Eigen::VectorXd sq = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < N; ++j) {
      Eigen::MatrixXd Wi(ts.dim * K, N - 1);
      for (int k = 0, c = 0; k < N; ++k) {
        if (k == j) continue;
        for (int d = 0; d < ts.dim; ++d) Wi.block(d * K, c, K, 1) = W[k].col(ts.offset + d);
        ++c;
      }
      const ProMP others = promp_from_weights(Wi, ts.dim, K, prior * prior);
      // Demonstration j as its own weights give it (its regression), so that the errors depend only on
      // the spread of the weights, as sigma does, and not on how far the frame's origin is.
      const Eigen::MatrixXd held = Phi * W[j].middleCols(ts.offset, ts.dim);
      const ProMP c = promp_condition(others, Phi.row(0).transpose(), held.row(0).transpose(), obs * obs * Eigen::MatrixXd::Identity(ts.dim, ts.dim));
      sq += (held - promp_mean(c, Phi)).rowwise().squaredNorm() / static_cast<double>(ts.dim);
    }
    err.col(i) = (sq / static_cast<double>(N)).cwiseSqrt();
  }
  return err;
}

}  // namespace

std::vector<Eigen::MatrixXd> align_demonstrations(const TaskSpacePool& pool, const std::vector<Demonstration>& demos,
                                                  const DtwOptions& opt) {
  if (demos.empty()) throw Error("no demonstrations to align", "at least one demonstration");
  const int D = pool.total_dim();
  const int n = static_cast<int>(demos[0].values.rows());
  std::vector<Eigen::MatrixXd> out;
  out.reserve(demos.size());
  for (const auto& d : demos) out.push_back(resample_rows(d.values, n));
  for (size_t k = 1; k < out.size(); ++k) match_quaternion_signs(pool, out[0], out[k]);
  if (out.size() == 1) return out;
  // Normalise each dimension by its standard deviation over all demonstrations; constant ones drop out.
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(D), sq = Eigen::VectorXd::Zero(D);
  double count = 0;
  for (const auto& y : out) {
    mean += y.colwise().sum().transpose();
    sq += y.array().square().colwise().sum().matrix().transpose();
    count += static_cast<double>(y.rows());
  }
  mean /= count;
  Eigen::VectorXd scale = ((sq / count).array() - mean.array().square()).max(0.0).sqrt().matrix();
  for (int d = 0; d < D; ++d) scale[d] = scale[d] > 1e-9 ? 1.0 / scale[d] : 0.0;
  auto features = [&](const Eigen::MatrixXd& y) {
    return Eigen::MatrixXd(((y.rowwise() - mean.transpose()).array().rowwise() * scale.transpose().array()).transpose());
  };
  const Eigen::MatrixXd ref = features(out[0]);
  for (size_t k = 1; k < out.size(); ++k) {
    const Eigen::VectorXd w = dtw_warp(ref, features(out[k]), opt);
    out[k] = sample_rows(out[k], w);
  }
  return out;
}

Skill empty_skill(const TaskSpacePool& pool, const LearnOptions& opt) {
  Skill s;
  s.pool = pool;
  s.basis = opt.basis;
  s.precision_config = opt.precision;
  s.importance.assign(pool.size(), Importance::none);
  return s;
}

Skill learn_skill(const TaskSpacePool& pool, const std::vector<Demonstration>& demos, const LearnOptions& opt,
                  const Skill* previous) {
  if (demos.empty()) throw Error("a skill needs at least one demonstration", "one or more demonstrations");
  const auto names = pool.names();
  for (const auto& d : demos)
    if (d.task_spaces != names || d.values.cols() != pool.total_dim() || d.values.rows() < 2)
      throw Error("demonstration '" + d.id + "' was recorded with another task-space pool",
                  "demonstrations recorded with the skill's pool");
  Skill s = empty_skill(pool, opt);
  if (previous && previous->pool.names() == names) {
    s.importance = previous->importance;
    s.corrections = previous->corrections;
  }
  const int n = static_cast<int>(demos[0].values.rows());
  s.n_points = n;
  std::vector<Eigen::MatrixXd> aligned;
  if (opt.align) {
    aligned = align_demonstrations(pool, demos, opt.dtw);
  } else {
    for (const auto& d : demos) aligned.push_back(resample_rows(d.values, n));
    for (size_t k = 1; k < aligned.size(); ++k) match_quaternion_signs(pool, aligned[0], aligned[k]);
  }
  double dur = 0;
  for (const auto& d : demos) {
    dur += d.duration;
    s.demonstrations.push_back(d.id);
  }
  s.duration = dur / static_cast<double>(demos.size());

  const int K = opt.basis.num_basis;
  const Eigen::MatrixXd Phi = basis_matrix(opt.basis, Eigen::VectorXd::LinSpaced(n, 0.0, 1.0));
  const Eigen::MatrixXd P = regression_projection(Phi, opt.basis.ridge);  // K x n
  const int N = static_cast<int>(aligned.size());
  std::vector<Eigen::MatrixXd> W(N);
  for (int k = 0; k < N; ++k) W[k].noalias() = P * aligned[k];  // K x D, all task spaces at once
  for (const TaskSpace& ts : pool.spaces()) {
    Eigen::MatrixXd Wi(ts.dim * K, N);
    for (int k = 0; k < N; ++k)
      for (int d = 0; d < ts.dim; ++d) Wi.block(d * K, k, K, 1) = W[k].col(ts.offset + d);
    const double prior = opt.precision.of(ts.kind).prior_std;
    s.promps.push_back(promp_from_weights(Wi, ts.dim, K, prior * prior));
  }
  if (opt.precision.selection == SelectionRule::leave_one_out && N >= 2) s.loo_error = leave_one_out_error(s, W);
  s.std_dev = task_std(s);
  update_precision(s);
  return s;
}

Eigen::MatrixXd task_std(const Skill& s) {
  if (s.std_dev.rows() == s.n_points && s.std_dev.cols() == s.pool.size() && s.learned()) return s.std_dev;
  const Eigen::MatrixXd Phi = basis_matrix(s.basis, Eigen::VectorXd::LinSpaced(s.n_points, 0.0, 1.0));
  Eigen::MatrixXd out(s.n_points, s.pool.size());
  for (int i = 0; i < s.pool.size(); ++i) out.col(i) = promp_mean_variance(s.promps[i], Phi).cwiseMax(0.0).cwiseSqrt();
  return out;
}

std::array<double, kNumTaskKinds> calibrate_sigma_max(const TaskSpacePool& pool, const std::vector<Demonstration>& motions,
                                                      const LearnOptions& opt, double divisor) {
  if (motions.size() < 2) throw Error("the calibration needs at least two random motions", "two or more (the thesis: six)");
  if (!(divisor > 0)) throw Error("the calibration's divisor must be positive", "a divisor > 0 (the thesis: 5)");
  LearnOptions o = opt;
  o.align = false;
  const Skill s = learn_skill(pool, motions, o);
  const Eigen::MatrixXd sd = task_std(s);
  std::array<double, kNumTaskKinds> out{};
  std::array<bool, kNumTaskKinds> seen{};
  for (int i = 0; i < pool.size(); ++i) {
    const int k = static_cast<int>(pool.spaces()[i].kind);
    out[k] = std::max(out[k], sd.col(i).maxCoeff());
    seen[k] = true;
  }
  for (int k = 0; k < kNumTaskKinds; ++k) out[k] = seen[k] ? out[k] / divisor : opt.precision.kinds[k].sigma_max;
  return out;
}

void update_precision(Skill& s) {
  if (!s.learned()) return;
  const Eigen::MatrixXd sd = task_std(s);
  const Eigen::VectorXd times = s.times();
  s.precision.resize(s.n_points, s.pool.size());
  // The concurrent task spaces' weights: (e_min / e)^2 within each group, e the spread each frame is
  // judged by (sigma for inverse_variance, the held-out prediction error for leave_one_out; without
  // one, as for a single demonstration, no weights: the thesis rule).
  std::vector<int> group = concurrent_groups(s);
  const bool loo = s.precision_config.selection == SelectionRule::leave_one_out;
  if (loo && (s.loo_error.rows() != s.n_points || s.loo_error.cols() != s.pool.size())) group.assign(s.pool.size(), -1);
  const Eigen::MatrixXd& spread = loo ? s.loo_error : sd;
  // Spreads below the weights' prior std are not told apart (an error of 1e-11 against 1e-11 plus
  // rounding is no evidence for one frame).
  auto floored = [&](int t, int i) { return std::max(spread(t, i), s.precision_config.of(s.pool.spaces()[i].kind).prior_std); };
  Eigen::MatrixXd emin = Eigen::MatrixXd::Constant(s.n_points, 4, std::numeric_limits<double>::infinity());
  for (int i = 0; i < s.pool.size(); ++i)
    if (group[i] >= 0)
      for (int t = 0; t < s.n_points; ++t) emin(t, group[i]) = std::min(emin(t, group[i]), floored(t, i));
  for (int i = 0; i < s.pool.size(); ++i) {
    const TaskSpace& ts = s.pool.spaces()[i];
    const KindParams& kp = s.precision_config.of(ts.kind);
    Eigen::VectorXd p = precision_trajectory(sd.col(i), kp, s.importance[i]);
    if (group[i] >= 0)  // (e_min / e)^2: a product of Gaussians' weights; 1 for the best frame
      for (int t = 0; t < s.n_points; ++t) {
        const double w = emin(t, group[i]) / floored(t, i);
        p[t] *= w * w;
      }
    if (s.importance[i] != Importance::unimportant)
      for (const Correction& c : s.corrections) {
        const int sign = violation_sign(c.verdict.at(i));
        if (sign == 0) continue;
        if (s.precision_config.correction_window == CorrectionWindow::adaptive) {
          const auto [a, b] = adaptive_window(times, sd.col(i), c.t, kp.prior_std);
          window_bias(p, times, a, b, sign * kp.p_max, s.precision_config.smoothing_sigma / 10, kp.p_max);
        } else {
          smooth_bias(p, times, c.t, sign * kp.p_max, s.precision_config.smoothing_sigma, kp.p_max);
        }
      }
    s.precision.col(i) = p;
  }
}

std::vector<std::string> set_importance(Skill& s, const Selection& sel, Importance imp) {
  std::vector<std::string> names;
  for (int i : select(s.pool, sel)) {
    s.importance[i] = imp;
    names.push_back(s.pool.spaces()[i].name);
  }
  update_precision(s);
  return names;
}

std::vector<Violation> add_correction(Skill& s, Correction c) {
  if (!s.learned()) throw Error("there is no learned skill to correct", "a correction after a reproduction");
  c.verdict = judge(s.pool, s.precision_config, c);
  s.corrections.push_back(c);
  update_precision(s);
  return c.verdict;
}

TrajectoryBand trajectory_band(const Skill& s, int i) {
  if (!s.learned() || i < 0 || i >= s.pool.size()) throw Error("no learned trajectory for that task space");
  const Eigen::MatrixXd Phi = basis_matrix(s.basis, Eigen::VectorXd::LinSpaced(s.n_points, 0.0, 1.0));
  TrajectoryBand b;
  b.times = s.times();
  b.mean = promp_mean(s.promps[i], Phi);
  b.std = promp_variance(s.promps[i], Phi).cwiseMax(0.0).cwiseSqrt();
  return b;
}

ReproductionPlan plan_reproduction(const Skill& s, const Eigen::VectorXd& y0_in, const std::vector<char>& available,
                                   double obs_std) {
  if (!s.learned()) throw Error("there is no learned skill to reproduce", "at least one demonstration, then imitate");
  const int D = s.pool.total_dim(), n = s.n_points;
  if (y0_in.size() != D || static_cast<int>(available.size()) != s.pool.size())
    throw Error("plan_reproduction: current state does not match the pool");
  const Eigen::VectorXd z = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  const Eigen::MatrixXd Phi = basis_matrix(s.basis, z);
  Eigen::MatrixXd d1, d2;
  basis_derivatives(s.basis, z, d1, d2);
  const double T = std::max(s.duration, 1e-3);
  ReproductionPlan plan;
  plan.duration = s.duration;
  plan.times = s.times();
  plan.y.resize(n, D);
  plan.yd.resize(n, D);
  plan.ydd.resize(n, D);
  plan.precision = s.precision;
  plan.active = available;
  for (int i = 0; i < s.pool.size(); ++i) {
    const TaskSpace& ts = s.pool.spaces()[i];
    const ProMP& p = s.promps[i];
    Eigen::VectorXd y0 = y0_in.segment(ts.offset, ts.dim);
    const Eigen::VectorXd m0 = promp_mean(p, Phi.topRows(1)).row(0).transpose();
    if (ts.kind == TaskKind::orientation && y0.dot(m0) < 0) y0 = -y0;
    ProMP c = p;
    if (available[i]) {
      const double sd = obs_std * s.precision_config.of(ts.kind).prior_std;
      c = promp_condition(p, Phi.row(0).transpose(), y0, sd * sd * Eigen::MatrixXd::Identity(ts.dim, ts.dim));
    } else {
      plan.precision.col(i).setZero();
    }
    plan.y.middleCols(ts.offset, ts.dim) = promp_mean(c, Phi);
    plan.yd.middleCols(ts.offset, ts.dim) = promp_mean(c, d1) / T;
    plan.ydd.middleCols(ts.offset, ts.dim) = promp_mean(c, d2) / (T * T);
  }
  return plan;
}

void targets_at(const ReproductionPlan& plan, double t, ControlTargets& out) {
  const int n = static_cast<int>(plan.times.size());
  if (t >= plan.duration || n < 2) {
    out.y = plan.y.row(n - 1).transpose();
    out.yd.setZero(out.y.size());
    out.ydd.setZero(out.y.size());
    out.precision = plan.precision.row(n - 1).transpose();
    return;
  }
  const double s = std::max(0.0, t) / plan.duration * (n - 1);
  const int i0 = std::min(static_cast<int>(s), n - 2);
  const double f = s - i0;
  out.y = ((1 - f) * plan.y.row(i0) + f * plan.y.row(i0 + 1)).transpose();
  out.yd = ((1 - f) * plan.yd.row(i0) + f * plan.yd.row(i0 + 1)).transpose();
  out.ydd = ((1 - f) * plan.ydd.row(i0) + f * plan.ydd.row(i0 + 1)).transpose();
  out.precision = ((1 - f) * plan.precision.row(i0) + f * plan.precision.row(i0 + 1)).transpose();
}

}  // namespace lfd
