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
    lo[i] = (vlo - qd[i]) / dt;
    hi[i] = (vhi - qd[i]) / dt;
  }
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
  Eigen::VectorXd& qdd = out_.qdd;
  qdd = A_.ldlt().solve(b_);
  // Bounded least squares: clamp violators, hold them fixed and solve again for the free joints.
  std::vector<char> fixed(n, 0);
  for (int iter = 0; iter < 4; ++iter) {
    bool changed = false;
    for (int i = 0; i < n; ++i)
      if (!fixed[i] && (qdd[i] < lo_[i] || qdd[i] > hi_[i])) {
        qdd[i] = std::clamp(qdd[i], lo_[i], hi_[i]);
        fixed[i] = 1;
        changed = true;
      }
    if (!changed) break;
    std::vector<int> free;
    for (int i = 0; i < n; ++i)
      if (!fixed[i]) free.push_back(i);
    if (free.empty()) break;
    const int f = static_cast<int>(free.size());
    Eigen::MatrixXd Af(f, f);
    Eigen::VectorXd bf(f);
    for (int r = 0; r < f; ++r) {
      bf[r] = b_[free[r]];
      for (int c = 0; c < n; ++c)
        if (fixed[c]) bf[r] -= A_(free[r], c) * qdd[c];
      for (int c = 0; c < f; ++c) Af(r, c) = A_(free[r], free[c]);
    }
    const Eigen::VectorXd x = Af.ldlt().solve(bf);
    for (int r = 0; r < f; ++r) qdd[free[r]] = x[r];
  }
  int limited = 0;
  for (int i = 0; i < n; ++i) {
    qdd[i] = std::clamp(qdd[i], lo_[i], hi_[i]);
    limited += fixed[i];
  }
  out_.tau = M_ * qdd + h_;
  for (int i = 0; i < n; ++i) {
    const double e = model_.limits()[i].effort;
    if (std::abs(out_.tau[i]) > e) {
      out_.tau[i] = std::clamp(out_.tau[i], -e, e);
      if (!fixed[i]) ++limited;
    }
  }
  out_.limited = limited;
  return out_;
}

}  // namespace lfd
