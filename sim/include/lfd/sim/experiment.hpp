#pragma once
// The drawing experiment of thesis §6 in simulation, following §6.1's protocol:
//  1. calibration: the teacher moves the relaxed arm and hand six times at random through the teaching
//     session; sigma_max of every kind = the highest standard deviation / 5 (calibrate_sigma_max);
//  2. training: 10 demonstrations of "draw a point in the middle of the cell one row below the blue
//     block" with the blue block on 10 training cells (the green block fixed on (1,6)), by the
//     simulated teacher (human-like by default, see teacher.hpp), recorded through the session;
//  3. tests: the skill learned from the first N demonstrations (automatic selection, and with the
//     spoken selection of §6.1) reproduced with the blue block on the test cells, 3 trials each;
//  4. corrections (N = 10, automatic selection), per test cell and trial through the session: the
//     reproduction is stopped at the pencil's lowest point, the teacher moves the relaxed right arm so
//     the pencil is where the demonstrated relation to the blue block puts it, "like this",
//     "continue"; for the second correction the same about 2 s before the lowest point. After each
//     correction a new reproduction of the corrected skill from the start is measured.
// The drawn lines are measured (§6.2) and set beside the thesis's values (thesis_results.hpp).
#include <array>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/config.hpp"
#include "lfd/learn.hpp"
#include "lfd/session.hpp"
#include "lfd/sim/camera.hpp"
#include "lfd/sim/sim_backend.hpp"
#include "lfd/sim/teacher.hpp"
#include "lfd/sim/world.hpp"

namespace lfd::sim {

// automatic_plus ("auto+"): the automatic selection with ExperimentOptions::selection instead of the
// thesis's rule; correction_plus ("correction+"): the correction protocol with the adaptive correction
// window (PrecisionConfig::correction_window) instead of eq. 4.3's fixed Gaussian (issue 14; the
// thesis's conditions are unchanged).
// spoken_plus ("spoken+"): the spoken selection with the phase timing (Timing::phase) instead of the
// reference demonstration's.
// All three plus conditions condition their reproductions on ExperimentOptions::covariance_plus (by
// default the shrunk covariance, Covariance::shrinkage) instead of the sample covariance; auto+ and
// spoken+ align the demonstrations by ExperimentOptions::dtw_features_plus (by default their rates of
// change, DtwFeatures::derivatives) instead of their values (correction+ keeps the values: measured,
// its one-correction result is nearer with them, README).
enum class Condition { automatic, spoken, correction, automatic_plus, correction_plus, spoken_plus };
[[nodiscard]] const char* condition_name(Condition c);  // "auto", "spoken", "correction", "auto+", "correction+", "spoken+"
/// correction and correction+: one and two corrections at N = max_demos.
[[nodiscard]] inline bool is_correction(Condition c) { return c == Condition::correction || c == Condition::correction_plus; }

using Cell = std::array<int, 2>;  // (column from the left, row from the top)

/// The training order (chronological), none of them a test cell or over the green block's cell.
[[nodiscard]] std::vector<Cell> training_cells();
/// The thesis's test cells: (1,1), (1,4), (2,2), (2,5), (3,1), (3,4).
[[nodiscard]] std::vector<Cell> thesis_test_cells();
/// Parse "1,1;1,4;2,2" (throws lfd::Error with the accepted form).
[[nodiscard]] std::vector<Cell> parse_cells(const std::string& text);
/// Parse "auto,spoken,correction" (any non-empty subset; throws lfd::Error with the accepted names).
[[nodiscard]] std::vector<Condition> parse_conditions(const std::string& text);

struct ExperimentOptions {
  std::vector<Condition> conditions{Condition::automatic, Condition::spoken};
  int max_demos = 10;                 // N = 1 .. max_demos (correction: only N = max_demos)
  std::vector<Cell> test_cells = thesis_test_cells();
  int trials = 3;
  unsigned seed = 1;
  int threads = 0;                    // 0: all cores
  double start_jitter = 0.01;         // m, per trial: the arm's start pose differs a little
  bool truth_poses = false;           // true: the simulator's block poses instead of the camera's
  std::string teacher = "human";      // "human" or "precise" (teacher.hpp)
  double teacher_variability = 1.0;   // the human teacher's spreads scaled (1 = the documented defaults)
  bool calibrate = true;              // §6.1 calibration of sigma_max; false: the config's sigma_max
  int calibration_motions = 6;        // random motions (§6.1: six)
  double calibration_divisor = 5.0;   // §6.1: "reduced by a factor of five"
  SelectionRule selection_plus = SelectionRule::inverse_variance;  // the rule of the auto+ condition
  Covariance covariance_plus = Covariance::shrinkage;              // the + conditions' (learn.hpp, skill.hpp)
  DtwFeatures dtw_features_plus = DtwFeatures::derivatives;        // auto+'s and spoken+'s alignment (dtw.hpp)
  CameraOptions camera;
  std::string config_path = LFD_DEFAULT_CONFIG;
  std::function<void(int done, int total)> progress;  // called from worker threads, serialised
  std::function<bool()> cancelled;    // polled before each calibration motion, demonstration and learn, and every tick of a reproduction; true: throw lfd::Error
};

/// The teacher of ExperimentOptions (throws lfd::Error for an unknown name or a negative variability).
[[nodiscard]] TeacherOptions teacher_options(const ExperimentOptions& opt);

/// One reproduction's result (metres; `drawn` false when the pencil never marked the paper).
struct TrialResult {
  Condition condition{};
  int n = 0;          // training demonstrations
  int corrections = 0;
  Cell cell{};        // the blue block's cell
  int trial = 0;
  DrawingMetrics metrics;
  // The largest |joint velocity| / its velocity limit of any joint during the reproduction (-1 where not
  // measured: the correction conditions, whose reproductions run through the session).
  double peak_speed = -1;
  std::vector<Stroke> strokes;
  std::vector<std::string> undetected;  // blocks the camera did not see: their task spaces were off
  Eigen::MatrixXd precision;            // corrections: the corrected skill's precision (n_points x pool)
};

struct ExperimentResult {
  std::vector<TrialResult> trials;
  std::vector<Eigen::MatrixXd> precision;  // for the figure: skill precision at N = max (auto, then corrections)
  std::vector<std::string> precision_labels;
  std::vector<std::string> task_spaces;
  double skill_duration = 0;
  std::array<double, kNumTaskKinds> sigma_max{};  // what every skill used (calibrated or configured)
  std::vector<DrawingMetrics> training;           // the teacher's own drawing in each demonstration
  bool calibrated = false;
  double wall_seconds = 0, sim_seconds = 0, physics_seconds = 0;
};

[[nodiscard]] ExperimentResult run_experiment(const RobotModel& model, const ExperimentOptions& opt);

/// The tables of §6.2 / Appendix A as text (per cell, mean and sigma per N, in cm).
[[nodiscard]] std::string format_tables(const ExperimentResult& r, const ExperimentOptions& opt);
[[nodiscard]] nlohmann::json experiment_json(const ExperimentResult& r, const ExperimentOptions& opt);

// Pieces the server and tests use as well.
/// Record one demonstration by the simulated teacher in the world's current scene (the arm is relaxed
/// and starts at the teacher's start pose); samples at 100 Hz with the given object poses.
[[nodiscard]] std::vector<Sample> teacher_demonstration(World& w, const Eigen::Vector3d& target, std::mt19937& rng,
                                                        const Scene& objects, const TeacherOptions& topt = {});
/// One demonstration by the simulated teacher through the teaching session on the SimBackend, as a
/// person gives it: ("new demonstration" unless it is the first), "start demonstration", the teacher
/// moves the relaxed arm along its path from where it is, "stop demonstration". The session must be
/// in learning mode. Throws lfd::Error when the session refuses a command.
void demonstrate_through_session(SimBackend& robot, TeachingSession& session, const Eigen::Vector3d& target,
                                 std::mt19937& rng, bool first, const TeacherOptions& topt = human_teacher());
/// The §6.1 calibration through the session: `motions` random motions of the relaxed arm by the
/// simulated teacher, each from the teacher's start pose, recorded with start_calibration(). The session
/// must be in learning mode; afterwards it is calibrated (session.precision_config()).
/// check (if given) runs before each motion (the experiment's cancellation: it throws).
void calibrate_through_session(SimBackend& robot, TeachingSession& session, unsigned seed, int motions = 6,
                               const std::function<void()>& check = {});
/// Reproduce a skill in the world from its current state with the controller at 1 kHz, objects as
/// perceived in `scene` (a missing object switches its task spaces off). `on_tick(t)` may return false
/// to stop early (for corrections).
void reproduce(World& w, const TaskSpacePool& pool, const Skill& skill, const ControllerConfig& ccfg, const Scene& scene,
               double extra_seconds = 0.5, const std::function<bool(double, const ReproductionPlan&)>& on_tick = {});

}  // namespace lfd::sim
