#include "lfd/synthetic.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "lfd/error.hpp"

namespace lfd {

Eigen::VectorXd synthetic_start_posture() {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(RobotModel::kNq);
  // Right arm out to the side, elbow bent, gripper pointing forward-down; left arm tucked-ish.
  q.segment<7>(0) << -0.9, 0.8, -0.3, -1.2, 0.0, -1.0, 0.0;
  q.segment<7>(7) << 1.2, -0.2, 0.5, -1.8, 0.0, -0.5, 0.0;  // raised to the left, clear of the table
  q[14] = 0.01;
  q[15] = 0.01;
  return q;
}

Eigen::VectorXd solve_position_ik(const RobotModel& model, ModelData& data, Hand h, const Eigen::Vector3d& target,
                                  const Eigen::VectorXd& q_seed, double tolerance) {
  Eigen::VectorXd q = q_seed;
  const int off = RobotModel::arm_offset(h);
  HandKinematics hk;
  double err = 0;
  for (int it = 0; it < 500; ++it) {
    hand_kinematics(model, data, h, q, hk, true);
    const Eigen::Vector3d e = target - hk.pose.translation();
    err = e.norm();
    if (err < tolerance) return q;
    const Eigen::Matrix<double, 3, 7> J = hk.jacobian.topRows<3>();
    const double lambda = 0.01;
    const Eigen::Matrix3d JJt = J * J.transpose() + lambda * lambda * Eigen::Matrix3d::Identity();
    Eigen::Matrix<double, 7, 1> dq = J.transpose() * JJt.ldlt().solve(e);
    // Null-space pull toward the seed keeps the posture close to where it started.
    const Eigen::Matrix<double, 7, 7> Nproj =
        Eigen::Matrix<double, 7, 7>::Identity() - J.transpose() * JJt.ldlt().solve(J);
    dq += 0.05 * Nproj * (q_seed.segment<7>(off) - q.segment<7>(off));
    const double n = dq.norm();
    if (n > 0.2) dq *= 0.2 / n;
    for (int i = 0; i < 7; ++i) {
      const JointLimits& L = model.limits()[off + i];
      q[off + i] = std::clamp(q[off + i] + dq[i], L.lower + 1e-3, L.upper - 1e-3);
    }
  }
  throw Error("IK did not reach the target (" + std::to_string(target.x()) + ", " + std::to_string(target.y()) + ", " +
                  std::to_string(target.z()) + "): " + std::to_string(err * 1000) + " mm left",
              "a target within the arm's reach");
}

namespace {
double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}
}  // namespace

std::vector<Sample> synthetic_drawing_samples(const RobotModel& model, const Scene& objects, const Eigen::Vector3d& target,
                                              std::mt19937& rng, const SyntheticOptions& opt) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ModelData data(model);
  const Eigen::VectorXd q0 = synthetic_start_posture();
  auto jitter = [&]() -> Eigen::Vector3d { return Eigen::Vector3d(u(rng), u(rng), u(rng)) * opt.path_jitter; };
  const Eigen::Vector3d above = target + Eigen::Vector3d(0, 0, opt.approach_height);
  const Eigen::VectorXd qa = solve_position_ik(model, data, Hand::right, above + jitter(), q0);
  const Eigen::VectorXd qd = solve_position_ik(model, data, Hand::right, target + Eigen::Vector3d(u(rng), u(rng), 0) * opt.path_jitter, qa);
  const Eigen::VectorXd qb = solve_position_ik(model, data, Hand::right, above + jitter(), qd);
  const std::vector<Eigen::VectorXd> way = {q0, qa, qd, qb, q0};
  const double base[] = {1.6, 0.9, 0.9, 1.6};
  std::vector<double> seg;
  for (double b : base) seg.push_back(b * (1.0 + opt.timing_jitter * u(rng)));
  double total = 0;
  for (double s : seg) total += s;
  std::vector<Sample> out;
  const int n = static_cast<int>(std::floor(total * opt.rate)) + 1;
  for (int k = 0; k < n; ++k) {
    const double t = k / opt.rate;
    double acc = 0;
    size_t i = 0;
    while (i + 1 < seg.size() && t > acc + seg[i]) acc += seg[i++];
    const double s = min_jerk((t - acc) / seg[i]);
    Sample smp;
    smp.t = t;
    smp.q = (1 - s) * way[i] + s * way[i + 1];
    smp.objects = objects;
    out.push_back(std::move(smp));
  }
  return out;
}

}  // namespace lfd
