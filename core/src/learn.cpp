#include "lfd/learn.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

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
// dimensions); the root of the mean over j. W: each demonstration's weights (K x D). With
// Covariance::shrinkage the others' ProMP is conditioned as a reproduction would condition it.
Eigen::MatrixXd leave_one_out_error(const Skill& s, const std::vector<Eigen::MatrixXd>& W, Covariance cov) {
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
      ProMP others = promp_from_weights(Wi, ts.dim, K, prior * prior);
      if (cov == Covariance::shrinkage) others.shrinkage = shrinkage_intensity(Wi);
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
                                                  const DtwOptions& opt, std::vector<Eigen::VectorXd>* warps) {
  if (demos.empty()) throw Error("no demonstrations to align", "at least one demonstration");
  const int D = pool.total_dim();
  const int n = static_cast<int>(demos[0].values.rows());
  std::vector<Eigen::MatrixXd> out;
  out.reserve(demos.size());
  for (const auto& d : demos) out.push_back(resample_rows(d.values, n));
  for (size_t k = 1; k < out.size(); ++k) match_quaternion_signs(pool, out[0], out[k]);
  if (warps) warps->assign(out.size(), Eigen::VectorXd::LinSpaced(n, 0.0, n - 1.0));
  if (out.size() == 1) return out;
  // What is compared: the values, or their rates of change over +-1 % of the rows (DtwFeatures).
  std::vector<Eigen::MatrixXd> compared;
  if (opt.features == DtwFeatures::derivatives) {
    const int h = std::max(1, n / 100);
    for (const auto& y : out) {
      Eigen::MatrixXd d(n, D);
      for (int i = 0; i < n; ++i) {
        const int a = std::max(0, i - h), b = std::min(n - 1, i + h);
        d.row(i) = b > a ? Eigen::RowVectorXd((y.row(b) - y.row(a)) / static_cast<double>(b - a)) : Eigen::RowVectorXd::Zero(D);
      }
      compared.push_back(std::move(d));
    }
  }
  const std::vector<Eigen::MatrixXd>& cmp = compared.empty() ? out : compared;
  // Normalise each dimension by its standard deviation over all demonstrations; constant ones drop out.
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(D), sq = Eigen::VectorXd::Zero(D);
  double count = 0;
  for (const auto& y : cmp) {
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
  const Eigen::MatrixXd ref = features(cmp[0]);
  for (size_t k = 1; k < out.size(); ++k) {
    const Eigen::VectorXd w = dtw_warp(ref, features(cmp[k]), opt);
    out[k] = sample_rows(out[k], w);
    if (warps) (*warps)[k] = w;
  }
  return out;
}

namespace {
// Gaussian smoothing of a sequence (sigma in samples), the kernel renormalised at the ends.
Eigen::VectorXd smooth_sequence(const Eigen::VectorXd& x, double sigma) {
  const int n = static_cast<int>(x.size());
  if (!(sigma > 0) || n < 3) return x;
  const int h = static_cast<int>(std::ceil(3 * sigma));
  Eigen::VectorXd kernel(2 * h + 1);
  for (int d = -h; d <= h; ++d) kernel[d + h] = std::exp(-0.5 * d * d / (sigma * sigma));
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    double sum = 0, wsum = 0;
    for (int d = std::max(-h, -i); d <= std::min(h, n - 1 - i); ++d) {
      sum += kernel[d + h] * x[i + d];
      wsum += kernel[d + h];
    }
    y[i] = sum / wsum;
  }
  return y;
}

// d/dz of a sequence sampled at z = i / (n - 1) (central differences, one-sided at the ends).
Eigen::VectorXd phase_derivative(const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size();
  Eigen::VectorXd d(n);
  const double dz = 1.0 / static_cast<double>(n - 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index a = std::max<Eigen::Index>(0, i - 1), b = std::min<Eigen::Index>(n - 1, i + 1);
    d[i] = (x[b] - x[a]) / (static_cast<double>(b - a) * dz);
  }
  return d;
}

constexpr double kTimingSmoothing = 0.02;  // phase_rate's and the speed ratio's Gaussian, as a fraction of the phase
}  // namespace

Eigen::VectorXd phase_rate_from_warps(const std::vector<Eigen::VectorXd>& warps, const std::vector<double>& durations) {
  if (warps.empty() || warps.size() != durations.size()) throw Error("phase_rate_from_warps: one warp and one duration per demonstration");
  const Eigen::Index n = warps[0].size();
  if (n < 2) throw Error("phase_rate_from_warps: a warp needs at least two rows");
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  double mean_duration = 0;
  for (size_t k = 0; k < warps.size(); ++k) {
    if (warps[k].size() != n) throw Error("phase_rate_from_warps: warps of different lengths");
    tau += warps[k] * (durations[k] / static_cast<double>(n - 1));
    mean_duration += durations[k];
  }
  const double N = static_cast<double>(warps.size());
  tau /= N;
  mean_duration /= N;
  if (!(mean_duration > 0)) return Eigen::VectorXd::Zero(n);
  Eigen::VectorXd rate = smooth_sequence(phase_derivative(tau), kTimingSmoothing * static_cast<double>(n - 1));
  // Floored and integrated (trapezoid, as the plan does) to the mean duration; the scaling can take a
  // floored stretch below the floor again, so both are repeated until they agree.
  const double floor = 0.2 * mean_duration;
  for (int it = 0; it < 50; ++it) {
    rate = rate.cwiseMax(floor);
    const double integral = (rate.sum() - 0.5 * (rate[0] + rate[n - 1])) / static_cast<double>(n - 1);
    rate *= mean_duration / integral;
    if (rate.minCoeff() >= floor * (1 - 1e-9)) break;
  }
  return rate;
}

Skill empty_skill(const TaskSpacePool& pool, const LearnOptions& opt) {
  Skill s;
  s.pool = pool;
  s.basis = opt.basis;
  s.precision_config = opt.precision;
  s.timing = opt.timing;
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
  std::vector<Eigen::VectorXd> warps;
  if (opt.align) {
    aligned = align_demonstrations(pool, demos, opt.dtw, &warps);
  } else {
    for (const auto& d : demos) aligned.push_back(resample_rows(d.values, n));
    for (size_t k = 1; k < aligned.size(); ++k) match_quaternion_signs(pool, aligned[0], aligned[k]);
    warps.assign(demos.size(), Eigen::VectorXd::LinSpaced(n, 0.0, n - 1.0));
  }
  std::vector<double> durations;
  for (const auto& d : demos) {
    durations.push_back(d.duration);
    s.demonstrations.push_back(d.id);
  }
  s.duration = std::accumulate(durations.begin(), durations.end(), 0.0) / static_cast<double>(demos.size());
  s.phase_rate = phase_rate_from_warps(warps, durations);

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
    if (opt.covariance == Covariance::shrinkage) s.promps.back().shrinkage = shrinkage_intensity(Wi);
  }
  if (opt.precision.selection == SelectionRule::leave_one_out && N >= 2) s.loo_error = leave_one_out_error(s, W, opt.covariance);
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
  // The adaptive window of a decrease needs the task space's mean trajectory (computed when needed, once).
  Eigen::MatrixXd Phi, mean;
  int mean_of_space = -1;
  auto mean_of = [&](int i) -> const Eigen::MatrixXd& {
    if (Phi.size() == 0) Phi = basis_matrix(s.basis, Eigen::VectorXd::LinSpaced(s.n_points, 0.0, 1.0));
    if (mean_of_space != i) {
      mean = promp_mean(s.promps[i], Phi);
      mean_of_space = i;
    }
    return mean;
  };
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
          auto [a, b] = sign < 0 ? broken_window(ts, times, mean_of(i), c.desired.segment(ts.offset, ts.dim),
                                                 worst_positive(ts, c).value_or(c.desired.segment(ts.offset, ts.dim)), c.t, kp.violation)
                                 : adaptive_window(times, sd.col(i), c.t, kp.prior_std);
          // Each correction speaks for the times nearer to it than to any other correction.
          for (const Correction& o : s.corrections) {
            if (o.t < c.t) a = std::max(a, 0.5 * (o.t + c.t));
            if (o.t > c.t) b = std::min(b, 0.5 * (o.t + c.t));
          }
          if (a > b) continue;  // all of its window is nearer to other corrections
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

std::array<PlannedPath, 2> planned_hand_paths(const TaskSpacePool& pool, const ReproductionPlan& plan, const Scene& scene) {
  std::array<PlannedPath, 2> out;
  const auto& spaces = pool.spaces();
  for (Eigen::Index i = 0; i < plan.y.rows(); ++i) {
    std::array<Eigen::Vector3d, 2> sum{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    std::array<double, 2> weight{0, 0};
    for (size_t k = 0; k < spaces.size(); ++k) {
      const TaskSpace& ts = spaces[k];
      if (ts.kind != TaskKind::position && ts.kind != TaskKind::relative_position) continue;
      const double w = plan.precision(i, static_cast<Eigen::Index>(k));
      if (!(w > 0)) continue;
      Eigen::Vector3d p = plan.y.row(i).segment<3>(ts.offset).transpose();
      if (ts.kind == TaskKind::relative_position) {
        const auto o = scene.find(ts.object);
        if (o == scene.end()) continue;
        p = o->second * p;
      }
      const int h = static_cast<int>(ts.hand);
      sum[h] += w * p;
      weight[h] += w;
    }
    for (int h = 0; h < 2; ++h)
      if (weight[h] > 0) {
        out[h].times.push_back(plan.times[i]);
        out[h].points.push_back(sum[h] / weight[h]);
      }
  }
  return out;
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

Eigen::VectorXd phase_timing(const Skill& s, const Eigen::MatrixXd& dy_dz, const Eigen::MatrixXd& precision,
                             const std::vector<char>& active, const Eigen::MatrixXd& d1) {
  const int n = s.n_points;
  if (s.phase_rate.size() != n || dy_dz.rows() != n || precision.rows() != n || d1.rows() != n)
    throw Error("phase_timing: the skill has no phase rate of its n_points (learn it again)");
  // The skill's speed: the largest |dy/dz| of any hand's mean position (absolute or relative). A tenth
  // of it is added to both speeds: a hand the demonstrations kept still (the left one, here), or a
  // pause, does not stretch the time for a millimetre of difference.
  std::vector<Eigen::VectorXd> mean_speed(s.pool.size());
  double skill_speed = 0;
  for (int i = 0; i < s.pool.size(); ++i) {
    if (!active[i] || concurrent_quantity(s.pool.spaces()[i].kind) != 0) continue;
    mean_speed[i] = promp_mean(s.promps[i], d1).rowwise().norm();
    skill_speed = std::max(skill_speed, mean_speed[i].maxCoeff());
  }
  const double e = 0.1 * skill_speed + 1e-9;
  Eigen::VectorXd num = Eigen::VectorXd::Zero(n), den = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < s.pool.size(); ++i) {
    if (mean_speed[i].size() == 0) continue;
    const TaskSpace& ts = s.pool.spaces()[i];
    const Eigen::VectorXd plan_speed = dy_dz.middleCols(ts.offset, ts.dim).rowwise().norm();
    const Eigen::VectorXd r = (plan_speed.array() + e) / (mean_speed[i].array() + e);
    num += precision.col(i).cwiseProduct(r);
    den += precision.col(i);
  }
  Eigen::VectorXd ratio(n);
  for (int k = 0; k < n; ++k) ratio[k] = den[k] > 1e-9 ? num[k] / den[k] : 1.0;
  ratio = smooth_sequence(ratio, kTimingSmoothing * (n - 1)).cwiseMax(0.5).cwiseMin(4.0);
  return s.phase_rate.cwiseProduct(ratio);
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
  const bool phase = s.timing == Timing::phase && s.phase_rate.size() == n && s.duration > 0;
  ReproductionPlan plan;
  plan.duration = s.duration;
  plan.skill_duration = s.duration;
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
    // In the phase z first; divided by dt/dz below.
    plan.yd.middleCols(ts.offset, ts.dim) = promp_mean(c, d1);
    plan.ydd.middleCols(ts.offset, ts.dim) = promp_mean(c, d2);
  }
  if (!phase) {
    plan.yd /= T;
    plan.ydd /= T * T;
    return plan;
  }
  // Timing::phase: g = dt/dz; t(z) its integral; yd = y_z / g, ydd = y_zz / g^2 - y_z g_z / g^3.
  const Eigen::VectorXd g = phase_timing(s, plan.yd, plan.precision, plan.active, d1);
  const Eigen::VectorXd gz = phase_derivative(g);
  plan.uniform = false;
  plan.times.resize(n);
  plan.times[0] = 0;
  for (int k = 1; k < n; ++k) plan.times[k] = plan.times[k - 1] + 0.5 * (g[k - 1] + g[k]) / (n - 1);
  plan.duration = plan.times[n - 1];
  for (int k = 0; k < n; ++k) {
    plan.ydd.row(k) = plan.ydd.row(k) / (g[k] * g[k]) - plan.yd.row(k) * (gz[k] / (g[k] * g[k] * g[k]));
    plan.yd.row(k) /= g[k];
  }
  return plan;
}

namespace {
// The row and fraction of reproduction time t (0 <= t < duration).
std::pair<int, double> plan_row(const ReproductionPlan& plan, double t) {
  const int n = static_cast<int>(plan.times.size());
  if (plan.uniform) {
    const double s = std::max(0.0, t) / plan.duration * (n - 1);
    const int i0 = std::min(static_cast<int>(s), n - 2);
    return {i0, s - i0};
  }
  const double* b = plan.times.data();
  const int i0 = std::clamp(static_cast<int>(std::upper_bound(b, b + n, std::max(0.0, t)) - b) - 1, 0, n - 2);
  const double span = plan.times[i0 + 1] - plan.times[i0];
  return {i0, span > 0 ? std::clamp((t - plan.times[i0]) / span, 0.0, 1.0) : 0.0};
}
}  // namespace

void targets_at(const ReproductionPlan& plan, double t, ControlTargets& out) {
  const int n = static_cast<int>(plan.times.size());
  if (t >= plan.duration || n < 2) {
    out.y = plan.y.row(n - 1).transpose();
    out.yd.setZero(out.y.size());
    out.ydd.setZero(out.y.size());
    out.precision = plan.precision.row(n - 1).transpose();
    return;
  }
  const auto [i0, f] = plan_row(plan, t);
  out.y = ((1 - f) * plan.y.row(i0) + f * plan.y.row(i0 + 1)).transpose();
  out.yd = ((1 - f) * plan.yd.row(i0) + f * plan.yd.row(i0 + 1)).transpose();
  out.ydd = ((1 - f) * plan.ydd.row(i0) + f * plan.ydd.row(i0 + 1)).transpose();
  out.precision = ((1 - f) * plan.precision.row(i0) + f * plan.precision.row(i0 + 1)).transpose();
}

double skill_time_at(const ReproductionPlan& plan, double t) {
  if (plan.uniform) return std::clamp(t, 0.0, plan.duration);
  const int n = static_cast<int>(plan.times.size());
  if (n < 2 || t >= plan.duration) return plan.skill_duration;
  const auto [i0, f] = plan_row(plan, t);
  return (i0 + f) / (n - 1) * plan.skill_duration;
}

double reproduction_time_at(const ReproductionPlan& plan, double skill_t) {
  if (plan.uniform) return std::clamp(skill_t, 0.0, plan.duration);
  const int n = static_cast<int>(plan.times.size());
  if (n < 2 || !(plan.skill_duration > 0)) return 0.0;
  const double r = std::clamp(skill_t / plan.skill_duration, 0.0, 1.0) * (n - 1);
  const int i0 = std::min(static_cast<int>(r), n - 2);
  const double f = r - i0;
  return (1 - f) * plan.times[i0] + f * plan.times[i0 + 1];
}

}  // namespace lfd
