#pragma once
// Synthetic kinesthetic demonstrations from the robot model alone (no physics): the right hand moves
// from its start pose above a target, down to it, up and back, with seeded variation of timing and
// path. Used by the lfd-synthetic CLI, the benchmarks and the tests; the physical teacher lives in sim/.
#include <random>
#include <vector>

#include <Eigen/Core>

#include "lfd/demonstration.hpp"
#include "lfd/robot_model.hpp"

namespace lfd {

/// Damped least-squares position IK for one hand, from q_seed (kNq), within the joint limits.
/// Returns q (kNq); throws lfd::Error when the target is not reached within `tolerance` metres.
[[nodiscard]] Eigen::VectorXd solve_position_ik(const RobotModel& model, ModelData& data, Hand h,
                                                const Eigen::Vector3d& target, const Eigen::VectorXd& q_seed,
                                                double tolerance = 1e-4);

/// A start posture of both arms with the right hand beside the table, to the robot's right.
[[nodiscard]] Eigen::VectorXd synthetic_start_posture();

struct SyntheticOptions {
  double rate = 100.0;          // Hz
  double timing_jitter = 0.2;   // relative, uniform +-
  double path_jitter = 0.003;   // m, uniform +- per waypoint and axis
  double approach_height = 0.08;
};

/// Samples of one "draw a point at target" demonstration with the given object poses.
[[nodiscard]] std::vector<Sample> synthetic_drawing_samples(const RobotModel& model, const Scene& objects,
                                                            const Eigen::Vector3d& target, std::mt19937& rng,
                                                            const SyntheticOptions& opt = {});

}  // namespace lfd
