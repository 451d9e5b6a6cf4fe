#include "lfd/sim/experiment.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "lfd/command.hpp"
#include "lfd/error.hpp"
#include "lfd/names.hpp"
#include "lfd/sim/thesis_results.hpp"

namespace lfd::sim {

const char* condition_name(Condition c) {
  switch (c) {
    case Condition::automatic: return "auto";
    case Condition::spoken: return "spoken";
    case Condition::automatic_plus: return "auto+";
    case Condition::correction_plus: return "correction+";
    case Condition::spoken_plus: return "spoken+";
    default: return "correction";
  }
}

std::vector<Cell> training_cells() {
  return {{4, 1}, {2, 3}, {5, 3}, {3, 2}, {1, 3}, {4, 4}, {5, 5}, {3, 3}, {2, 4}, {4, 2}};
}

std::vector<Cell> thesis_test_cells() { return {{1, 1}, {1, 4}, {2, 2}, {2, 5}, {3, 1}, {3, 4}}; }

std::vector<Cell> parse_cells(const std::string& text) {
  const std::string accepted = "cells as \"col,row;col,row;...\" with col 1..5 and row 1..5 (the target is one row below)";
  std::vector<Cell> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ';');) {
    if (item.empty()) continue;
    int c = 0, r = 0;
    char comma = 0, extra = 0;
    std::stringstream is(item);
    if (!(is >> c >> comma >> r) || comma != ',' || (is >> extra)) throw Error("cannot read cell '" + item + "'", accepted);
    if (c < 1 || c > 5 || r < 1 || r > 5) throw Error("cell '" + item + "' is not a block position", accepted);
    if (c == 1 && r == 5) throw Error("cell '1,5' would put the target under the green block", accepted);
    out.push_back({c, r});
  }
  if (out.empty()) throw Error("no test cells given", accepted);
  return out;
}

TeacherOptions teacher_options(const ExperimentOptions& opt) {
  if (!(opt.teacher_variability >= 0) || !std::isfinite(opt.teacher_variability))
    throw Error("the teacher's variability must be a number >= 0", "--teacher-variability X with X >= 0 (1 = the defaults)");
  if (opt.teacher == "human") return human_teacher(opt.teacher_variability);
  if (opt.teacher == "precise") return precise_teacher();
  throw Error("unknown teacher '" + opt.teacher + "'", "human (the default) or precise");
}

std::vector<Condition> parse_conditions(const std::string& text) {
  std::vector<Condition> out;
  std::stringstream ss(text);
  const std::string accepted = "auto, spoken, correction, auto+, correction+, spoken+ (comma-separated)";
  for (std::string c; std::getline(ss, c, ',');)
    out.push_back(by_name(c, {Condition::automatic, Condition::spoken, Condition::correction, Condition::automatic_plus, Condition::correction_plus, Condition::spoken_plus},
                          condition_name, "condition", accepted));
  if (out.empty()) throw Error("no condition given", accepted);
  return out;
}

std::vector<Sample> teacher_demonstration(World& w, const Eigen::Vector3d& target, std::mt19937& rng, const Scene& objects,
                                          const TeacherOptions& topt) {
  w.reset(posture_for_tip(w, teacher_start_tip(w)));
  const SimulatedTeacher teacher(w, target, rng, topt);
  std::vector<Sample> samples;
  const int every = static_cast<int>(std::lround(0.01 / w.options().dt));  // 100 Hz
  int k = 0;
  for (double t = 0; t < teacher.duration(); t += w.options().dt, ++k) {
    if (k % every == 0) samples.push_back({t, w.q(), w.qd(), w.options().torso, objects});
    teacher.apply(w, t);
    w.step();
  }
  return samples;
}

void demonstrate_through_session(SimBackend& robot, TeachingSession& session, const Eigen::Vector3d& target,
                                 std::mt19937& rng, bool first, const TeacherOptions& topt) {
  World& w = robot.world();
  auto say = [&](const char* text) {
    const Reply r = session.command(text, w.time());
    if (!r.accepted) throw Error(std::string("the session refused \"") + text + "\": " + r.text);
  };
  const SimulatedTeacher teacher(w, target, rng, topt);
  if (!first) say("new demonstration");
  say("start demonstration");
  const double t0 = w.time();
  while (w.time() - t0 < teacher.duration()) {
    teacher.apply(w, w.time() - t0);
    robot.step();
    session.tick(w.time());
  }
  say("stop demonstration");
}

void calibrate_through_session(SimBackend& robot, TeachingSession& session, unsigned seed, int motions, const std::function<void()>& check) {
  World& w = robot.world();
  for (int k = 0; k < motions; ++k) {
    if (check) check();
    w.reset(posture_for_tip(w, teacher_start_tip(w)));
    std::mt19937 rng(seed * 6007u + static_cast<unsigned>(k));
    const SimulatedTeacher teacher = SimulatedTeacher::random_motion(w, rng);
    Reply r = session.start_calibration(w.time());
    if (!r.accepted) throw Error("the session refused the calibration: " + r.text);
    const double t0 = w.time();
    while (w.time() - t0 < teacher.duration()) {
      teacher.apply(w, w.time() - t0);
      robot.step();
      session.tick(w.time());
    }
    r = session.stop_calibration(w.time());
    if (!r.accepted) throw Error("the session refused calibration motion " + std::to_string(k + 1) + ": " + r.text);
  }
  w.reset(posture_for_tip(w, teacher_start_tip(w)));
}

void reproduce(World& w, const TaskSpacePool& pool, const Skill& skill, const ControllerConfig& ccfg, const Scene& scene,
               double extra_seconds, const std::function<bool(double, const ReproductionPlan&)>& on_tick) {
  ModelData data(w.model());
  data.set_torso(w.options().torso);
  PoolValues pv;
  evaluate(w.model(), data, pool, w.q(), scene, nullptr, pv, false);
  const ReproductionPlan plan = plan_reproduction(skill, pv.y, pv.available);
  ControllerConfig cfg = ccfg;
  cfg.dt = w.options().dt;
  Controller ctl(w.model(), pool, cfg);
  ctl.set_torso(w.options().torso);
  ControlTargets tg;
  for (double t = 0; t < plan.duration + extra_seconds; t += cfg.dt) {
    if (on_tick && !on_tick(t, plan)) return;
    targets_at(plan, t, tg);
    const ControlOutput& out = ctl.step(w.q(), w.qd(), scene, tg);
    w.set_torques(out.tau);
    w.step();
  }
}

namespace {

struct Job {
  Condition condition;
  int n, corrections;  // correction jobs: the number of corrections before the measured reproduction
  const Skill* skill;  // correction jobs: the automatic skill before any correction
  Cell cell;
  int trial;
};

Eigen::Vector3d target_of(const World& w, const Cell& blue) {
  const auto t = target_cell(w.paper(), blue);
  if (!t) throw Error("the blue block on (" + std::to_string(blue[0]) + "," + std::to_string(blue[1]) + ") has no cell below it");
  return w.paper().cell_center((*t)[0], (*t)[1]);
}

// §6.1: the teacher's three instructions, as text through the command language.
const char* const kSpokenSelection[] = {"the position of the right hand is unimportant", "the green block is unimportant",
                                        "the blue block is very important"};

void apply_spoken_selection(Skill& s, const CommandGrammar& grammar) {
  for (const char* sentence : kSpokenSelection) {
    const Command c = grammar.parse(sentence);
    if (c.type != CommandType::select_task_space) throw Error(std::string("not a selection: ") + sentence);
    set_importance(s, c.selection, c.importance);
  }
}

// One positive correction at time t_cor of a reproduction in the scene of `cell`: the robot stops, the
// teacher moves the relaxed arm so that the pencil presses on the right point, "like this".
Scene seen(const World& w, const ExperimentOptions& opt, unsigned seed) {
  return opt.truth_poses ? w.objects() : perceive_blocks(w, opt.camera, seed);
}

// The time of the lowest pencil point of the skill's mean (the tool frame's lowest point).
double lowest_point_time(const Skill& s, const TaskSpacePool& pool) {
  const TrajectoryBand b = trajectory_band(s, pool.index("right_hand.position"));
  Eigen::Index i;
  b.mean.col(2).minCoeff(&i);
  return b.times[i];
}

// One trial of the correction protocol (§6.1) in the scene of `cell`, through the teaching session on
// its own simulated robot: `corrections` times the arm at `start_q`, "imitate", "stop" at the
// correction time (the pencil's lowest point, then about 2 s before it), "the right hand" (relaxed),
// the teacher moves the pencil to where the demonstrated relation to the blue block puts it, "like
// this", "continue" to the end; then the measured reproduction of the corrected skill from the start.
struct CorrectionRun {
  std::vector<Stroke> strokes;
  Eigen::MatrixXd precision;
  Scene scene;
  double sim_seconds = 0, physics_seconds = 0;
};

CorrectionRun correction_trial(const RobotModel& model, const TaskSpacePool& pool, const Config& cfg, const LearnOptions& learn,
                               const CommandGrammar& grammar, const Skill& base, const Cell& cell, int corrections,
                               const Eigen::VectorXd& start_q, const ExperimentOptions& opt) {
  SimBackendOptions bo;
  bo.truth_poses = opt.truth_poses;
  bo.camera = opt.camera;
  // The blocks stand still: the camera looks once at each start (refresh_perception), not every 0.2 s
  // (rendering was most of a correction trial's time).
  bo.perception_period = 1e9;
  SimBackend robot(model, bo);
  TeachingSession session(model, robot, pool, learn, cfg.controller, grammar);
  session.restore(base, {});
  World& w = robot.world();
  w.place_block("blue_block", cell[0], cell[1]);
  auto say = [&](const char* text) {
    const Reply r = session.command(text, w.time());
    if (!r.accepted) throw Error(std::string("correction protocol: the session refused \"") + text + "\": " + r.text);
  };
  auto step = [&] {
    robot.step();
    session.tick(w.time());
  };
  auto from_start = [&] {
    w.reset(start_q);
    w.clear_drawing();
    robot.refresh_perception();
    step();
  };
  auto run_to_end = [&] {
    for (const double end = w.time() + base.duration + 10.0; session.mode() == Mode::reproducing && w.time() < end;) step();
  };
  const double t_low = lowest_point_time(base, pool);
  const int rel = pool.index("right_hand.relative_position.blue_block");
  for (int k = 0; k < corrections; ++k) {
    const double t_cor = k == 0 ? t_low : std::max(0.0, t_low - 2.0);
    from_start();
    say("imitate");
    // t_cor is the skill's time (the reproduction's own differs with Timing::phase).
    while (session.mode() == Mode::reproducing && skill_time_at(*session.plan(), *session.reproduction_time(w.time())) < t_cor) step();
    if (session.mode() != Mode::reproducing) throw Error("correction protocol: the reproduction ended before the correction time");
    ControlTargets tg;
    targets_at(*session.plan(), reproduction_time_at(*session.plan(), t_cor), tg);
    say("stop");
    const Scene scene = robot.state().objects;
    if (!scene.count("blue_block")) throw Error("correction protocol: the camera does not see the blue block");
    // Where the pencil belongs now: the demonstrated relation to the blue block (the skill's mean
    // relative position at t_cor) in this scene, the tip pressing slightly when that is on the paper.
    const Eigen::Vector3d tool = scene.at("blue_block") * Eigen::Vector3d(tg.y.segment<3>(pool.spaces()[rel].offset));
    Eigen::Vector3d tip = tool - Eigen::Vector3d(0, 0, w.options().pencil_length);
    tip.z() = std::max(tip.z(), w.paper().pose.translation().z() - 0.003);
    say("the right hand");
    const SimulatedTeacher teacher = SimulatedTeacher::move_tip(w, tip, 1.5);
    for (const double t0 = w.time(); w.time() - t0 < 2.0;) {
      teacher.apply(w, w.time() - t0);
      step();
    }
    say("like this");
    say("continue");
    run_to_end();
  }
  from_start();
  say("imitate");
  run_to_end();
  CorrectionRun out;
  out.strokes = w.strokes();
  out.precision = session.skill().precision;
  out.scene = robot.state().objects;
  out.sim_seconds = w.time();
  out.physics_seconds = w.physics_seconds();
  return out;
}

}  // namespace

ExperimentResult run_experiment(const RobotModel& model, const ExperimentOptions& opt) {
  if (opt.max_demos < 1 || opt.max_demos > 10) throw Error("--demos must be 1..10", "1 .. 10 training demonstrations");
  if (opt.trials < 1) throw Error("--trials must be at least 1");
  if (opt.conditions.empty()) throw Error("no condition given", "auto, spoken, correction");
  auto check_cancelled = [&] {
    if (opt.cancelled && opt.cancelled()) throw Error("the experiment was cancelled");
  };
  const auto t0 = std::chrono::steady_clock::now();
  const Config cfg = load_config(opt.config_path);
  const TaskSpacePool pool = TaskSpacePool::full(cfg.object_names());
  const CommandGrammar grammar(cfg.objects);
  ExperimentResult res;
  res.task_spaces = pool.names();

  const TeacherOptions topt = teacher_options(opt);
  // Calibration (§6.1) and training through the teaching session exactly as a person gives them ("pay
  // attention", random motions, "start demonstration", ...), blue block on the training cells in order.
  std::vector<Demonstration> demos;
  LearnOptions learn = cfg.learn;
  {
    SimBackendOptions bo;
    bo.truth_poses = opt.truth_poses;
    bo.camera = opt.camera;
    SimBackend robot(model, bo);
    SessionOptions so;
    so.calibration_divisor = opt.calibration_divisor;
    TeachingSession session(model, robot, pool, cfg.learn, cfg.controller, grammar, so);
    World& w = robot.world();
    if (!session.command("pay attention", w.time()).accepted) throw Error("the session did not enter learning mode");
    if (opt.calibrate) {
      if (opt.calibration_motions < 2) throw Error("the calibration needs at least two motions", "--calibration-motions 2 or more (the thesis: 6)");
      calibrate_through_session(robot, session, opt.seed, opt.calibration_motions, check_cancelled);
    }
    learn.precision = session.precision_config();
    res.calibrated = session.calibrated();
    const auto cells = training_cells();
    for (int k = 0; k < opt.max_demos; ++k) {
      check_cancelled();
      std::mt19937 rng(opt.seed * 7919u + static_cast<unsigned>(k));
      w.place_block("blue_block", cells[k][0], cells[k][1]);
      w.reset(posture_for_tip(w, teacher_start_tip(w, rng, topt)));
      for (int i = 0; i < 300; ++i) robot.step();  // the camera sees the new scene
      for (const auto& o : pool.objects())
        if (!robot.state().objects.count(o))
          throw Error("the camera does not see the " + o + " for training demonstration " + std::to_string(k + 1));
      w.clear_drawing();
      demonstrate_through_session(robot, session, target_of(w, cells[k]), rng, k == 0, topt);
      const Cell tc = *target_cell(w.paper(), cells[k]);
      res.training.push_back(drawing_metrics(w.strokes(), w.paper().cell_center_paper(tc[0], tc[1])));
    }
    demos = session.demonstrations();
    res.sim_seconds += w.time();
    res.physics_seconds += w.physics_seconds();
  }
  for (int k = 0; k < kNumTaskKinds; ++k) res.sigma_max[k] = learn.precision.kinds[k].sigma_max;
  // Skills per condition and N.
  std::vector<std::unique_ptr<Skill>> skills;
  std::vector<Job> jobs;
  auto add_jobs = [&](Condition c, int n, int corrections, const Skill* s) {
    for (const Cell& cell : opt.test_cells)
      for (int t = 0; t < opt.trials; ++t) jobs.push_back({c, n, corrections, s, cell, t});
  };
  for (Condition c : opt.conditions) {
    if (is_correction(c)) {
      LearnOptions lc = learn;
      if (c == Condition::correction_plus) {
        lc.precision.correction_window = CorrectionWindow::adaptive;
        lc.covariance = opt.covariance_plus;
      }
      auto base = std::make_unique<Skill>(learn_skill(pool, demos, lc));
      if (res.precision.empty()) {
        res.precision.push_back(base->precision);
        res.precision_labels.push_back("auto, N = " + std::to_string(opt.max_demos));
        res.skill_duration = base->duration;
      }
      add_jobs(c, opt.max_demos, 1, base.get());
      add_jobs(c, opt.max_demos, 2, base.get());
      skills.push_back(std::move(base));
      continue;
    }
    LearnOptions lc = learn;
    if (c == Condition::automatic_plus) lc.precision.selection = opt.selection_plus;
    if (c == Condition::spoken_plus) lc.timing = Timing::phase;
    if (c == Condition::automatic_plus || c == Condition::spoken_plus) {
      lc.covariance = opt.covariance_plus;
      lc.dtw.features = opt.dtw_features_plus;
    }
    for (int n = 1; n <= opt.max_demos; ++n) {
      check_cancelled();
      auto s = std::make_unique<Skill>(learn_skill(pool, std::vector<Demonstration>(demos.begin(), demos.begin() + n), lc));
      if (c == Condition::spoken || c == Condition::spoken_plus) apply_spoken_selection(*s, grammar);
      if (n == opt.max_demos && c == Condition::automatic && res.precision.empty()) {
        res.precision.push_back(s->precision);
        res.precision_labels.push_back("auto, N = " + std::to_string(n));
        res.skill_duration = s->duration;
      }
      add_jobs(c, n, 0, s.get());
      skills.push_back(std::move(s));
    }
  }
  // Reproductions in parallel; each job has its own world and its own seed, so the results do not
  // depend on the number of threads.
  res.trials.resize(jobs.size());
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex mu;
  double sim = 0, phys = 0;
  std::exception_ptr failure;
  auto worker = [&] {
    for (size_t j; (j = next.fetch_add(1)) < jobs.size();) {
      if (opt.cancelled && opt.cancelled()) {
        next = jobs.size();
        break;
      }
      try {
      const Job& job = jobs[j];
      World w(model);
      w.place_block("blue_block", job.cell[0], job.cell[1]);
      std::mt19937 rng(opt.seed * 104729u + static_cast<unsigned>(j));
      std::uniform_real_distribution<double> u(-opt.start_jitter, opt.start_jitter);
      const Eigen::Vector3d start = teacher_start_tip(w) + Eigen::Vector3d(u(rng), u(rng), u(rng));
      w.reset(posture_for_tip(w, start));
      TrialResult& r = res.trials[j];
      Scene scene;
      std::vector<Stroke> strokes;
      double trial_sim = 0, trial_phys = 0;
      if (is_correction(job.condition)) {
        LearnOptions lc = learn;
        lc.precision.correction_window = job.skill->precision_config.correction_window;
        CorrectionRun run = correction_trial(model, pool, cfg, lc, grammar, *job.skill, job.cell, job.corrections, w.q(), opt);
        scene = std::move(run.scene);
        strokes = std::move(run.strokes);
        r.precision = std::move(run.precision);
        trial_sim = run.sim_seconds;
        trial_phys = run.physics_seconds;
      } else {
        scene = seen(w, opt, opt.seed * 131u + static_cast<unsigned>(j));
        // A cancelled run stops within a tick (its results are thrown away).
        const auto& limits = w.model().limits();
        r.peak_speed = 0;
        reproduce(w, pool, *job.skill, cfg.controller, scene, 0.5, [&](double, const ReproductionPlan&) {
          const Eigen::VectorXd& qd = w.qd();
          for (Eigen::Index i = 0; i < qd.size() && i < static_cast<Eigen::Index>(limits.size()); ++i)
            if (limits[i].velocity > 0) r.peak_speed = std::max(r.peak_speed, std::abs(qd[i]) / limits[i].velocity);
          return !(opt.cancelled && opt.cancelled());
        });
        strokes = w.strokes();
        trial_sim = w.time();
        trial_phys = w.physics_seconds();
      }
      for (const auto& o : pool.objects())
        if (!scene.count(o)) r.undetected.push_back(o);
      r.condition = job.condition;
      r.n = job.n;
      r.corrections = job.corrections;
      r.cell = job.cell;
      r.trial = job.trial;
      r.strokes = std::move(strokes);
      const auto t = target_cell(w.paper(), job.cell);
      if (!t) throw Error("the blue block on (" + std::to_string(job.cell[0]) + "," + std::to_string(job.cell[1]) + ") has no cell below it");
      r.metrics = drawing_metrics(r.strokes, w.paper().cell_center_paper((*t)[0], (*t)[1]));
      std::lock_guard<std::mutex> lock(mu);
      sim += trial_sim;
      phys += trial_phys;
      const int d = ++done;
      if (opt.progress) opt.progress(d, static_cast<int>(jobs.size()));
      } catch (...) {  // the first failure ends the run; it is rethrown on the caller's thread
        std::lock_guard<std::mutex> lock(mu);
        if (!failure) failure = std::current_exception();
        next = jobs.size();
      }
    }
  };
  const int threads = opt.threads > 0 ? opt.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::thread> pool_threads;
  for (int i = 0; i < threads; ++i) pool_threads.emplace_back(worker);
  for (auto& t : pool_threads) t.join();
  if (failure) std::rethrow_exception(failure);
  check_cancelled();
  // Fig. 6.6 (b, c): the precision after one and two corrections, of the first test cell's first trial
  // (and the same with the adaptive window).
  for (Condition c : {Condition::correction, Condition::correction_plus})
    for (int k = 1; k <= 2; ++k)
      for (const auto& t : res.trials)
        if (t.condition == c && t.corrections == k && t.precision.size() > 0) {
          res.precision.push_back(t.precision);
          res.precision_labels.push_back(std::string(k == 1 ? "one correction" : "two corrections") + (c == Condition::correction_plus ? " (adaptive)" : ""));
          break;
        }
  res.sim_seconds += sim;
  res.physics_seconds += phys;
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

namespace {

struct Stat {
  double mean = 0, sd = 0;
  int n = 0, missing = 0;
};

Stat stat(const std::vector<double>& v, int missing) {
  Stat s;
  s.n = static_cast<int>(v.size());
  s.missing = missing;
  if (v.empty()) return s;
  for (double x : v) s.mean += x / v.size();
  if (v.size() > 1) {
    for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(s.sd / (v.size() - 1));
  }
  return s;
}

// 0 d_min, 1 d_max, 2 l (m), 3 the peak joint speed (fraction of its limit); printed x 100 (cm, %).
double metric(const TrialResult& t, int which) {
  const DrawingMetrics& m = t.metrics;
  return which == 0 ? m.d_min : which == 1 ? m.d_max : which == 2 ? m.length : t.peak_speed;
}
const char* metric_name(int which) { return which == 0 ? "d_min" : which == 1 ? "d_max" : which == 2 ? "l" : "peak_speed"; }
// The metrics of a condition: the peak speed only where it was measured.
int metrics_of(Condition c) { return is_correction(c) ? 3 : 4; }

// Mean over the trials of one cell (cm), or nothing when no trial drew.
Stat cell_stat(const ExperimentResult& r, Condition c, int n, int corr, const Cell& cell, int which) {
  std::vector<double> v;
  int missing = 0;
  for (const auto& t : r.trials)
    if (t.condition == c && t.n == n && t.corrections == corr && t.cell == cell) {
      if (t.metrics.drawn) v.push_back(100 * metric(t, which));
      else ++missing;
    }
  return stat(v, missing);
}

// Across cells: the mean and sigma of the per-cell means (as Table A.1).
Stat across_cells(const ExperimentResult& r, const ExperimentOptions& opt, Condition c, int n, int corr, int which) {
  std::vector<double> v;
  int missing = 0;
  for (const Cell& cell : opt.test_cells) {
    const Stat s = cell_stat(r, c, n, corr, cell, which);
    if (s.n > 0) v.push_back(s.mean);
    missing += s.missing;
  }
  return stat(v, missing);
}

// The thesis's table of a condition and metric (nullptr for none), and a cell's row in it.
const thesis::Table* thesis_table(Condition c, int which) {
  static const thesis::Table* const kAuto[] = {&thesis::kAutoDmin, &thesis::kAutoDmax, &thesis::kAutoLength};
  static const thesis::Table* const kSpoken[] = {&thesis::kSpokenDmin, &thesis::kSpokenDmax, &thesis::kSpokenLength};
  // auto+ is compared with the thesis's automatic condition, which it improves on.
  if (which <= 2 && (c == Condition::automatic || c == Condition::automatic_plus)) return kAuto[which];
  if (which > 2) return nullptr;
  if (c == Condition::spoken || c == Condition::spoken_plus) return kSpoken[which];
  return nullptr;
}
// The faithful condition an improvement is printed beside, when the same run has it.
std::optional<Condition> baseline(const ExperimentOptions& opt, Condition c) {
  const Condition b = c == Condition::automatic_plus ? Condition::automatic : c == Condition::correction_plus ? Condition::correction
                    : c == Condition::spoken_plus ? Condition::spoken : c;
  if (b == c || std::find(opt.conditions.begin(), opt.conditions.end(), b) == opt.conditions.end()) return std::nullopt;
  return b;
}
const thesis::CorrectionTable& thesis_corrections(int which) {
  static const thesis::CorrectionTable* const k[] = {&thesis::kCorrectionDmin, &thesis::kCorrectionDmax, &thesis::kCorrectionLength};
  return *k[which];
}
int thesis_row(const Cell& cell) {
  for (size_t i = 0; i < thesis::kCells.size(); ++i)
    if (thesis::kCells[i] == cell) return static_cast<int>(i);
  return -1;
}
bool thesis_cells(const ExperimentOptions& opt) {
  return opt.test_cells.size() == thesis::kCells.size() &&
         std::equal(opt.test_cells.begin(), opt.test_cells.end(), thesis::kCells.begin());
}

std::string fmt(const Stat& s) {
  char buf[32];
  if (s.n == 0) return "   none";
  std::snprintf(buf, sizeof buf, "%7.2f%s", s.mean, s.missing ? "*" : " ");
  return buf;
}

}  // namespace

std::string format_tables(const ExperimentResult& r, const ExperimentOptions& opt) {
  std::ostringstream o;
  char buf[64];
  o << "Teacher " << opt.teacher;
  if (opt.teacher == "human") o << " (variability " << opt.teacher_variability << ")";
  o << "; sigma_max " << (r.calibrated ? "calibrated (§6.1: " + std::to_string(opt.calibration_motions) + " random motions, highest std / " : "from the config (");
  if (r.calibrated) {
    std::snprintf(buf, sizeof buf, "%g)", opt.calibration_divisor);
    o << buf;
  } else o << "no calibration)";
  o << ":";
  for (int k = 0; k < kNumTaskKinds; ++k) {
    const TaskKind kind = static_cast<TaskKind>(k);
    const bool metres = kind == TaskKind::position || kind == TaskKind::relative_position || kind == TaskKind::gripper;
    std::snprintf(buf, sizeof buf, " %s %.2f%s", kind_name(kind), metres ? 100 * r.sigma_max[k] : r.sigma_max[k], metres ? " cm" : "");
    o << buf << (k + 1 < kNumTaskKinds ? "," : "\n");
  }
  o << "The teacher's own points (d_min / l, cm) in the training demonstrations:";
  for (const auto& m : r.training) {
    std::snprintf(buf, sizeof buf, " %.2f/%.2f", 100 * m.d_min, 100 * m.length);
    o << (m.drawn ? buf : " none");
  }
  o << "\n";
  for (Condition c : opt.conditions) {
    if (is_correction(c)) {
      o << "\nCondition " << condition_name(c) << " (N = " << opt.max_demos << "), values in cm, mean over " << opt.trials << " trial(s)\n";
      for (int which = 0; which < 3; ++which) {
        o << std::string(6, ' ') << metric_name(which) << "\n  pos.  ";
        for (int corr = 1; corr <= 2; ++corr)
          for (const Cell& cell : opt.test_cells) {
            std::snprintf(buf, sizeof buf, "  %d:(%d,%d)", corr, cell[0], cell[1]);
            o << buf;
          }
        o << "\n        ";
        for (int corr = 1; corr <= 2; ++corr)
          for (const Cell& cell : opt.test_cells) o << "  " << fmt(cell_stat(r, c, opt.max_demos, corr, cell, which));
        o << "\n  thesis";
        for (int corr = 1; corr <= 2; ++corr)
          for (const Cell& cell : opt.test_cells) {
            const int row = thesis_row(cell);
            if (row < 0 || opt.max_demos != 10) o << "        - ";
            else {
              std::snprintf(buf, sizeof buf, "  %7.2f ", thesis_corrections(which).cells[corr - 1][row]);
              o << buf;
            }
          }
        if (const auto b = baseline(opt, c)) {
          o << "\n  corr. ";  // the faithful correction condition (the row's width is the thesis row's)
          for (int corr = 1; corr <= 2; ++corr)
            for (const Cell& cell : opt.test_cells) o << "  " << fmt(cell_stat(r, *b, opt.max_demos, corr, cell, which));
        }
        o << "\n  mean  ";
        for (int corr = 1; corr <= 2; ++corr) o << "  " << corr << " correction(s): " << fmt(across_cells(r, opt, c, opt.max_demos, corr, which));
        if (thesis_cells(opt) && opt.max_demos == 10) {
          std::snprintf(buf, sizeof buf, "   (thesis: %.2f, %.2f)", thesis_corrections(which).mean[0], thesis_corrections(which).mean[1]);
          o << buf;
        }
        o << "\n";
      }
      continue;
    }
    o << "\nCondition " << condition_name(c) << ": values in cm, per cell the mean over " << opt.trials
      << " trial(s); mean and sigma over cells (* = some trials drew nothing, none = no trial drew)\n";
    for (int which = 0; which < metrics_of(c); ++which) {
      o << metric_name(which) << (which == 3 ? " (the fastest joint's peak speed, % of its velocity limit)" : "") << "\n  N       ";
      for (int n = 1; n <= opt.max_demos; ++n) {
        std::snprintf(buf, sizeof buf, "%9d", n);
        o << buf;
      }
      o << "\n";
      const thesis::Table* th = thesis_table(c, which);
      auto thesis_line = [&](const char* label, const std::array<double, 10>& v) {
        o << label;
        for (int n = 1; n <= opt.max_demos; ++n) {
          std::snprintf(buf, sizeof buf, "  %7.2f ", v[n - 1]);
          o << buf;
        }
        o << "\n";
      };
      for (const Cell& cell : opt.test_cells) {
        std::snprintf(buf, sizeof buf, "  (%d,%d)   ", cell[0], cell[1]);
        o << buf;
        for (int n = 1; n <= opt.max_demos; ++n) o << "  " << fmt(cell_stat(r, c, n, 0, cell, which));
        o << "\n";
        if (th && thesis_row(cell) >= 0) thesis_line("   thesis  ", th->cells[thesis_row(cell)]);
        if (const auto b = baseline(opt, c)) {
          std::snprintf(buf, sizeof buf, "   %-8s", condition_name(*b));
          o << buf;
          for (int n = 1; n <= opt.max_demos; ++n) o << "  " << fmt(cell_stat(r, *b, n, 0, cell, which));
          o << "\n";
        }
      }
      o << "  mean    ";
      for (int n = 1; n <= opt.max_demos; ++n) o << "  " << fmt(across_cells(r, opt, c, n, 0, which));
      o << "\n  sigma   ";
      for (int n = 1; n <= opt.max_demos; ++n) {
        const Stat s = across_cells(r, opt, c, n, 0, which);
        std::snprintf(buf, sizeof buf, "  %7.2f ", s.sd);
        o << (s.n > 1 ? std::string(buf) : std::string("        - "));
      }
      o << "\n";
      if (th && thesis_cells(opt)) {
        thesis_line("  thesis  ", th->mean);
        thesis_line("  t.sigma ", th->sigma);
      }
      if (const auto b = baseline(opt, c)) {
        std::snprintf(buf, sizeof buf, "  %-8s", condition_name(*b));
        o << buf;
        for (int n = 1; n <= opt.max_demos; ++n) o << "  " << fmt(across_cells(r, opt, *b, n, 0, which));
        o << "\n";
      }
    }
  }
  int undetected = 0;
  for (const auto& t : r.trials)
    if (!t.undetected.empty()) {
      if (undetected++ < 10) {
        o << "note: " << condition_name(t.condition) << " N=" << t.n << " cell (" << t.cell[0] << "," << t.cell[1] << ") trial "
          << t.trial << ": the camera did not see";
        for (const auto& u : t.undetected) o << " " << u;
        o << "; its task spaces were switched off\n";
      }
    }
  if (undetected > 10) o << "note: " << undetected - 10 << " more reproductions with undetected blocks\n";
  std::snprintf(buf, sizeof buf, "%.1f", r.wall_seconds);
  o << "\n" << r.trials.size() << " reproductions (" << (opt.truth_poses ? "true" : "ArUco") << " block poses), " << buf << " s wall";
  std::snprintf(buf, sizeof buf, "%.0f", r.sim_seconds);
  o << ", " << buf << " s simulated";
  if (r.physics_seconds > 0) {
    std::snprintf(buf, sizeof buf, "%.1f", r.sim_seconds / r.physics_seconds);
    o << ", physics alone " << buf << "x real time";
  }
  o << "\n";
  return o.str();
}

nlohmann::json experiment_json(const ExperimentResult& r, const ExperimentOptions& opt) {
  using nlohmann::json;
  json trials = json::array();
  for (const auto& t : r.trials) {
    json j = {{"condition", condition_name(t.condition)}, {"n", t.n}, {"corrections", t.corrections},
              {"cell", {t.cell[0], t.cell[1]}}, {"trial", t.trial}, {"drawn", t.metrics.drawn}, {"points", t.metrics.points},
              {"undetected", t.undetected}};
    if (t.metrics.drawn) {
      j["d_min_cm"] = 100 * t.metrics.d_min;
      j["d_max_cm"] = 100 * t.metrics.d_max;
      j["length_cm"] = 100 * t.metrics.length;
    }
    if (t.peak_speed >= 0) j["peak_speed_pct"] = 100 * t.peak_speed;
    trials.push_back(std::move(j));
  }
  json summary = json::object();
  for (Condition c : opt.conditions) {
    json per = json::array();
    const bool corr = is_correction(c);
    for (int n = corr ? opt.max_demos : 1; n <= opt.max_demos; ++n)
      for (int k = corr ? 1 : 0; k <= (corr ? 2 : 0); ++k) {
        json e = {{"n", n}, {"corrections", k}};
        for (int which = 0; which < metrics_of(c); ++which) {
          const Stat s = across_cells(r, opt, c, n, k, which);
          const std::string name = metric_name(which);
          e[name + "_cells_drawn"] = s.n;
          e[name + "_trials_not_drawn"] = s.missing;
          const std::string unit = which == 3 ? "_pct" : "_cm";
          if (s.n) {
            e[name + "_mean" + unit] = s.mean;
            e[name + "_sigma" + unit] = s.sd;
          }
          if (thesis_cells(opt)) {
            if (const thesis::Table* th = thesis_table(c, which)) {
              e[name + "_thesis_mean_cm"] = th->mean[n - 1];
              e[name + "_thesis_sigma_cm"] = th->sigma[n - 1];
            } else if (corr && n == 10) {
              e[name + "_thesis_mean_cm"] = thesis_corrections(which).mean[k - 1];
            }
          }
        }
        per.push_back(std::move(e));
      }
    summary[condition_name(c)] = per;
  }
  // Per cell, as Appendix A and Table 6.3: this run's mean over trials beside the thesis's value.
  json per_cell = json::array();
  for (Condition c : opt.conditions) {
    const bool corr = is_correction(c);
    for (int n = corr ? opt.max_demos : 1; n <= opt.max_demos; ++n)
      for (int k = corr ? 1 : 0; k <= (corr ? 2 : 0); ++k)
        for (const Cell& cell : opt.test_cells) {
          json e = {{"condition", condition_name(c)}, {"n", n}, {"corrections", k}, {"cell", {cell[0], cell[1]}}};
          const int row = thesis_row(cell);
          for (int which = 0; which < metrics_of(c); ++which) {
            const std::string name = metric_name(which);
            const Stat s = cell_stat(r, c, n, k, cell, which);
            if (s.n) e[name + (which == 3 ? "_pct" : "_cm")] = s.mean;
            if (row >= 0) {
              if (const thesis::Table* th = thesis_table(c, which)) e[name + "_thesis_cm"] = th->cells[row][n - 1];
              else if (corr && n == 10) e[name + "_thesis_cm"] = thesis_corrections(which).cells[k - 1][row];
            }
          }
          per_cell.push_back(std::move(e));
        }
  }
  json sigma_max = json::object();
  for (int k = 0; k < kNumTaskKinds; ++k) sigma_max[kind_name(static_cast<TaskKind>(k))] = r.sigma_max[k];
  json training = json::array();
  for (const auto& m : r.training)
    training.push_back(m.drawn ? json{{"d_min_cm", 100 * m.d_min}, {"length_cm", 100 * m.length}} : json{{"drawn", false}});
  json cells = json::array();
  for (const Cell& c : opt.test_cells) cells.push_back({c[0], c[1]});
  return {{"options", {{"demos", opt.max_demos}, {"trials", opt.trials}, {"seed", opt.seed}, {"test_cells", cells},
                       {"poses", opt.truth_poses ? "truth" : "aruco"}, {"teacher", opt.teacher},
                       {"teacher_variability", opt.teacher_variability}, {"sigma_max", opt.calibrate ? "calibrated" : "config"},
                       {"calibration_motions", opt.calibration_motions}, {"calibration_divisor", opt.calibration_divisor},
                       {"selection_plus", selection_name(opt.selection_plus)}, {"covariance_plus", covariance_name(opt.covariance_plus)},
                       {"dtw_features_plus", dtw_features_name(opt.dtw_features_plus)}}},
          {"calibrated", r.calibrated},
          {"sigma_max", sigma_max},
          {"teacher_demonstrations", training},
          {"trials", trials},
          {"summary", summary},
          {"per_cell", per_cell},
          {"thesis_source", "thesis §6.2 Tables 6.1-6.3 and Appendix A (Tables A.1, A.2), sim/include/lfd/sim/thesis_results.hpp"},
          {"timing", {{"wall_s", r.wall_seconds}, {"simulated_s", r.sim_seconds}, {"physics_s", r.physics_seconds}}}};
}

}  // namespace lfd::sim
