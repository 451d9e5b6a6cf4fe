#pragma once
// The teaching session of thesis §5.3: the state machine of modes (idle, learning, recording,
// reproducing, correcting, teleoperation), confirmations ("forget everything" then "yes"/"no", 10 s
// timeout) and the robot's spoken replies. It runs on an injected clock (every call takes `now`, s)
// and a Backend, so it is tested without sockets or physics. The owner calls tick() at the control
// rate from one thread and command() from the same thread (the server queues commands into it).
#include <functional>
#include <array>
#include <deque>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lfd/backend.hpp"
#include "lfd/command.hpp"
#include "lfd/controller.hpp"
#include "lfd/learn.hpp"

namespace lfd {

enum class Mode { idle, learning, recording, reproducing, correcting, teleoperation };
[[nodiscard]] const char* mode_name(Mode m);
/// N of a demonstration id "demo-N" (0 for any other id).
[[nodiscard]] int demonstration_number(const std::string& id);

/// The plan a reproduction of `skill` started from the robot's snapshot `s` would follow: the pool's
/// values at its posture and in the scene it sees, conditioned on (plan_reproduction). What "imitate"
/// does first; the dashboard's preview of the path. data: the caller's workspace.
[[nodiscard]] ReproductionPlan plan_from_snapshot(const RobotModel& model, ModelData& data, const TaskSpacePool& pool,
                                                  const Skill& skill, const RobotSnapshot& s);

struct SessionOptions {
  int n_points = 1000;
  double sample_period = 0.01;     // s, 100 Hz recording
  double confirm_timeout = 10.0;   // s for "yes" / "no", on person_clock
  /// The clock a person answers by (s): a question waits confirm_timeout of it. Unset: the robot's
  /// time given to command/apply/tick (which, in a simulation run faster than real time, is not a
  /// person's: the server passes the wall clock).
  std::function<double()> person_clock;
  double reproduction_tail = 0.5;  // s of holding the final target after the skill's duration
  double base_speed[3] = {0.3, 0.15, 0.05};  // m/s at full, half, low speed
  double turn_speed[3] = {0.6, 0.3, 0.1};    // rad/s
  double step_duration = 2.0;      // s of "move a step ..." (sine velocity profile, §3.4.4)
  double deadman = 0.3;            // s, the base stops unless commanded again within it
  double max_tracking_error = 0.35;  // rad between the reference and a position-controlled arm
  double calibration_divisor = 5.0;  // §6.1: the highest standard deviation of the random motions / 5
};

/// What the robot is waiting to hear (a dashboard shows it with a button per answer).
struct Question {
  std::string text;                  // as the robot said it
  std::vector<std::string> answers;  // sentences of the grammar that answer it
};

struct Reply {
  bool accepted = false;  // false: the command makes no sense now; text says why
  std::string text;       // what the robot says
  Mode mode = Mode::idle; // the mode afterwards
};

class TeachingSession {
 public:
  TeachingSession(const RobotModel& model, Backend& backend, TaskSpacePool pool, LearnOptions learn,
                  ControllerConfig controller, const CommandGrammar& grammar, SessionOptions opt = {});

  /// Parse and apply a sentence. Unknown text throws lfd::Error with suggestions (see CommandGrammar).
  Reply command(const std::string& text, double now);
  Reply apply(const Command& c, double now);
  /// A dictated command: said_at is when the teacher began to say it (same clock as now). A "stop"
  /// during a reproduction then refers to the robot's state at that time (thesis §7.3: the recogniser's
  /// delay must not shift the correction), and "continue" resumes from there.
  Reply apply(const Command& c, double now, std::optional<double> said_at);
  /// A dictated command the recogniser was not sure of (its decoders heard different commands, e.g.
  /// "very important" and "unimportant"): instead of acting, the robot asks "Did you say "<sentence>"?".
  /// "yes" within confirm_timeout applies it; "no", any other command, or the timeout drops it. "stop"
  /// still acts at once (and drops it too).
  Reply ask(const Command& c, double now);
  /// The question awaiting an answer, if any: "Did you say ...?", "forget everything?", and in a
  /// correction "Which hand?" and then "like this" / "not like this" / "continue".
  [[nodiscard]] std::optional<Question> question() const;
  /// Advance: record samples, drive a reproduction, run teleoperation, expire confirmations.
  void tick(double now);

  [[nodiscard]] Mode mode() const { return mode_; }
  [[nodiscard]] const Skill& skill() const { return skill_; }
  [[nodiscard]] const std::vector<Demonstration>& demonstrations() const { return demos_; }
  [[nodiscard]] const TaskSpacePool& pool() const { return pool_; }
  [[nodiscard]] const std::optional<ReproductionPlan>& plan() const { return plan_; }
  /// The scene the running reproduction was planned in (valid while plan() is).
  [[nodiscard]] const Scene& plan_scene() const { return scene_; }
  /// The running reproduction's own time (s since its start, pauses for corrections excluded);
  /// empty when no reproduction runs.
  [[nodiscard]] std::optional<double> reproduction_time(double now) const;
  /// How long the demonstration (or calibration motion) being recorded has been (s); empty when none is.
  [[nodiscard]] std::optional<double> recording_time(double now) const {
    return mode_ == Mode::recording ? std::optional<double>(now - record_start_) : std::nullopt;
  }
  /// Replies the robot said on its own (a reproduction finished, a confirmation expired), oldest first.
  std::vector<std::string> take_events();

  /// Where learning and calibrating run. Learning (learn_skill: DTW and regression) takes tens of
  /// milliseconds for a few demonstrations, and sigma_max from six calibration motions about 20 ms, far
  /// longer than a control tick, so an owner with a control loop hands these jobs to another thread:
  /// learn_runner(job) must run job() once, on any thread, soon. Empty (the default): a job runs at
  /// once, inside the command that needs it. A result is applied in the next tick() (or
  /// finish_background()): a skill with the labels, corrections and sigma_max the skill has then, a
  /// sigma_max to the skill then ("Calibrated: ..." is said). A result overtaken by a newer change of
  /// the demonstrations (or motions) is dropped. A reproduction that needs the skill while its learning
  /// waits in the queue runs the job itself (or waits for its end when it already runs).
  std::function<void(std::function<void()> job)> learn_runner;
  /// The jobs not yet applied (each future ready when its job is done; none when nothing is pending).
  [[nodiscard]] std::vector<std::shared_future<void>> background() const;
  /// Apply the results of the jobs that are done (wait: run or wait for them first). True when the
  /// skill is up to date with the demonstrations afterwards.
  bool finish_background(bool wait = false);

  /// Restore persisted data (at start-up): the skill and the demonstrations it was learned from; new
  /// demonstrations are numbered from next_demonstration on (and above every restored id). A skill
  /// learned with another pool (before an object was named) keeps its pool, and the session's pool
  /// becomes the next skill's (set_pool).
  void restore(Skill skill, std::vector<Demonstration> demos, int next_demonstration = 1);

  /// A stored skill in place of the current one (idle or learning): the current demonstrations and skill
  /// are forgotten (on_forget), the stored demonstrations kept under new ids (ids are never reused;
  /// on_demonstration each), the skill as it was stored with its labels and corrections (on_skill), its
  /// pool the session's until "forget everything". With no demonstrations the skill is reproduced as it
  /// is (a new demonstration then starts a skill of its own). Refused, nothing changed, for demonstrations
  /// of another pool than the skill's or a skill that was not learned from them.
  Reply load_skill(Skill skill, std::vector<Demonstration> demos);

  /// Objects named at run time (objects.hpp). The task spaces of the next skill: applied now when no
  /// demonstration is kept and nothing is recorded or reproduced (the labels already said carry over by
  /// task-space name), else when the demonstrations are forgotten ("forget everything" and "yes"):
  /// a skill never changes its task spaces under its demonstrations. True: applied now.
  bool set_pool(TaskSpacePool pool);
  /// The pool waiting for the next skill, if any.
  [[nodiscard]] const std::optional<TaskSpacePool>& next_pool() const { return next_pool_; }
  /// Counts changes of pool() (the owner's views of the task spaces follow it).
  [[nodiscard]] long pool_version() const { return pool_version_; }
  /// The grammar command() parses with from now on (kept alive by the session).
  void set_grammar(std::shared_ptr<const CommandGrammar> grammar);
  [[nodiscard]] const CommandGrammar& grammar() const { return *grammar_; }
  /// "the new object is the red cup": called with the scene key of the one unnamed marker in view
  /// ("marker_3") and the command, in idle or learning mode. The owner names it (catalog, storage,
  /// grammar, set_pool) and returns "" or why it could not; unset: naming is refused.
  std::function<std::string(const std::string& marker, const Command& c)> on_name_object;

  /// The sigma_max calibration of §6.1, in learning mode: record one random motion of the relaxed arms
  /// as a demonstration is recorded (mode recording), kept apart from the demonstrations;
  /// stop_calibration() or "stop demonstration" ends it. From two motions on (the thesis: six), every
  /// kind's sigma_max is calibrate_sigma_max(motions) and the skill's precision follows at once; every
  /// later learn uses it. "forget everything" forgets the skill, not the calibration.
  Reply start_calibration(double now);
  Reply stop_calibration(double now);
  /// Forget the calibration motions and return to the configured sigma_max.
  void reset_calibration();
  /// Restore stored calibration motions (at start-up); fewer than two leave the configured sigma_max.
  void restore_calibration(std::vector<Demonstration> motions);
  [[nodiscard]] const std::vector<Demonstration>& calibration_motions() const { return calibration_; }
  [[nodiscard]] bool calibrated() const { return calibration_.size() >= 2; }
  /// The running recording is a calibration motion.
  [[nodiscard]] bool calibrating() const { return calibrating_; }
  [[nodiscard]] const SessionOptions& options() const { return opt_; }
  /// The precision parameters every learn uses now (the configured ones, or calibrated).
  [[nodiscard]] const PrecisionConfig& precision_config() const { return learn_.precision; }

  /// A kept demonstration whose storing failed later (the owner stores off the control thread): it is
  /// forgotten, the skill relearned without it, and the robot says why. False: no such demonstration.
  bool discard_demonstration(const std::string& id, const std::string& why);
  /// The same for a calibration motion (sigma_max follows the motions left).
  bool discard_calibration_motion(const std::string& id, const std::string& why);
  /// Delete a kept demonstration at the teacher's request (idle or learning): the skill is relearned
  /// from the others (its labels and corrections kept), on_delete_demonstration is told. Refused
  /// (nothing changes) for an unknown id or while recording, reproducing or being corrected.
  Reply delete_demonstration(const std::string& id);
  /// Leave a kept demonstration out of the skill, or take it in again (idle or learning): it stays in
  /// the list and on disk with its flag, the skill relearns from the others (labels and corrections
  /// kept), on_exclude_demonstration is told. Refused for an unknown id or while busy.
  Reply exclude_demonstration(const std::string& id, bool excluded);
  /// An exclusion whose storing failed later: the flag back to `excluded`, the skill relearned, the
  /// robot says why. False: nothing to revert.
  bool revert_exclusion(const std::string& id, bool excluded, const std::string& why);
  /// A deletion whose storing failed later: the demonstration back where it was, the skill relearned,
  /// the robot says why.
  void reinstate_demonstration(Demonstration d, size_t position, const std::string& why);

  // Persistence hooks: called when a demonstration stops and whenever the skill changes. A
  // demonstration whose hook throws is not kept (the reply says why): it counts only once stored. An
  // owner that stores asynchronously undoes a failed store with discard_demonstration().
  std::function<void(const Demonstration&)> on_demonstration;
  std::function<void(const Skill&)> on_skill;
  std::function<void()> on_forget;
  /// A demonstration deleted (delete_demonstration), with its place in the list; if the hook throws the
  /// deletion is refused.
  std::function<void(const Demonstration&, size_t position)> on_delete_demonstration;
  /// A demonstration left out or taken in again (exclude_demonstration); if the hook throws nothing changes.
  std::function<void(const Demonstration&)> on_exclude_demonstration;
  /// Called with every calibration motion so far when one is added or they are reset; a motion whose
  /// hook throws is not kept.
  std::function<void(const std::vector<Demonstration>&)> on_calibration;

 private:
  [[nodiscard]] double person_now(double robot_now) const { return opt_.person_clock ? opt_.person_clock() : robot_now; }
  Reply reply(bool ok, const std::string& text);
  /// "Not now: I am recording." (and reproducing, correcting, teleoperation): what is done only in idle or
  /// learning mode is refused so; nullopt in those modes.
  [[nodiscard]] std::optional<Reply> not_now();
  void say(const std::string& text);
  /// After the demonstrations changed: the skill relearned from them (an empty skill with the labels
  /// when there are none).
  void relearn_after_change();
  /// The skill follows the demonstrations: a learning started if it is not up to date (and none runs
  /// for them), and with wait, finished. True: the skill is learned (with wait: from every demonstration).
  bool relearn(bool wait = false);
  struct Background;
  struct PendingLearn;
  struct PendingCalibration;
  void submit(const std::shared_ptr<Background>& job);
  /// sigma_max of every kind (the configured ones without), the skill's precision recomputed.
  void apply_sigma_max(const std::array<double, kNumTaskKinds>* sigma_max, bool notify);
  [[nodiscard]] std::string variable_from() const;  // "positions now count as variable from 2.3 cm on"
  void finish_reproduction(const std::string& why);
  /// Relax both arms (learning mode): "" done, else why not (then both are held).
  std::string relax_arms();
  Reply start_reproduction(double now);
  void apply_calibration(bool notify);

  const RobotModel& model_;
  Backend& backend_;
  TaskSpacePool pool_;
  LearnOptions learn_;
  const CommandGrammar* grammar_;
  std::shared_ptr<const CommandGrammar> grammar_kept_;  // set_grammar's, alive while in use
  SessionOptions opt_;
  std::unique_ptr<Controller> controller_;  // rebuilt with the pool
  std::optional<TaskSpacePool> next_pool_;
  long pool_version_ = 0;
  /// Make `pool` the skill's (empty skill; labels carried over by name).
  void adopt_pool(TaskSpacePool pool);
  /// The pool the calibration motions were recorded with (pool_ when there are none).
  [[nodiscard]] TaskSpacePool calibration_pool() const;
  Reply name_object(const Command& c);
  std::vector<Demonstration>::iterator find_demonstration(const std::string& id);
  /// No demonstration, or every one left out: no skill to learn.
  [[nodiscard]] bool nothing_to_learn_from() const;
  ModelData data_;
  Mode mode_ = Mode::idle, return_mode_ = Mode::idle;
  Skill skill_;
  std::vector<Demonstration> demos_;
  std::vector<Demonstration> calibration_;  // random motions of the sigma_max calibration
  PrecisionConfig configured_;              // the precision parameters before any calibration
  bool calibrating_ = false;                // the recording is a calibration motion
  bool dirty_ = false;              // demonstrations not yet learned
  std::shared_ptr<PendingLearn> learning_;  // the latest learning started, until applied
  std::shared_ptr<PendingCalibration> calibration_job_;  // the latest sigma_max computation, until applied
  long labels_version_ = 0;  // counts changes of the skill's labels, corrections and sigma_max
  int next_demo_ = 1;               // the number of the next demonstration's id ("demo-N")
  bool may_start_ = false;          // "start demonstration" allowed (first, or after "new demonstration")
  std::optional<double> forget_deadline_;
  struct Asked {
    Command command;
    double deadline = 0;
  };
  std::optional<Asked> asked_;  // ask(): the command awaiting "yes"
  // recording
  std::vector<Sample> samples_;
  double record_start_ = 0, next_sample_ = 0;
  // reproduction and correction
  std::optional<ReproductionPlan> plan_;
  Scene scene_;
  double repro_start_ = 0, t_cor_ = 0;
  std::optional<Correction> correction_;
  bool hand_chosen_ = false;
  ControlTargets targets_;
  std::deque<std::pair<double, Eigen::VectorXd>> q_history_;  // 100 Hz, the last 5 s of the reproduction
  // position-controlled robots: the integrated reference the arms follow
  std::optional<double> ref_time_;
  Eigen::VectorXd ref_q_, ref_qd_;
  // teleoperation
  BaseTwist twist_;
  int speed_ = 0;
  bool stepping_ = false;
  double step_start_ = 0;
  std::vector<std::string> events_;
};

}  // namespace lfd
