#pragma once
// Shared test fixture: the project's PR2 model, a two-block scene and random configurations.
#include <random>

#include <gtest/gtest.h>

#include "lfd/robot_model.hpp"
#include "lfd/task_space.hpp"

namespace lfd::test {

inline const RobotModel& pr2() {
  static const RobotModel m = RobotModel::from_urdf_file(LFD_DEFAULT_URDF);
  return m;
}

inline Eigen::Isometry3d pose(double x, double y, double z, double yaw = 0.0, double roll = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

inline Scene two_blocks() {
  return {{"blue_block", pose(0.70, -0.20, 0.60, 0.3, 0.1)}, {"green_block", pose(0.62, -0.05, 0.60, -0.7)}};
}

/// A random configuration well inside the joint limits.
inline Eigen::VectorXd random_q(std::mt19937& rng) {
  const RobotModel& m = pr2();
  Eigen::VectorXd q(RobotModel::kNq);
  for (int i = 0; i < RobotModel::kNq; ++i) {
    const JointLimits& L = m.limits()[i];
    const double lo = L.continuous ? -3.0 : L.lower, hi = L.continuous ? 3.0 : L.upper;
    std::uniform_real_distribution<double> u(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo));
    q[i] = u(rng);
  }
  return q;
}

}  // namespace lfd::test
