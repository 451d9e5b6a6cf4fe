// lfd-synthetic: learn the drawing skill from synthetic demonstrations on the PR2 model, apply the
// spoken selection of §6.1, reproduce it for a block position not used in training on the model's
// own dynamics, and print a summary. The main job until lfd-server exists.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include "lfd/cli.hpp"
#include "lfd/config.hpp"
#include "lfd/error.hpp"
#include "lfd/learn.hpp"
#include "lfd/model_loop.hpp"
#include "lfd/realtime.hpp"
#include "lfd/synthetic.hpp"

using namespace lfd;

namespace {
Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}
}  // namespace

int main(int argc, char** argv) {
  lfd::keep_heap_resident();
  int demos = 5;
  unsigned seed = 1;
  std::string urdf = LFD_DEFAULT_URDF, config = LFD_DEFAULT_CONFIG;
  lfd::Options cli("lfd-synthetic", "[options]: learn a skill from synthetic demonstrations of the drawing task, print its figures");
  cli.integer("--demos", &demos, 1, 10, "demonstrations (default 5)")
      .integer("--seed", &seed, 0u, 4294967295u, "seed of the synthetic teacher (default 1)")
      .text("--urdf", &urdf, "FILE", "the robot (default: the project's PR2)")
      .text("--config", &config, "FILE", "the learning config (default core/config/lfd.json)");
  if (const auto code = cli.run(argc, argv)) return *code;
  try {
    const RobotModel model = RobotModel::from_urdf_file(urdf);
    const Config cfg = load_config(config);
    const TaskSpacePool pool = TaskSpacePool::full(cfg.object_names());
    std::mt19937 rng(seed);
    const double table = 0.60, cell = 0.06;
    const Eigen::Isometry3d green = at(0.62, -0.05, table);
    std::vector<Demonstration> demo;
    const double cells[10][2] = {{0.72, -0.20}, {0.66, -0.32}, {0.78, -0.26}, {0.70, -0.14}, {0.74, -0.38},
                                 {0.64, -0.22}, {0.80, -0.16}, {0.68, -0.28}, {0.76, -0.34}, {0.72, -0.10}};
    for (int k = 0; k < demos; ++k) {
      const Eigen::Isometry3d blue = at(cells[k][0], cells[k][1], table);
      const Scene scene = {{"blue_block", blue}, {"green_block", green}};
      const Eigen::Vector3d target = blue.translation() + Eigen::Vector3d(-cell, 0, 0);
      demo.push_back(make_demonstration("demo-" + std::to_string(k + 1), model, pool,
                                        synthetic_drawing_samples(model, scene, target, rng), cfg.n_points));
    }
    const auto t0 = std::chrono::steady_clock::now();
    Skill skill = learn_skill(pool, demo, cfg.learn);
    const double learn_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    set_importance(skill, {"right_hand", TaskKind::position}, Importance::unimportant);
    set_importance(skill, {"green_block", std::nullopt}, Importance::unimportant);
    set_importance(skill, {"blue_block", std::nullopt}, Importance::very_important);

    std::printf("lfd-synthetic: %d demonstrations, %d task spaces (%d values), learned in %.2f ms\n", demos,
                pool.size(), pool.total_dim(), learn_ms);
    std::printf("skill duration %.2f s, %d points, %d basis functions\n", skill.duration, skill.n_points,
                skill.basis.num_basis);
    std::printf("%-44s %-15s %10s %10s\n", "task space", "importance", "mean p", "max p");
    for (int i = 0; i < pool.size(); ++i)
      std::printf("%-44s %-15s %10.2f %10.2f\n", pool.spaces()[i].name.c_str(), importance_name(skill.importance[i]),
                  skill.precision.col(i).mean(), skill.precision.col(i).maxCoeff());

    // Reproduce with the blue block on a position not used in training.
    const Eigen::Isometry3d blue = at(0.70, -0.24, table);
    const Scene scene = {{"blue_block", blue}, {"green_block", green}};
    const Eigen::Vector3d target = blue.translation() + Eigen::Vector3d(-cell, 0, 0);
    const Eigen::VectorXd q0 = synthetic_start_posture();
    ModelData data(model);
    PoolValues pv;
    evaluate(model, data, pool, q0, scene, nullptr, pv, false);
    const ReproductionPlan plan = plan_reproduction(skill, pv.y, pv.available);
    const ModelLoopResult r = run_model_loop(model, pool, scene, cfg.controller, q0, plan.duration + 0.5,
                                             [&](double t, ControlTargets& tg) { targets_at(plan, t, tg); });
    double dmin = 1e9, zmin = 1e9;
    HandKinematics hk;
    for (Eigen::Index k = 0; k < r.q.rows(); k += 10) {
      hand_kinematics(model, data, Hand::right, r.q.row(k).transpose(), hk, false);
      const Eigen::Vector3d p = hk.pose.translation();
      dmin = std::min(dmin, (p - target).norm());
      zmin = std::min(zmin, p.z());
    }
    std::printf("reproduction for a new block position: closest approach to the target %.2f cm, "
                "lowest hand height %.3f m (target %.3f m), joint limits %s\n",
                dmin * 100, zmin, target.z(), r.limits_respected ? "respected" : "VIOLATED");
    return r.limits_respected ? 0 : 1;
  } catch (const Error& e) {
    std::fprintf(stderr, "lfd-synthetic: %s%s%s\n", e.what(), e.accepted().empty() ? "" : "; expected: ",
                 e.accepted().c_str());
    return 1;
  }
}
