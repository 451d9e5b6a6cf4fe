#pragma once
// Reproduction of a skill on the rigid-body model alone: the controller drives the model's forward
// dynamics (M qdd = tau - h - D qd, semi-implicit Euler). A physics-free check of learning + control,
// used by the CLI and the tests; the ODE world in sim/ is the real test bed.
#include <functional>

#include <Eigen/Core>

#include "lfd/controller.hpp"
#include "lfd/learn.hpp"

namespace lfd {

struct ModelLoopResult {
  Eigen::MatrixXd q;          // (steps+1) x kNq
  Eigen::VectorXd t;          // (steps+1)
  bool limits_respected = true;
};

/// Integrate from q0 (qd = 0) for `seconds` at the controller's dt; `targets(t, out)` supplies the
/// targets each tick.
[[nodiscard]] ModelLoopResult run_model_loop(const RobotModel& model, const TaskSpacePool& pool, const Scene& scene,
                                             const ControllerConfig& cfg, const Eigen::VectorXd& q0, double seconds,
                                             const std::function<void(double, ControlTargets&)>& targets);

}  // namespace lfd
