#include "lfd/controller.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "lfd/error.hpp"

namespace lfd {

Controller::Controller(const RobotModel& model, const TaskSpacePool& pool, ControllerConfig cfg)
    : model_(model), pool_(pool), cfg_(cfg), data_(model) {
  damping_.resize(RobotModel::kNq);
  for (int i = 0; i < RobotModel::kNq; ++i) damping_[i] = model.limits()[i].damping;
  out_.qdd.setZero(RobotModel::kNq);
  out_.tau.setZero(RobotModel::kNq);
}

void Controller::acceleration_bounds(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::VectorXd& lo,
                                     Eigen::VectorXd& hi) const {
  const int n = RobotModel::kNq;
  lo.resize(n);
  hi.resize(n);
  const double dt = cfg_.dt;
  for (int i = 0; i < n; ++i) {
    const JointLimits& L = model_.limits()[i];
    double vhi = L.velocity, vlo = -L.velocity;
    if (!L.continuous) {
      // Largest next velocity that still allows stopping before the limit (or moves back inside it).
      const double du = (L.upper - cfg_.limit_margin) - q[i];
      const double dl = (L.lower + cfg_.limit_margin) - q[i];
      vhi = std::min(vhi, du > 0 ? std::min(std::sqrt(2 * cfg_.brake_accel * du), du / dt) : du / dt);
      vlo = std::max(vlo, dl < 0 ? -std::min(std::sqrt(-2 * cfg_.brake_accel * dl), -dl / dt) : dl / dt);
      if (vlo > vhi) vlo = vhi = 0.5 * (vlo + vhi);  // only outside both margins at once: aim inside
    }
    const double lo_safe = (vlo - qd[i]) / dt, hi_safe = (vhi - qd[i]) / dt;
    lo[i] = std::max(-cfg_.max_accel, lo_safe);
    hi[i] = std::min(cfg_.max_accel, hi_safe);
    // Safety beats the acceleration cap: brake (or recover) with what the limits demand.
    if (hi_safe < -cfg_.max_accel) lo[i] = hi[i] = hi_safe;
    if (lo_safe > cfg_.max_accel) lo[i] = hi[i] = lo_safe;
  }
}

// Constraint k of the bounded problem, 4 per joint i = k / 4: qdd_i >= lo_i, qdd_i <= hi_i,
// (M qdd + h)_i >= -effort_i, (M qdd + h)_i <= effort_i. Written as g_k^T qdd <= r_k: g_k is -e_i, e_i,
// -M_i or M_i (M_i: row i of the mass matrix), so g_k^T v is read off v or M v, computed once for all 64.
double Controller::bound(int k) const {
  const int i = k / 4, type = k % 4;
  const double e = model_.limits()[i].effort;
  return type == 0 ? -lo_[i] : type == 1 ? hi_[i] : type == 2 ? e + h_[i] : e - h_[i];
}
namespace {
double row_dot(int k, const Controller::VecN& v, const Controller::VecN& Mv) {
  const int i = k / 4, type = k % 4;
  return type == 0 ? -v[i] : type == 1 ? v[i] : type == 2 ? -Mv[i] : Mv[i];
}
}  // namespace
void Controller::constraint_row(int k, Eigen::Ref<VecN> g) const {
  const int i = k / 4, type = k % 4;
  if (type < 2) {
    g.setZero();
    g[i] = type == 0 ? -1.0 : 1.0;
  } else {
    g = M_.row(i).transpose();
    if (type == 2) g = -g;
  }
}

// Primal active-set method (Nocedal & Wright, Algorithm 16.3) for min 1/2 x^T Q x - c^T x subject to
// the bounds k with use[k]: from the feasible x, step toward the minimum of the active bounds' equality
// problem, stop at the first bound in the way and add it, drop a bound whose multiplier turns negative.
// Every iterate stays feasible, so the fixed step budget can only cost optimality, never safety.
// The equality problem [Q G^T; G 0] [x; l] = [c; r] of the m active bounds G is solved through Q's
// Cholesky factor L (once per problem): l = S^-1 (G Q^-1 c - r) with S = W^T W, W = L^-1 G^T, and
// x = Q^-1 c - L^-T W l; an active bound that depends on the others (S singular) is dropped, as the
// KKT system's residual shows.
void Controller::active_set_qp(const MatN& Q, const Eigen::LLT<MatN>& chol, const VecN& c, const std::vector<char>& use, VecN& x) {
  const int n = RobotModel::kNq;
  const VecN x0 = chol.solve(c);
  VecN Mx = M_ * x;
  active_.clear();
  for (int k = 0; k < 4 * n; ++k) {
    if (!use[k]) continue;
    const double r = bound(k);
    if (std::abs(r - row_dot(k, x, Mx)) < 1e-12 * (1 + std::abs(r)) && static_cast<int>(active_.size()) < n) active_.push_back(k);
  }
  using Cols = Eigen::Matrix<double, RobotModel::kNq, Eigen::Dynamic, Eigen::ColMajor, RobotModel::kNq, RobotModel::kNq>;
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, RobotModel::kNq, RobotModel::kNq>;
  using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, RobotModel::kNq, 1>;
  Cols G, W;
  Small S;
  SmallVec r, l;
  for (int iter = 0; iter < 8 * n; ++iter) {
    const int m = static_cast<int>(active_.size());
    G.resize(n, m);
    r.resize(m);
    for (int a = 0; a < m; ++a) {
      constraint_row(active_[a], G.col(a));
      r[a] = bound(active_[a]);
    }
    VecN sol = x0;
    l.resize(m);
    if (m > 0) {
      W = chol.matrixL().solve(G);
      S.noalias() = W.transpose() * W;
      l = S.ldlt().solve(G.transpose() * x0 - r);
      sol.noalias() -= chol.matrixU().solve(W * l);
    }
    // The KKT system's residual, relative to its right-hand side (as a factorisation of it would be judged).
    const double residual = std::sqrt((Q * sol + G * l - c).squaredNorm() + (G.transpose() * sol - r).squaredNorm());
    if (!sol.allFinite() || !l.allFinite() || residual > 1e-8 * (1 + std::sqrt(c.squaredNorm() + r.squaredNorm()))) {
      active_.pop_back();  // degenerate vertex: the last bound depends on the others
      continue;
    }
    const VecN p = sol - x;
    if (p.norm() < 1e-12 * (1 + x.norm())) {
      if (m == 0) return;
      Eigen::Index j;
      if (l.minCoeff(&j) >= -1e-9) return;  // KKT point: optimal
      active_.erase(active_.begin() + j);
      continue;
    }
    const VecN Mp = M_ * p;
    double alpha = 1.0;
    int blocking = -1;
    for (int k = 0; k < 4 * n; ++k) {
      if (!use[k] || std::find(active_.begin(), active_.end(), k) != active_.end()) continue;
      const double gp = row_dot(k, p, Mp);
      if (gp <= 1e-15) continue;
      const double a = std::max(0.0, (bound(k) - row_dot(k, x, Mx)) / gp);
      if (a < alpha) {
        alpha = a;
        blocking = k;
      }
    }
    x += alpha * p;
    Mx.noalias() = M_ * x;
    if (blocking < 0) continue;
    if (static_cast<int>(active_.size()) >= n) return;
    active_.push_back(blocking);
  }
}

// The bounded problem: min 1/2 x^T A x - b^T x over accelerations x subject to the acceleration box
// and the torque limits. Phase 1 finds a start that meets both: zero motor torque (x = -M^-1 h) meets
// the torque limits; from there the torque-limited point closest to the box is found by the same
// method; it lies in the box unless no acceleration satisfies every bound (braking that needs more
// torque than the motors have), and then it is the output: the torques stay within their limits and
// the accelerations are as close to the bounds as the motors allow.
void Controller::solve_bounded() {
  const int n = RobotModel::kNq;
  auto feasible = [&](const VecN& v, int first_type) {
    const VecN Mv = M_ * v;
    for (int k = 0; k < 4 * n; ++k) {
      if (k % 4 < first_type) continue;
      const double r = bound(k);
      if (row_dot(k, v, Mv) - r > 1e-9 * (1 + std::abs(r))) return false;
    }
    return true;
  };
  out_.qdd = A_.ldlt().solve(b_);
  active_.clear();
  if (feasible(out_.qdd, 0)) return;
  std::vector<char> all(4 * n, 1), torque(4 * n, 0);
  for (int k = 0; k < 4 * n; ++k) torque[k] = k % 4 >= 2;
  VecN start = VecN::Zero().cwiseMax(lo_).cwiseMin(hi_);
  if (!feasible(start, 0)) {
    const VecN target = start;
    start = M_.ldlt().solve(-h_);
    // Phase 1: min 1/2 |x - target|^2 under the torque limits; the box is reached when it can be.
    const MatN I = MatN::Identity();
    active_set_qp(I, Eigen::LLT<MatN>(I), target, torque, start);
    if (!feasible(start, 0)) {
      out_.qdd = start;
      return;
    }
  }
  VecN x = start;
  const MatN A = A_;
  active_set_qp(A, Eigen::LLT<MatN>(A), b_, all, x);
  out_.qdd = x;
}

const ControlOutput& Controller::step(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Scene& scene,
                                      const ControlTargets& tg) {
  const int n = RobotModel::kNq, D = pool_.total_dim();
  if (q.size() != n || qd.size() != n) throw Error("controller: q and qd must have 16 entries", "q, qd of size 16");
  if (tg.y.size() != D || tg.yd.size() != D || tg.ydd.size() != D || tg.precision.size() != pool_.size())
    throw Error("controller: targets do not match the task-space pool",
                std::to_string(D) + " values per target and " + std::to_string(pool_.size()) + " precisions");

  evaluate(model_, data_, pool_, q, scene, &tg.y, now_, true);
  // Jdot qd by a directional difference of the Jacobian along qd.
  const double speed = qd.cwiseAbs().maxCoeff();
  Eigen::VectorXd jdot_qd = Eigen::VectorXd::Zero(D);
  if (speed > 1e-9) {
    const double eps = 1e-6 / speed;
    evaluate(model_, data_, pool_, q + eps * qd, scene, &tg.y, ahead_, true);
    jdot_qd = (ahead_.J - now_.J) * qd / eps;
  }
  dynamics(model_, data_, q, qd, M_, h_);
  h_ += damping_.cwiseProduct(qd);
  // From here on h_ is what the motors must supply beyond M qdd: the counterbalance carries c G.
  if (cfg_.counterbalance != 0) {
    gravity(model_, data_, q, g_);
    h_ -= cfg_.counterbalance * g_;
  }

  A_ = cfg_.regulariser * M_;
  b_ = A_ * (-cfg_.joint_damping * qd);
  Jw_.setZero(D, n);
  a_.setZero(D);
  for (int i = 0; i < pool_.size(); ++i) {
    const TaskSpace& ts = pool_.spaces()[i];
    const double p = tg.precision[i];
    if (!(p > 0) || !now_.available[i]) continue;
    const auto J = now_.J.middleRows(ts.offset, ts.dim);
    const Eigen::VectorXd e = tg.y.segment(ts.offset, ts.dim) - now_.y.segment(ts.offset, ts.dim);
    const Eigen::VectorXd ed = tg.yd.segment(ts.offset, ts.dim) - J * qd;
    const double s = std::sqrt(p);
    Jw_.middleRows(ts.offset, ts.dim) = s * J;
    a_.segment(ts.offset, ts.dim) =
        s * (tg.ydd.segment(ts.offset, ts.dim) + cfg_.kp * e + cfg_.kd * ed - jdot_qd.segment(ts.offset, ts.dim));
  }
  A_.noalias() += Jw_.transpose() * Jw_;
  b_.noalias() += Jw_.transpose() * a_;

  acceleration_bounds(q, qd, lo_, hi_);
  solve_bounded();
  out_.tau = M_ * out_.qdd + h_;
  int limited = static_cast<int>(active_.size());
  for (int i = 0; i < n; ++i) {
    const double e = model_.limits()[i].effort;
    if (std::abs(out_.tau[i]) > e * (1 + 1e-9)) {
      // Only when the bounds cannot all hold (e.g. braking needs more torque than the motor has).
      out_.tau[i] = std::clamp(out_.tau[i], -e, e);
      ++limited;
    }
  }
  out_.limited = limited;
  return out_;
}

}  // namespace lfd
