#include "lfd/session.hpp"

#include <algorithm>
#include <map>
#include <atomic>
#include <cstdio>
#include <cmath>

#include "lfd/error.hpp"
#include "lfd/objects.hpp"

namespace lfd {

ReproductionPlan plan_from_snapshot(const RobotModel& model, ModelData& data, const TaskSpacePool& pool, const Skill& skill,
                                    const RobotSnapshot& s) {
  data.set_torso(s.torso);
  PoolValues pv;
  evaluate(model, data, pool, s.q, s.objects, nullptr, pv, false);
  return plan_reproduction(skill, pv.y, pv.available);
}

// A computation on copies of the session's data, handed to learn_runner and run once by whoever
// claims it first: the runner's thread, or the session when it cannot wait for the queue.
struct TeachingSession::Background {
  std::atomic<bool> claimed{false};
  std::promise<void> promise;
  std::shared_future<void> done = promise.get_future().share();
  std::string error;  // why it gave no result ("" it did)
  virtual ~Background() = default;
  virtual void compute() = 0;
  void run() {
    if (claimed.exchange(true)) return;
    try {
      compute();
    } catch (const std::exception& e) {
      error = *e.what() ? e.what() : "unknown error";
    }
    promise.set_value();
  }
  [[nodiscard]] bool ready() const { return done.wait_for(std::chrono::seconds(0)) == std::future_status::ready; }
  /// Wait for the result, running the computation here if no thread has started it.
  void finish() {
    run();
    done.wait();
  }
};

// The skill learned from the demonstrations.
struct TeachingSession::PendingLearn : Background {
  TaskSpacePool pool;
  std::vector<Demonstration> demos;
  LearnOptions opt;
  Skill labels;             // the importance labels and corrections when it was started
  long labels_version = 0;  // TeachingSession::labels_version_ then
  std::optional<Skill> skill;
  void compute() override { skill = learn_skill(pool, demos, opt, &labels); }
};

// sigma_max from the calibration motions (§6.1).
struct TeachingSession::PendingCalibration : Background {
  TaskSpacePool pool;
  std::vector<Demonstration> motions;
  LearnOptions opt;  // with the configured precision
  double divisor = 5;
  bool notify = false;  // the skill's hook is told of the new precision
  std::array<double, kNumTaskKinds> sigma_max{};
  void compute() override { sigma_max = calibrate_sigma_max(pool, motions, opt, divisor); }
};

namespace {
// What learning and calibration read of a demonstration: not its raw samples (most of its bytes).
std::vector<Demonstration> values_of(const std::vector<Demonstration>& demos) {
  std::vector<Demonstration> out;
  out.reserve(demos.size());
  for (const Demonstration& d : demos) out.push_back(without_samples(d));
  return out;
}
}  // namespace

const char* mode_name(Mode m) {
  static constexpr const char* names[] = {"idle", "learning", "recording", "reproducing", "correcting", "teleoperation"};
  return names[static_cast<int>(m)];
}

TeachingSession::TeachingSession(const RobotModel& model, Backend& backend, TaskSpacePool pool, LearnOptions learn,
                                 ControllerConfig controller, const CommandGrammar& grammar, SessionOptions opt)
    : model_(model), backend_(backend), pool_(std::move(pool)), learn_(std::move(learn)), grammar_(&grammar), opt_(opt),
      controller_(std::make_unique<Controller>(model, pool_, controller)), data_(model) {
  skill_ = empty_skill(pool_, learn_);
  configured_ = learn_.precision;
}

void TeachingSession::submit(const std::shared_ptr<Background>& job) {
  if (learn_runner) learn_runner([job] { job->run(); });
  else job->run();
}

void TeachingSession::apply_calibration(bool notify) {
  calibration_job_.reset();  // computed from other motions: dropped
  if (!calibrated()) {
    apply_sigma_max(nullptr, notify);
    return;
  }
  auto job = std::make_shared<PendingCalibration>();
  job->pool = calibration_pool();
  job->motions = values_of(calibration_);
  job->opt = learn_;
  job->opt.precision = configured_;
  job->divisor = opt_.calibration_divisor;
  job->notify = notify;
  calibration_job_ = job;
  submit(job);
  finish_background();
}

void TeachingSession::apply_sigma_max(const std::array<double, kNumTaskKinds>* sigma_max, bool notify) {
  learn_.precision = configured_;
  if (sigma_max)
    for (int k = 0; k < kNumTaskKinds; ++k) learn_.precision.kinds[k].sigma_max = (*sigma_max)[k];
  skill_.precision_config = learn_.precision;
  update_precision(skill_);
  ++labels_version_;  // a learning under way gets this precision too
  if (notify && on_skill && skill_.learned()) on_skill(skill_);
}

Reply TeachingSession::start_calibration(double now) {
  if (mode_ != Mode::learning) return reply(false, "Say \"pay attention\" first: the calibration is recorded in learning mode.");
  mode_ = Mode::recording;
  calibrating_ = true;
  samples_.clear();
  record_start_ = now;
  next_sample_ = now;
  tick(now);
  return reply(true, "Move my arm and hand around at random, as far as they go. Say \"stop demonstration\" when you are done.");
}

Reply TeachingSession::stop_calibration(double now) {
  (void)now;
  if (mode_ != Mode::recording || !calibrating_) return reply(false, "I am not recording a calibration motion.");
  mode_ = Mode::learning;
  calibrating_ = false;
  try {
    calibration_.push_back(make_demonstration("motion-" + std::to_string(calibration_.size() + 1), model_, calibration_pool(), samples_, opt_.n_points));
  } catch (const Error& e) {
    return reply(false, std::string("I could not use that motion: ") + e.what());
  }
  if (on_calibration) {
    try {
      on_calibration(calibration_);
    } catch (const std::exception& e) {
      calibration_.pop_back();
      return reply(false, std::string("I could not store that motion, so I did not keep it: ") + e.what());
    }
  }
  apply_calibration(true);
  const int n = static_cast<int>(calibration_.size());
  if (n < 2) return reply(true, "I have recorded calibration motion 1. I need at least one more.");
  // Computed on the learn_runner's thread: said when it is done (finish_background).
  if (calibration_job_) return reply(true, "I have recorded calibration motion " + std::to_string(n) + ".");
  return reply(true, "I have recorded calibration motion " + std::to_string(n) + ": " + variable_from() + ".");
}

std::string TeachingSession::variable_from() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "positions now count as variable from %.1f cm on", 100 * learn_.precision.of(TaskKind::position).sigma_max);
  return buf;
}

void TeachingSession::reset_calibration() {
  calibration_.clear();
  if (on_calibration) on_calibration(calibration_);
  apply_calibration(true);
}

void TeachingSession::restore_calibration(std::vector<Demonstration> motions) {
  // One pool for all of them (any pool: sigma_max is per kind, whichever objects the pool had).
  for (const auto& m : motions)
    if (m.task_spaces != motions.front().task_spaces)
      throw Error("calibration motion '" + m.id + "' was recorded with another task-space pool than '" + motions.front().id + "'");
  calibration_ = std::move(motions);
  apply_calibration(false);
  finish_background(true);  // at start-up: before the first learning
}

bool TeachingSession::discard_demonstration(const std::string& id, const std::string& why) {
  const auto it = find_demonstration(id);
  if (it == demos_.end()) return false;
  demos_.erase(it);
  relearn_after_change();
  say("I could not store demonstration " + std::to_string(demonstration_number(id)) + ", so I did not keep it: " + why);
  return true;
}

std::optional<Reply> TeachingSession::not_now() {
  if (mode_ == Mode::idle || mode_ == Mode::learning) return std::nullopt;
  return reply(false, std::string("Not now: I am ") + mode_name(mode_) + ".");
}

std::vector<Demonstration>::iterator TeachingSession::find_demonstration(const std::string& id) {
  return std::find_if(demos_.begin(), demos_.end(), [&](const Demonstration& d) { return d.id == id; });
}

bool TeachingSession::nothing_to_learn_from() const {
  return std::all_of(demos_.begin(), demos_.end(), [](const Demonstration& d) { return d.excluded; });
}

void TeachingSession::relearn_after_change() {
  learning_.reset();  // learned from other demonstrations than these: dropped
  if (nothing_to_learn_from()) {
    Skill empty = empty_skill(pool_, learn_);
    empty.importance = skill_.importance;  // the labels stay for the next demonstration
    skill_ = std::move(empty);
    dirty_ = false;
  } else {
    dirty_ = true;
    relearn();
  }
}

Reply TeachingSession::delete_demonstration(const std::string& id) {
  if (auto refused = not_now()) return *refused;
  const auto it = find_demonstration(id);
  if (it == demos_.end()) return reply(false, "I have no demonstration '" + id + "'.");
  const size_t position = static_cast<size_t>(it - demos_.begin());
  if (on_delete_demonstration) {
    try {
      on_delete_demonstration(*it, position);
    } catch (const std::exception& e) {
      return reply(false, std::string("I could not delete that demonstration: ") + e.what());
    }
  }
  demos_.erase(it);
  relearn_after_change();
  return reply(true, "I have forgotten demonstration " + std::to_string(demonstration_number(id)) + ".");
}

Reply TeachingSession::exclude_demonstration(const std::string& id, bool excluded) {
  if (auto refused = not_now()) return *refused;
  const auto it = find_demonstration(id);
  if (it == demos_.end()) return reply(false, "I have no demonstration '" + id + "'.");
  const std::string n = std::to_string(demonstration_number(id));
  if (it->excluded == excluded) return reply(true, "Demonstration " + n + (excluded ? " is left out already." : " is learned from already."));
  it->excluded = excluded;
  if (on_exclude_demonstration) {
    try {
      on_exclude_demonstration(*it);
    } catch (const std::exception& e) {
      it->excluded = !excluded;
      return reply(false, std::string("I could not store that: ") + e.what());
    }
  }
  relearn_after_change();
  return reply(true, excluded ? "I leave demonstration " + n + " out." : "I learn from demonstration " + n + " again.");
}

bool TeachingSession::revert_exclusion(const std::string& id, bool excluded, const std::string& why) {
  const auto it = find_demonstration(id);
  if (it == demos_.end() || it->excluded == excluded) return false;
  it->excluded = excluded;
  relearn_after_change();
  // What could not be stored is the change from `excluded`.
  say("I could not store that demonstration " + std::to_string(demonstration_number(id)) + (excluded ? " is learned from" : " is left out") +
      ", so it is as it was: " + why);
  return true;
}

void TeachingSession::reinstate_demonstration(Demonstration d, size_t position, const std::string& why) {
  const std::string id = d.id;
  demos_.insert(demos_.begin() + static_cast<std::ptrdiff_t>(std::min(position, demos_.size())), std::move(d));
  relearn_after_change();
  say("I could not remove demonstration " + std::to_string(demonstration_number(id)) + " from the disk, so I kept it: " + why);
}

bool TeachingSession::discard_calibration_motion(const std::string& id, const std::string& why) {
  const auto it = std::find_if(calibration_.begin(), calibration_.end(), [&](const Demonstration& d) { return d.id == id; });
  if (it == calibration_.end()) return false;
  calibration_.erase(it);
  apply_calibration(false);
  say("I could not store the calibration motion, so I did not keep it: " + why);
  return true;
}

TaskSpacePool TeachingSession::calibration_pool() const {
  return calibration_.empty() ? pool_ : TaskSpacePool::from_names(calibration_.front().task_spaces);
}

void TeachingSession::adopt_pool(TaskSpacePool pool) {
  Skill empty = empty_skill(pool, learn_);
  for (int i = 0; i < pool.size(); ++i)
    if (const int old = pool_.index(pool.spaces()[i].name); old >= 0 && old < static_cast<int>(skill_.importance.size()))
      empty.importance[i] = skill_.importance[old];
  pool_ = std::move(pool);
  controller_ = std::make_unique<Controller>(model_, pool_, controller_->config());
  skill_ = std::move(empty);
  learning_.reset();
  dirty_ = false;
  ++pool_version_;
  ++labels_version_;
}

bool TeachingSession::set_pool(TaskSpacePool pool) {
  if (pool.names() == pool_.names()) {
    next_pool_.reset();
    return true;
  }
  if (demos_.empty() && (mode_ == Mode::idle || mode_ == Mode::learning)) {
    next_pool_.reset();
    adopt_pool(std::move(pool));
    return true;
  }
  next_pool_ = std::move(pool);
  return false;
}

void TeachingSession::set_grammar(std::shared_ptr<const CommandGrammar> grammar) {
  if (!grammar) throw Error("set_grammar: no grammar");
  grammar_ = grammar.get();
  grammar_kept_ = std::move(grammar);
}

Reply TeachingSession::load_skill(Skill skill, std::vector<Demonstration> demos) {
  if (auto refused = not_now()) return *refused;
  std::vector<std::string> learned;
  for (const auto& d : demos) {
    if (d.task_spaces != skill.pool.names()) return reply(false, "I cannot load that skill: demonstration '" + d.id + "' has other task spaces than it.");
    if (!d.excluded) learned.push_back(d.id);
  }
  if (!demos.empty() && learned != skill.demonstrations) return reply(false, "I cannot load that skill: it was not learned from its demonstrations.");
  if (demos.empty() && !skill.learned()) return reply(false, "I cannot load that skill: it has not been learned.");
  const TaskSpacePool base = next_pool_ ? *next_pool_ : pool_;  // the next skill's, after "forget everything"
  forget_deadline_.reset();
  asked_.reset();
  demos_.clear();
  learning_.reset();
  dirty_ = false;
  if (on_forget) on_forget();
  if (skill.pool.names() != pool_.names()) adopt_pool(skill.pool);
  if (skill.pool.names() != base.names()) next_pool_ = base;
  else next_pool_.reset();
  // New ids, the skill's list of them mapped the same way.
  std::map<std::string, std::string> renamed;
  for (auto& d : demos) {
    const std::string id = "demo-" + std::to_string(next_demo_++);
    renamed[d.id] = id;
    d.id = id;
  }
  if (demos.empty()) skill.demonstrations.clear();  // learned elsewhere: none of them is here
  for (auto& id : skill.demonstrations) id = renamed.at(id);  // checked above: each is one of demos
  skill_ = std::move(skill);
  skill_.std_dev.resize(0, 0);  // recomputed from the ProMPs when needed
  ++labels_version_;
  for (auto& d : demos) {
    demos_.push_back(std::move(d));
    if (on_demonstration) on_demonstration(demos_.back());
  }
  may_start_ = mode_ == Mode::learning && demos_.empty();  // another one after "new demonstration", as always
  if (on_skill) on_skill(skill_);
  const size_t n = demos_.size();
  return reply(true, n == 0 ? "I have loaded the skill." : n == 1 ? "I have loaded the skill and its demonstration."
                                                                : "I have loaded the skill and its " + std::to_string(n) + " demonstrations.");
}

Reply TeachingSession::name_object(const Command& c) {
  if (auto refused = not_now()) return *refused;
  if (!on_name_object) return reply(false, "I cannot learn the names of new objects here.");
  const std::vector<std::string> unnamed = ObjectCatalog::unnamed(backend_.state().objects);
  if (unnamed.empty()) return reply(false, "I do not see a new object: every marker I see belongs to an object I know.");
  if (unnamed.size() > 1) {
    std::string list;
    for (size_t i = 0; i < unnamed.size(); ++i)
      list += (i ? (i + 1 == unnamed.size() ? " and " : ", ") : "") + std::to_string(*marker_of_key(unnamed[i]));
    return reply(false, "I see " + std::to_string(unnamed.size()) + " new objects (markers " + list + "): show me one at a time.");
  }
  const std::string refused = on_name_object(unnamed.front(), c);
  if (!refused.empty()) return reply(false, "I could not name it: " + refused);
  std::string text = "The new object is " + c.object_name + ".";
  if (next_pool_) text += " The skill I have keeps its task spaces: say \"forget everything\" to teach one with " + c.object_name + ".";
  return reply(true, text);
}

void TeachingSession::restore(Skill skill, std::vector<Demonstration> demos, int next_demonstration) {
  if (skill.pool.names() != pool_.names()) {
    // Learned before an object was named: it keeps its task spaces; the session's are the next skill's.
    TaskSpacePool next = pool_;
    adopt_pool(skill.pool);
    next_pool_ = std::move(next);
  }
  skill_ = std::move(skill);
  demos_ = std::move(demos);
  dirty_ = false;
  learning_.reset();
  next_demo_ = std::max(next_demo_, next_demonstration);
  for (const auto& d : demos_) next_demo_ = std::max(next_demo_, demonstration_number(d.id) + 1);
}

int demonstration_number(const std::string& id) {
  int n = 0;
  char tail = 0;
  return std::sscanf(id.c_str(), "demo-%d%c", &n, &tail) == 1 && n > 0 ? n : 0;
}

std::vector<std::string> TeachingSession::take_events() {
  std::vector<std::string> out;
  out.swap(events_);
  return out;
}

void TeachingSession::say(const std::string& text) {
  backend_.say(text);
  events_.push_back(text);
}

Reply TeachingSession::reply(bool ok, const std::string& text) {
  backend_.say(text);
  return {ok, text, mode_};
}

Reply TeachingSession::command(const std::string& text, double now) { return apply(grammar_->parse(text), now); }

bool TeachingSession::relearn(bool wait) {
  if (!dirty_ && skill_.learned()) return true;
  if (nothing_to_learn_from()) return false;
  if (dirty_ && !learning_) {
    auto job = std::make_shared<PendingLearn>();
    job->pool = pool_;
    job->demos = learned_from(demos_);
    job->opt = learn_;
    job->labels.pool = pool_;
    job->labels.importance = skill_.importance;
    job->labels.corrections = skill_.corrections;
    job->labels_version = labels_version_;
    learning_ = job;
    submit(job);
  }
  finish_background(wait);
  return wait ? !dirty_ && skill_.learned() : skill_.learned() || learning_;
}

std::vector<std::shared_future<void>> TeachingSession::background() const {
  std::vector<std::shared_future<void>> out;
  if (calibration_job_) out.push_back(calibration_job_->done);
  if (learning_) out.push_back(learning_->done);
  return out;
}

bool TeachingSession::finish_background(bool wait) {
  // The calibration first: a learning finished after it takes its sigma_max.
  if (calibration_job_ && (wait || calibration_job_->ready())) {
    const std::shared_ptr<PendingCalibration> job = std::move(calibration_job_);
    job->finish();
    if (job->error.empty()) {
      apply_sigma_max(&job->sigma_max, job->notify);
      if (learn_runner) say("Calibrated: " + variable_from() + ".");
    } else {
      say("I could not calibrate from the motions: " + job->error);
    }
  }
  if (!learning_) return !dirty_;
  if (wait) learning_->finish();  // still queued: here and now; else it runs, and this waits for its end
  else if (!learning_->ready()) return false;
  const std::shared_ptr<PendingLearn> job = std::move(learning_);
  if (!job->error.empty()) {
    say("I could not learn from the demonstrations: " + job->error);
    dirty_ = false;  // not again until they change
    return false;
  }
  Skill s = std::move(*job->skill);
  if (job->labels_version != labels_version_) {  // labelled, corrected or calibrated meanwhile: those apply
    s.importance = skill_.importance;
    s.corrections = skill_.corrections;
    s.precision_config = learn_.precision;
    update_precision(s);
  }
  skill_ = std::move(s);
  dirty_ = false;
  if (on_skill) on_skill(skill_);
  return true;
}

std::string TeachingSession::relax_arms() {
  std::string refused = backend_.relax_arm(Hand::right);
  if (refused.empty()) refused = backend_.relax_arm(Hand::left);
  if (!refused.empty()) {  // both arms or neither: the one that did relax is held again
    backend_.hold_arm(Hand::right);
    backend_.hold_arm(Hand::left);
  }
  return refused;
}

void TeachingSession::finish_reproduction(const std::string& why) {
  plan_.reset();
  correction_.reset();
  backend_.hold_arm(Hand::right);
  backend_.hold_arm(Hand::left);
  mode_ = return_mode_;
  if (!why.empty()) say(why);
  if (mode_ == Mode::learning)
    if (const std::string refused = relax_arms(); !refused.empty()) say("I cannot relax my arms: " + refused + ".");
}

Reply TeachingSession::start_reproduction(double now) {
  if (!relearn(true) && !skill_.learned()) return reply(false, "I have not learned anything yet. Show me first.");
  const RobotSnapshot s = backend_.state();
  if (!s.healthy) return reply(false, "I cannot move now: " + s.status);
  scene_ = s.objects;
  controller_->set_torso(s.torso);
  plan_ = plan_from_snapshot(model_, data_, pool_, skill_, s);
  std::string missing;
  for (const auto& o : pool_.objects())
    if (!scene_.count(o)) missing += (missing.empty() ? "" : " and the ") + o;
  return_mode_ = mode_ == Mode::correcting ? return_mode_ : mode_;
  backend_.hold_arm(Hand::right);
  backend_.hold_arm(Hand::left);
  mode_ = Mode::reproducing;
  repro_start_ = now;
  q_history_.clear();
  std::string text = "Watch this.";
  if (!missing.empty()) {
    std::string spoken = missing;
    for (auto& ch : spoken)
      if (ch == '_') ch = ' ';
    text = "I cannot see the " + spoken + ", so I ignore it. " + text;
  }
  return reply(true, text);
}

std::optional<double> TeachingSession::reproduction_time(double now) const {
  if (mode_ == Mode::reproducing) return now - repro_start_;
  if (mode_ == Mode::correcting) return t_cor_;
  return std::nullopt;
}

Reply TeachingSession::apply(const Command& c, double now) { return apply(c, now, std::nullopt); }

std::optional<Question> TeachingSession::question() const {
  if (asked_) return Question{"Did you say \"" + asked_->command.text + "\"?", {"yes", "no"}};
  if (forget_deadline_) return Question{"Do you really want me to forget everything?", {"yes", "no"}};
  if (mode_ == Mode::correcting && correction_) {
    if (!hand_chosen_) return Question{"Stopped. Which hand?", {"the right hand", "the left hand", "continue"}};
    return Question{std::string("Move my ") + (correction_->hand == Hand::right ? "right" : "left") + " hand, then say how it is.",
                    {"like this", "not like this", "continue"}};
  }
  return std::nullopt;
}

Reply TeachingSession::ask(const Command& c, double now) {
  forget_deadline_.reset();  // one question at a time: this one is the latest
  asked_ = Asked{c, person_now(now) + opt_.confirm_timeout};
  return reply(true, "Did you say \"" + c.text + "\"?");
}

Reply TeachingSession::apply(const Command& c, double now, std::optional<double> said_at) {
  if (asked_) {  // "Did you say ...?": yes applies it, anything else drops it
    const Command asked = std::move(asked_->command);
    asked_.reset();
    if (c.type == CommandType::yes) return apply(asked, now, std::nullopt);
    if (c.type == CommandType::no) return reply(true, "Okay, I did nothing.");
  }
  // "stop" wins over everything.
  if (c.type == CommandType::stop) {
    if (mode_ == Mode::reproducing && plan_) {
      const double at = said_at ? std::clamp(*said_at, repro_start_, now) : now;
      t_cor_ = at - repro_start_;
      Eigen::VectorXd q = backend_.state().q;
      if (said_at)  // the arm's configuration when the teacher began to say "stop"
        for (const auto& [t, qt] : q_history_)
          if (t <= at + 1e-9) q = qt;
      Correction corr;
      targets_at(*plan_, std::min(t_cor_, plan_->duration), targets_);
      corr.t = skill_time_at(*plan_, t_cor_);  // the skill's time (differs from t_cor_ with Timing::phase)
      corr.desired = targets_.y;
      PoolValues pv;
      evaluate(model_, data_, pool_, q, scene_, &targets_.y, pv, false);
      corr.stopped = pv.y;
      correction_ = corr;
      hand_chosen_ = false;
      backend_.hold_arm(Hand::right);
      backend_.hold_arm(Hand::left);
      mode_ = Mode::correcting;
      return reply(true, "Stopped. Which hand?");
    }
    if (mode_ == Mode::teleoperation) {
      twist_ = BaseTwist{};
      backend_.command_base(twist_, opt_.deadman);
      mode_ = Mode::idle;
      return reply(true, "Stopped.");
    }
    if (mode_ == Mode::recording) return reply(false, "I am recording. Say \"stop demonstration\" to end it.");
    return reply(false, "I am not moving.");
  }
  if (forget_deadline_ && c.type != CommandType::yes && c.type != CommandType::no) forget_deadline_.reset();
  switch (c.type) {
    case CommandType::enter_learning:
      if (mode_ != Mode::idle) return reply(false, std::string("I cannot start learning while ") + mode_name(mode_) + ".");
      if (const std::string refused = relax_arms(); !refused.empty()) return reply(false, "I cannot relax my arms: " + refused + ".");
      mode_ = Mode::learning;
      may_start_ = true;
      return reply(true, "You have my attention.");
    case CommandType::leave_learning:
      if (mode_ != Mode::learning) return reply(false, "I am not in learning mode.");
      relearn();
      mode_ = Mode::idle;
      backend_.hold_arm(Hand::right);
      backend_.hold_arm(Hand::left);
      return reply(true, demos_.empty() ? "Okay." : "Okay, I have learned from " + std::to_string(learned_from(demos_).size()) + " demonstrations.");
    case CommandType::new_demonstration:
      if (mode_ != Mode::learning) return reply(false, "Say \"pay attention\" first: demonstrations are given in learning mode.");
      may_start_ = true;
      return reply(true, "Ready for a new demonstration.");
    case CommandType::start_demonstration:
      if (mode_ != Mode::learning) return reply(false, "Say \"pay attention\" first: demonstrations are given in learning mode.");
      if (!may_start_) return reply(false, "Say \"new demonstration\" first.");
      mode_ = Mode::recording;
      may_start_ = false;
      samples_.clear();
      record_start_ = now;
      next_sample_ = now;
      tick(now);  // the first sample at the start
      return reply(true, "Recording.");
    case CommandType::stop_demonstration: {
      if (mode_ != Mode::recording) return reply(false, "I am not recording.");
      if (calibrating_) return stop_calibration(now);
      mode_ = Mode::learning;
      const int n = next_demo_;
      try {
        demos_.push_back(make_demonstration("demo-" + std::to_string(n), model_, pool_, samples_, opt_.n_points));
      } catch (const Error& e) {
        return reply(false, std::string("I could not use that demonstration: ") + e.what());
      }
      // Stored before it counts: a demonstration that cannot be stored changes nothing in memory.
      if (on_demonstration) {
        try {
          on_demonstration(demos_.back());
        } catch (const std::exception& e) {
          demos_.pop_back();
          may_start_ = true;
          return reply(false, std::string("I could not store that demonstration, so I did not keep it: ") + e.what());
        }
      }
      ++next_demo_;  // ids are never reused, not even after "forget everything"
      relearn_after_change();  // the skill (and its precision) follows every demonstration at once
      return reply(true, "I have recorded demonstration " + std::to_string(n) + ".");
    }
    case CommandType::forget_everything:
      if (auto refused = not_now()) return *refused;
      forget_deadline_ = person_now(now) + opt_.confirm_timeout;
      return reply(true, "Do you really want me to forget everything?");
    case CommandType::yes:
      if (!forget_deadline_) return reply(false, "There is nothing to confirm.");
      forget_deadline_.reset();
      demos_.clear();
      skill_ = empty_skill(pool_, learn_);
      dirty_ = false;
      learning_.reset();
      if (next_pool_) {  // an object named under the old skill joins the next one
        adopt_pool(std::move(*next_pool_));
        next_pool_.reset();
      }
      may_start_ = mode_ == Mode::learning;
      if (on_forget) on_forget();
      return reply(true, "I have forgotten everything.");
    case CommandType::no:
      if (!forget_deadline_) return reply(false, "There is nothing to confirm.");
      forget_deadline_.reset();
      return reply(true, "Okay, I keep everything.");
    case CommandType::imitate:
      if (auto refused = not_now()) return *refused;
      return start_reproduction(now);
    case CommandType::select_task_space: {
      // Labels belong to the skill and are kept for when it is (re)learned.
      std::vector<std::string> names;
      try {
        names = set_importance(skill_, c.selection, c.importance);
        ++labels_version_;
      } catch (const Error& e) {
        const auto& waiting = next_pool_ ? next_pool_->objects() : std::vector<std::string>{};
        if (std::find(waiting.begin(), waiting.end(), c.selection.subject) != waiting.end())  // named under this skill
          return reply(false, "The skill I have was taught before I knew that object: say \"forget everything\" to teach one with it.");
        return reply(false, e.what());
      }
      if (on_skill && skill_.learned()) on_skill(skill_);
      return reply(true, "Okay: " + c.text + ".");
    }
    case CommandType::choose_hand:
      if (mode_ != Mode::correcting) return reply(false, "I only ask for a hand when I am stopped for a correction.");
      if (const std::string refused = backend_.relax_arm(*c.hand); !refused.empty())
        return reply(false, std::string("I cannot relax my ") + (*c.hand == Hand::right ? "right" : "left") + " arm: " + refused + ".");
      correction_->hand = *c.hand;
      hand_chosen_ = true;
      return reply(true, std::string("Move my ") + (*c.hand == Hand::right ? "right" : "left") + " hand.");
    case CommandType::like_this:
    case CommandType::not_like_this: {
      if (mode_ != Mode::correcting || !hand_chosen_) return reply(false, "Stop me and choose a hand first.");
      const RobotSnapshot s = backend_.state();
      PoolValues pv;
      evaluate(model_, data_, pool_, s.q, scene_, &correction_->desired, pv, false);
      correction_->examples.push_back({pv.y, c.type == CommandType::like_this});
      return reply(true, c.type == CommandType::like_this ? "Like this. Got it." : "Not like this. Got it.");
    }
    case CommandType::continue_reproduction: {
      if (mode_ != Mode::correcting || !plan_) return reply(false, "There is nothing to continue.");
      std::string text = "Continuing.";
      if (!correction_->examples.empty()) {
        (void)add_correction(skill_, *correction_);
        ++labels_version_;
        if (on_skill) on_skill(skill_);
        for (int i = 0; i < pool_.size(); ++i) {
          if (plan_->active[i]) plan_->precision.col(i) = skill_.precision.col(i);
          else plan_->precision.col(i).setZero();
        }
        text = "Thank you, I have learned from the correction. Continuing.";
      }
      correction_.reset();
      backend_.hold_arm(Hand::right);
      backend_.hold_arm(Hand::left);
      mode_ = Mode::reproducing;
      repro_start_ = now - t_cor_;
      return reply(true, text);
    }
    case CommandType::move:
    case CommandType::turn: {
      if (mode_ != Mode::idle && mode_ != Mode::teleoperation)
        return reply(false, "I only drive when I am not learning or demonstrating.");
      twist_ = BaseTwist{};
      const double v = opt_.base_speed[speed_], w = opt_.turn_speed[speed_];
      if (c.type == CommandType::move) {
        if (c.direction == Direction::forward) twist_.vx = v;
        if (c.direction == Direction::backward) twist_.vx = -v;
        if (c.direction == Direction::left) twist_.vy = v;
        if (c.direction == Direction::right) twist_.vy = -v;
      } else {
        twist_.wz = c.direction == Direction::left ? w : -w;
      }
      stepping_ = c.step;
      step_start_ = now;
      mode_ = Mode::teleoperation;
      tick(now);
      return reply(true, c.step ? "Moving a step." : "Moving. Say \"stop\" to stop.");
    }
    case CommandType::name_object:
      return name_object(c);
    case CommandType::set_speed:
      speed_ = static_cast<int>(c.speed);
      return reply(true, c.speed == Speed::full ? "Full speed." : c.speed == Speed::half ? "Half speed." : "Low speed.");
    case CommandType::stop:
      break;
  }
  return reply(false, "I did not understand that.");
}

void TeachingSession::tick(double now) {
  finish_background();  // a learning done on the learn_runner's thread becomes the skill here
  if (mode_ != Mode::reproducing) ref_time_.reset();
  const double person = person_now(now);
  if (forget_deadline_ && person > *forget_deadline_) {
    forget_deadline_.reset();
    say("I did not hear yes, so I keep everything.");
  }
  if (asked_ && person > asked_->deadline) {
    say("I did not hear yes, so I did not do \"" + asked_->command.text + "\".");
    asked_.reset();
  }
  switch (mode_) {
    case Mode::recording:
      if (now + 1e-9 >= next_sample_) {
        const RobotSnapshot s = backend_.state();
        Sample smp;
        smp.t = now - record_start_;
        smp.q = s.q;
        smp.qd = s.qd;
        smp.torso = s.torso;
        smp.objects = s.objects;
        if (!samples_.empty() && !(smp.t > samples_.back().t)) break;
        samples_.push_back(std::move(smp));
        next_sample_ += opt_.sample_period;
      }
      break;
    case Mode::reproducing: {
      const double t = now - repro_start_;
      if (t > plan_->duration + opt_.reproduction_tail) {
        finish_reproduction("That is what I have learned.");
        break;
      }
      const RobotSnapshot s = backend_.state();
      if (!s.healthy) {
        finish_reproduction("I stopped: " + s.status);
        break;
      }
      if (q_history_.empty() || now - q_history_.back().first >= 0.01) {
        q_history_.emplace_back(now, s.q);
        while (now - q_history_.front().first > 5.0) q_history_.pop_front();
      }
      targets_at(*plan_, t, targets_);
      if (backend_.torque_controlled()) {
        backend_.command_torques(controller_->step(s.q, s.qd, scene_, targets_).tau);
        break;
      }
      // A position-controlled robot (the PR2's arm controllers over ROS): the controller's joint
      // accelerations are integrated into a reference state, and the robot's own joint controllers
      // follow it. The reference starts from the measured state (at the start and after a correction)
      // and never strays far from it: an arm that does not follow stops the reproduction.
      if (!ref_time_) {
        ref_q_ = s.q;
        ref_qd_ = Eigen::VectorXd::Zero(s.q.size());
        ref_time_ = now;
      }
      const double dt = std::clamp(now - *ref_time_, 0.0, 0.05);
      ref_time_ = now;
      if ((ref_q_ - s.q).cwiseAbs().maxCoeff() > opt_.max_tracking_error) {
        finish_reproduction("I stopped: my arm does not follow my commands.");
        break;
      }
      const ControlOutput& out = controller_->step(ref_q_, ref_qd_, scene_, targets_);
      ref_qd_ += dt * out.qdd;
      ref_q_ += dt * ref_qd_;
      backend_.command_joint_targets(ref_q_, ref_qd_);
      break;
    }
    case Mode::teleoperation: {
      BaseTwist tw = twist_;
      if (stepping_) {
        const double u = (now - step_start_) / opt_.step_duration;
        if (u >= 1.0) {
          backend_.command_base(BaseTwist{}, opt_.deadman);
          mode_ = Mode::idle;
          say("Done.");
          break;
        }
        // A sine acceleration profile: the velocity rises and falls smoothly, (1 - cos 2 pi u) / 2.
        const double f = 0.5 * (1.0 - std::cos(2 * M_PI * u));
        tw.vx *= f;
        tw.vy *= f;
        tw.wz *= f;
      }
      backend_.command_base(tw, opt_.deadman);
      break;
    }
    default:
      break;
  }
}

}  // namespace lfd
