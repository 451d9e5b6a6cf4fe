#include "lfd/controller.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/LU>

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
// (M qdd + h)_i >= -effort_i, (M qdd + h)_i <= effort_i. Written as g^T qdd <= r.
void Controller::constraint(int k, Eigen::VectorXd& g, double& r) const {
  const int i = k / 4, type = k % 4;
  const double e = model_.limits()[i].effort;
  if (type < 2) {
    g.setZero(RobotModel::kNq);
    g[i] = type == 0 ? -1.0 : 1.0;
    r = type == 0 ? -lo_[i] : hi_[i];
  } else {
    g = M_.row(i).transpose();
    if (type == 2) g = -g;
    r = type == 2 ? e + h_[i] : e - h_[i];
  }
}

// Primal active-set method (Nocedal & Wright, Algorithm 16.3) for min 1/2 x^T Q x - c^T x subject to
// the bounds k with use[k]: from the feasible x, step toward the minimum of the active bounds' equality
// problem, stop at the first bound in the way and add it, drop a bound whose multiplier turns negative.
// Every iterate stays feasible, so the fixed step budget can only cost optimality, never safety.
void Controller::active_set_qp(const Eigen::MatrixXd& Q, const Eigen::VectorXd& c, const std::vector<char>& use,
                               Eigen::VectorXd& x) {
  const int n = RobotModel::kNq;
  Eigen::VectorXd g(n);
  double r;
  active_.clear();
  for (int k = 0; k < 4 * n; ++k) {
    if (!use[k]) continue;
    constraint(k, g, r);
    if (std::abs(r - g.dot(x)) < 1e-12 * (1 + std::abs(r)) && static_cast<int>(active_.size()) < n) active_.push_back(k);
  }
  for (int iter = 0; iter < 8 * n; ++iter) {
    const int m = static_cast<int>(active_.size());
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
    Eigen::VectorXd rhs(n + m);
    K.topLeftCorner(n, n) = Q;
    rhs.head(n) = c;
    for (int a = 0; a < m; ++a) {
      constraint(active_[a], g, r);
      K.block(0, n + a, n, 1) = g;
      K.block(n + a, 0, 1, n) = g.transpose();
      rhs[n + a] = r;
    }
    const Eigen::VectorXd sol = Eigen::PartialPivLU<Eigen::MatrixXd>(K).solve(rhs);
    if (!sol.allFinite() || (K * sol - rhs).norm() > 1e-8 * (1 + rhs.norm())) {
      active_.pop_back();  // degenerate vertex: the last bound depends on the others
      continue;
    }
    const Eigen::VectorXd p = sol.head(n) - x;
    if (p.norm() < 1e-12 * (1 + x.norm())) {
      if (m == 0) return;
      Eigen::Index j;
      if (sol.tail(m).minCoeff(&j) >= -1e-9) return;  // KKT point: optimal
      active_.erase(active_.begin() + j);
      continue;
    }
    double alpha = 1.0;
    int blocking = -1;
    for (int k = 0; k < 4 * n; ++k) {
      if (!use[k] || std::find(active_.begin(), active_.end(), k) != active_.end()) continue;
      constraint(k, g, r);
      const double gp = g.dot(p);
      if (gp <= 1e-15) continue;
      const double a = std::max(0.0, (r - g.dot(x)) / gp);
      if (a < alpha) {
        alpha = a;
        blocking = k;
      }
    }
    x += alpha * p;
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
  Eigen::VectorXd& x = out_.qdd;
  Eigen::VectorXd g(n);
  double r;
  auto feasible = [&](const Eigen::VectorXd& v, int first_type) {
    for (int k = 0; k < 4 * n; ++k) {
      if (k % 4 < first_type) continue;
      constraint(k, g, r);
      if (g.dot(v) - r > 1e-9 * (1 + std::abs(r))) return false;
    }
    return true;
  };
  x = A_.ldlt().solve(b_);
  active_.clear();
  if (feasible(x, 0)) return;
  std::vector<char> all(4 * n, 1), torque(4 * n, 0);
  for (int k = 0; k < 4 * n; ++k) torque[k] = k % 4 >= 2;
  Eigen::VectorXd start = Eigen::VectorXd::Zero(n).cwiseMax(lo_).cwiseMin(hi_);
  if (!feasible(start, 0)) {
    const Eigen::VectorXd target = start;
    start = M_.ldlt().solve(-h_);
    // Phase 1: min 1/2 |x - target|^2 under the torque limits; the box is reached when it can be.
    active_set_qp(Eigen::MatrixXd::Identity(n, n), target, torque, start);
    if (!feasible(start, 0)) {
      x = start;
      return;
    }
  }
  x = start;
  active_set_qp(A_, b_, all, x);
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
