// lfd-bench: Google Benchmark figures for the core (DESIGN §7). Run with --benchmark_format=json.
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>

#include <benchmark/benchmark.h>
#ifdef LFD_HAVE_MUJOCO
#include <mujoco/mujoco.h>
#endif

#include "lfd/config.hpp"
#include "lfd/controller.hpp"
#include "lfd/learn.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/guard.hpp"
#include "lfd/demonstration.hpp"
#include "lfd/sim/experiment.hpp"
#include "lfd/sim/teacher.hpp"
#include "lfd/sim/world.hpp"
#include "lfd/synthetic.hpp"

using namespace lfd;

namespace {

const RobotModel& model() {
  static const RobotModel m = RobotModel::from_urdf_file(LFD_DEFAULT_URDF);
  return m;
}

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// Ten synthetic drawing demonstrations, resampled to 1000 points, with the full pool of both hands
// and two objects (40 task-space values per sample).
const std::vector<Demonstration>& demos() {
  static const std::vector<Demonstration> d = [] {
    const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
    const double cells[10][2] = {{0.72, -0.20}, {0.66, -0.32}, {0.78, -0.26}, {0.70, -0.14}, {0.74, -0.38},
                                 {0.64, -0.22}, {0.80, -0.16}, {0.68, -0.28}, {0.76, -0.34}, {0.72, -0.10}};
    std::mt19937 rng(42);
    std::vector<Demonstration> v;
    for (int k = 0; k < 10; ++k) {
      const Scene s = {{"blue_block", at(cells[k][0], cells[k][1], 0.6)}, {"green_block", at(0.62, -0.05, 0.6)}};
      const Eigen::Vector3d target = s.at("blue_block").translation() + Eigen::Vector3d(-0.06, 0, 0);
      v.push_back(make_demonstration("demo-" + std::to_string(k), model(), pool,
                                     synthetic_drawing_samples(model(), s, target, rng), 1000));
    }
    return v;
  }();
  return d;
}

void BM_LearnSkill(benchmark::State& state) {
  const Config cfg = load_config();
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  const auto& d = demos();
  for (auto _ : state) {
    Skill s = learn_skill(pool, d, cfg.learn);
    benchmark::DoNotOptimize(s.precision.data());
  }
  state.counters["demos"] = static_cast<double>(d.size());
  state.counters["samples"] = static_cast<double>(d[0].values.rows());
  state.counters["task_values"] = static_cast<double>(pool.total_dim());
}
BENCHMARK(BM_LearnSkill)->Unit(benchmark::kMillisecond);

// What a spoken label ("the blue block is very important") or a new sigma_max costs the thread that
// applies it: the precision of a learned skill recomputed (eq. 4.1, 4.2, 4.3).
void BM_UpdatePrecision(benchmark::State& state) {
  const Config cfg = load_config();
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  Skill s = learn_skill(pool, demos(), cfg.learn);
  for (auto _ : state) {
    update_precision(s);
    benchmark::DoNotOptimize(s.precision.data());
  }
}
BENCHMARK(BM_UpdatePrecision)->Unit(benchmark::kMillisecond);

void BM_ControllerTick(benchmark::State& state) {
  const Config cfg = load_config();
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  const Skill skill = learn_skill(pool, demos(), cfg.learn);
  const Scene scene = {{"blue_block", at(0.70, -0.24, 0.6)}, {"green_block", at(0.62, -0.05, 0.6)}};
  ModelData data(model());
  PoolValues pv;
  Eigen::VectorXd q = synthetic_start_posture(), qd = Eigen::VectorXd::Constant(RobotModel::kNq, 0.1);
  evaluate(model(), data, pool, q, scene, nullptr, pv, false);
  const ReproductionPlan plan = plan_reproduction(skill, pv.y, pv.available);
  Controller ctl(model(), pool, cfg.controller);
  ControlTargets tg;
  double t = 0;
  for (auto _ : state) {
    targets_at(plan, t, tg);
    const ControlOutput& out = ctl.step(q, qd, scene, tg);
    benchmark::DoNotOptimize(out.tau.data());
    t += 0.001;
    if (t > plan.duration) t = 0;
  }
  state.counters["task_spaces"] = pool.size();
}
BENCHMARK(BM_ControllerTick)->Unit(benchmark::kMicrosecond);

void BM_Dtw1000(benchmark::State& state) {
  const auto& d = demos();
  const Eigen::MatrixXd a = d[0].values.transpose(), b = d[1].values.transpose();
  const DtwOptions opt{0.0, static_cast<int>(state.range(0))};
  for (auto _ : state) {
    Eigen::VectorXd w = dtw_warp(a, b, opt);
    benchmark::DoNotOptimize(w.data());
  }
}
BENCHMARK(BM_Dtw1000)->Arg(250)->Arg(0)->Unit(benchmark::kMillisecond);

// The ODE world with both arms: physics alone, and physics with the controller (full pool, a learned
// skill being reproduced). rt_factor = simulated seconds per wall-clock second on one core.
void BM_WorldStep(benchmark::State& state) {
  lfd::sim::World w(model());
  w.reset(lfd::sim::posture_for_tip(w, lfd::sim::teacher_start_tip(w)));
  for (auto _ : state) w.step();
  state.counters["rt_factor"] = benchmark::Counter(static_cast<double>(state.iterations()) * w.options().dt, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WorldStep)->Unit(benchmark::kMicrosecond);

#ifdef LFD_HAVE_MUJOCO
// The peer (issue 16): MuJoCo 2.2 loading the same URDF (core/urdf/pr2.urdf: primitives, the same
// inertias and joint limits), stepped at the same 1 kHz from the same posture, its arms under the same
// torques as the ODE world's (gravity carried, as the counterbalance does: each step applies the bias
// forces of the step before; no motor torque). contacts: MuJoCo's default collisions (the robot's own
// geoms; the ODE world has the table, paper and blocks too), or none (mjDSBL_CONTACT).
void BM_MujocoStep(benchmark::State& state) {
  char error[1000] = "";
  mjModel* m = mj_loadXML(LFD_DEFAULT_URDF, nullptr, error, sizeof error);
  if (!m) {
    state.SkipWithError(error);
    return;
  }
  m->opt.timestep = 0.001;
  if (state.range(0) == 0) m->opt.disableflags |= mjDSBL_CONTACT;
  mjData* d = mj_makeData(m);
  lfd::sim::World w(model());
  const Eigen::VectorXd q = lfd::sim::posture_for_tip(w, lfd::sim::teacher_start_tip(w));
  int set = 0;
  for (int i = 0; i < RobotModel::kNq; ++i) {
    const int j = mj_name2id(m, mjOBJ_JOINT, model().joint_names()[i].c_str());
    if (j < 0) continue;
    d->qpos[m->jnt_qposadr[j]] = q[i];
    ++set;
  }
  mj_forward(m, d);
  for (auto _ : state) {
    mju_copy(d->qfrc_applied, d->qfrc_bias, m->nv);
    mj_step(m, d);
  }
  state.counters["rt_factor"] = benchmark::Counter(static_cast<double>(state.iterations()) * m->opt.timestep, benchmark::Counter::kIsRate);
  state.counters["joints_set"] = set;
  state.counters["dofs"] = m->nv;
  mj_deleteData(d);
  mj_deleteModel(m);
}
BENCHMARK(BM_MujocoStep)->ArgName("contacts")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);
#endif

void BM_WorldStepUnderControl(benchmark::State& state) {
  const Config cfg = load_config();
  const TaskSpacePool pool = TaskSpacePool::full({"blue_block", "green_block"});
  lfd::sim::World w(model());
  // The drawing skill from three of the simulated teacher's demonstrations (blue block on (4,1), (2,3), (5,3)).
  std::vector<Demonstration> taught;
  const int cells[3][2] = {{4, 1}, {2, 3}, {5, 3}};
  for (int k = 0; k < 3; ++k) {
    w.place_block("blue_block", cells[k][0], cells[k][1]);
    std::mt19937 rng(k + 1);
    const auto target = w.target_cell().value();
    const auto samples = lfd::sim::teacher_demonstration(w, w.paper().cell_center(target[0], target[1]), rng, w.objects());
    taught.push_back(make_demonstration(std::string("d").append(std::to_string(k)), model(), pool, samples, 1000));
  }
  const Skill skill = learn_skill(pool, taught, cfg.learn);
  w.place_block("blue_block", 2, 2);
  w.reset(lfd::sim::posture_for_tip(w, lfd::sim::teacher_start_tip(w)));
  const Scene scene = w.objects();
  ModelData data(model());
  data.set_torso(w.options().torso);
  PoolValues pv;
  evaluate(model(), data, pool, w.q(), scene, nullptr, pv, false);
  const ReproductionPlan plan = plan_reproduction(skill, pv.y, pv.available);
  Controller ctl(model(), pool, cfg.controller);
  ctl.set_torso(w.options().torso);
  ControlTargets tg;
  double t = 0;
  for (auto _ : state) {
    targets_at(plan, t, tg);
    w.set_torques(ctl.step(w.q(), w.qd(), scene, tg).tau);
    w.step();
    t += w.options().dt;
    if (t > plan.duration) {  // start the reproduction again from the start pose
      w.reset(lfd::sim::posture_for_tip(w, lfd::sim::teacher_start_tip(w)));
      t = 0;
    }
  }
  state.counters["rt_factor"] = benchmark::Counter(static_cast<double>(state.iterations()) * w.options().dt, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WorldStepUnderControl)->Unit(benchmark::kMicrosecond);

// The server's token comparison takes the same time wherever the first wrong byte is (argument: its
// position in the 64-character token; 64: the right token): no timing side channel to guess it by.
void BM_TokenCompare(benchmark::State& state) {
  const std::string token(64, 'a');
  std::string guess = token;
  if (state.range(0) < 64) guess[static_cast<size_t>(state.range(0))] = 'b';
  for (auto _ : state) {
    benchmark::DoNotOptimize(guess.data());
    benchmark::DoNotOptimize(server::token_equal(token, guess));
  }
}
BENCHMARK(BM_TokenCompare)->Arg(0)->Arg(32)->Arg(63)->Arg(64)->Unit(benchmark::kNanosecond);

}  // namespace

int main(int argc, char** argv) {
  // As the control programs do; LFD_DEFAULT_MALLOC=1 measures glibc's defaults instead.
  const char* env = std::getenv("LFD_DEFAULT_MALLOC");
  if (!(env && std::string(env) == "1")) lfd::keep_heap_resident();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
