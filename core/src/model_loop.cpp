#include "lfd/model_loop.hpp"

#include <Eigen/Cholesky>

namespace lfd {

ModelLoopResult run_model_loop(const RobotModel& model, const TaskSpacePool& pool, const Scene& scene,
                               const ControllerConfig& cfg, const Eigen::VectorXd& q0, double seconds,
                               const std::function<void(double, ControlTargets&)>& targets) {
  Controller ctl(model, pool, cfg);
  ModelData data(model);
  const int steps = static_cast<int>(seconds / cfg.dt);
  ModelLoopResult r;
  r.q.resize(steps + 1, RobotModel::kNq);
  r.t.resize(steps + 1);
  Eigen::VectorXd q = q0, qd = Eigen::VectorXd::Zero(RobotModel::kNq), h, G, damping(RobotModel::kNq);
  for (int i = 0; i < RobotModel::kNq; ++i) damping[i] = model.limits()[i].damping;
  Eigen::MatrixXd M;
  ControlTargets tg;
  r.q.row(0) = q.transpose();
  r.t[0] = 0;
  for (int k = 0; k < steps; ++k) {
    const double t = k * cfg.dt;
    targets(t, tg);
    const ControlOutput& out = ctl.step(q, qd, scene, tg);
    dynamics(model, data, q, qd, M, h);
    gravity(model, data, q, G);
    // The plant: motor torques plus the arms' spring counterbalance, against the rigid-body dynamics.
    const Eigen::VectorXd qdd = M.ldlt().solve(out.tau + cfg.counterbalance * G - h - damping.cwiseProduct(qd));
    qd += cfg.dt * qdd;
    q += cfg.dt * qd;
    for (int i = 0; i < RobotModel::kNq; ++i) {
      const JointLimits& L = model.limits()[i];
      if (q[i] < L.lower - 1e-9 || q[i] > L.upper + 1e-9 || std::abs(qd[i]) > L.velocity * (1 + 1e-4))
        r.limits_respected = false;
    }
    r.q.row(k + 1) = q.transpose();
    r.t[k + 1] = t + cfg.dt;
  }
  return r;
}

}  // namespace lfd
