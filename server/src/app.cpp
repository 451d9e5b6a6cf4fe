#include "lfd/server/app.hpp"
#include "lfd/server/recognizer_process.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <tuple>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/guard.hpp"

namespace lfd::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

HttpResponse error(int status, const std::string& what, const json& detail = nullptr) { return error_response(status, what, detail); }

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A request that may change the state, counted when it starts and when it ends (GET /state's cached
// frame is used only when the count is the one it was made at). Null: not counted.
struct Mutation {
  std::atomic<long>* count;
  explicit Mutation(std::atomic<long>* c) : count(c) {
    if (count) ++*count;
  }
  ~Mutation() {
    if (count) ++*count;
  }
  Mutation(const Mutation&) = delete;
  Mutation& operator=(const Mutation&) = delete;
};

// A cell index from a request: an integer (no fraction, no truncation of 4294967298) in 1 .. 99.
int cell_index(const json& v, const std::string& what) {
  if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 99 || (v.is_number_unsigned() && v.get<unsigned long long>() > 99))
    throw Error(what + " must be [column, row] with integers 1 .. 99", "{\"blue_block\": [2, 5]}");
  return static_cast<int>(v.get<long long>());
}

// The body of PUT /sim/scene: block names to [column, row] (lfd::Error, a 400, naming what is wrong).
BlockMoves block_moves(const json& b) {
  if (!b.is_object() || b.empty()) throw Error("the body must map block names to cells", "{\"blue_block\": [2, 5]}");
  BlockMoves moves;
  for (auto it = b.begin(); it != b.end(); ++it) {
    const json& v = it.value();
    if (!v.is_array() || v.size() != 2) throw Error("cell of '" + it.key() + "' must be [column, row]", "{\"blue_block\": [2, 5]}");
    moves.push_back({it.key(), {cell_index(v[0], "cell of '" + it.key() + "'"), cell_index(v[1], "cell of '" + it.key() + "'")}});
  }
  return moves;
}

}  // namespace

App::App(AppOptions opt) : App(opt, make_robot(opt)) {}

App::App(AppOptions opt, Robot robot)
    : opt_(std::move(opt)), cfg_(load_config(opt_.config_path)), parts_(std::move(robot)), model_(*parts_.model),
      named_(opt_.data_dir, cfg_.objects, *parts_.backend), robot_(&named_.backend()), simulator_(parts_.simulator.get()),
      loop_({parts_.loop_speed}, [this] { tick_once(); }, [this](const std::string& what) { tick_failed(what); },
            simulator_->time() ? std::function<double()>([this] { return *simulator_->time(); }) : nullptr),
      data_(model_), store_(opt_.data_dir, loop_, [this](const std::string& text) { event({{"type", "said"}, {"text", text}}); }) {
  opt_.backend = parts_.kind;
  if (opt_.backend == "ros") opt_.robot_loudspeaker = true;
  token_ = store_.token();
  const TaskSpacePool pool = TaskSpacePool::full(named_.catalog().names());  // configured and named objects
  const auto grammar = named_.grammar();
  SessionOptions so;
  // People answer questions by the wall clock, whatever speed the simulation runs at.
  so.person_clock = [t0 = std::chrono::steady_clock::now()] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  session_ = std::make_unique<TeachingSession>(model_, *robot_, pool, cfg_.learn, cfg_.controller, *grammar, so);
  session_->set_grammar(grammar);
  session_->learn_runner = [this](std::function<void()> job) { learner_.submit(std::move(job)); };
  session_->on_name_object = [this](const std::string& marker, const Command& c) { return name_object(marker, c); };
  build_routes();
  SessionStore::Then then;
  then.demonstration = [this](const Demonstration& d) { event({{"type", "demonstration"}, {"id", d.id}, {"duration", d.duration}}); };
  then.skill = [this](const Skill& s) {
    ++skill_version_;
    event({{"type", "skill"}, {"demonstrations", s.demonstrations.size()}});
  };
  then.calibration = [this](const std::vector<Demonstration>& motions) { event({{"type", "calibration"}, {"motions", motions.size()}}); };
  then.deleted = [this](const Demonstration& d) {
    ++skill_version_;  // relearned without it (or empty), also when no skill is left to store
    event({{"type", "demonstration_deleted"}, {"id", d.id}});
  };
  then.excluded = [this](const Demonstration& d) {
    ++skill_version_;  // relearned without it (or with it again)
    event({{"type", "demonstration_excluded"}, {"id", d.id}, {"excluded", d.excluded}});
  };
  then.forget = [this] {
    if (!skill_name_.empty()) keep_held(std::nullopt);
    skill_name_.clear();  // nothing held now: no name
    ++skill_version_;
    event({{"type", "forgotten"}});
  };
  store_.attach(*session_, pool, cfg_.learn, std::move(then));
  refresh_instructions();
  if (!named_.kept_aside().empty()) event({{"type", "said"}, {"text", "I did not use the stored file " + named_.kept_aside() + "."}});
  last_reproduction_ = store_.restored_reproduction();  // GET /reproductions/last has it after a restart
  // The library skill held before the restart: its name, saved if the session holds what it held then.
  if (const auto held = skills_.held()) {
    skill_name_ = held->name;
    if (held->fingerprint == skill_fingerprint()) saved_version_ = skill_version_.load();
  }
}

json App::skill_fingerprint() const {
  json demos = json::array(), labels = json::array();
  for (const auto& d : session_->demonstrations()) demos.push_back({d.id, d.excluded});
  for (const auto i : session_->skill().importance) labels.push_back(importance_name(i));
  return {{"demonstrations", demos}, {"importance", labels}, {"corrections", session_->skill().corrections.size()},
          {"learned", session_->skill().learned()}};
}

void App::keep_held(const std::optional<SkillLibrary::Held>& held) {
  try {
    if (held) skills_.hold(*held);
    else skills_.release();
  } catch (const Error& e) {
    event({{"type", "said"}, {"text", std::string("I could not remember which skill I hold: ") + e.what()}});
  }
}

App::~App() { stop(); }

json App::sim_scene() {
  json scene = simulator_->scene();
  const ObjectCatalog names = named_.catalog();
  if (names.named().empty()) return scene;
  for (const char* k : {"cells", "true_objects"}) {
    if (!scene.contains(k) || !scene[k].is_object()) continue;
    json renamed = json::object();
    for (auto it = scene[k].begin(); it != scene[k].end(); ++it) renamed[names.name_of(it.key())] = it.value();
    scene[k] = std::move(renamed);
  }
  if (scene.contains("target_of") && scene["target_of"].is_string()) scene["target_of"] = names.name_of(scene["target_of"].get<std::string>());
  return scene;
}

void App::refresh_instructions() {
  const std::pair<long, long> for_now{session_->pool_version(), named_.version()};
  if (for_now == instructions_for_) return;
  instructions_for_ = for_now;
  const TaskSpacePool& pool = session_->pool();
  const CommandGrammar& grammar = session_->grammar();
  instructions_ = json::object();
  for (int i = 0; i < pool.size(); ++i) {
    json& in = instructions_[pool.spaces()[i].name] = json::object();
    for (Importance imp : {Importance::important, Importance::very_important, Importance::unimportant})
      if (const auto found = grammar.instruction(pool, i, imp))
        in[importance_name(imp)] = {{"sentence", found->sentence}, {"task_spaces", found->task_spaces}};
  }
  instruction_groups_ = instruction_groups_view(grammar, pool);
}

bool App::has_demonstration(const std::string& id) const {
  const auto& demos = session_->demonstrations();
  return std::any_of(demos.begin(), demos.end(), [&](const Demonstration& d) { return d.id == id; });
}

bool App::skill_unsaved() const {
  const bool something = !session_->demonstrations().empty() || session_->skill().learned();
  return something && (skill_name_.empty() || saved_version_ != skill_version_.load());
}

HttpResponse App::skills_route(const HttpRequest& req, const std::string& rest) {
  const size_t slash = rest.find('/');
  const std::string name = rest.substr(0, slash), action = slash == std::string::npos ? "" : rest.substr(slash + 1);
  try {
    SkillLibrary::check_name(name);
  } catch (const Error& e) {
    return error(400, e.what(), e.accepted());
  }
  if (req.method == "GET" && action.empty()) {  // download
    try {
      return json_response(200, skills_.document(name));
    } catch (const Error& e) {
      return error(skills_.contains(name) ? 500 : 404, e.what(), e.accepted());
    }
  }
  if (req.method == "PUT" && action.empty()) {  // upload
    const json body = body_json(req);
    try {
      skills_.upload(name, body);
    } catch (const Error& e) {
      return error(400, std::string("not a skill: ") + e.what(), e.accepted().empty() ? "GET /api/v1/skills/{name}'s answer, or a skill.json" : e.accepted());
    }
    return json_response(200, {{"name", name}, {"stored", true}});
  }
  if (req.method == "DELETE" && action.empty()) {
    if (!skills_.remove(name)) return error(404, "no skill '" + name + "'", "a name from GET /api/v1/skills");
    const bool was_held = loop_.run([&] {
      if (skill_name_ != name) return false;
      skill_name_.clear();
      return true;
    });
    if (was_held) keep_held(std::nullopt);
    return json_response(200, {{"name", name}, {"removed", true}});
  }
  if (req.method == "POST" && action == "save") {
    StoredSkill s;
    s.name = name;
    await_pending();  // the skill of every demonstration so far (learned off the loop)
    const bool something = loop_.run([&] {
      s.skill = session_->skill();
      for (const auto& d : session_->demonstrations()) s.demonstrations.push_back(d);
      return !s.demonstrations.empty() || s.skill.learned();
    });
    if (!something) return error(409, "there is no skill to save yet", "demonstrate first");
    const long version = skill_version_.load();
    try {
      skills_.save(s);
    } catch (const Error& e) {
      return error(507, std::string("I could not store the skill: ") + e.what());
    }
    const json fingerprint = loop_.run([&] {
      skill_name_ = name;
      saved_version_ = version;
      return skill_fingerprint();
    });
    keep_held(SkillLibrary::Held{name, fingerprint});
    const std::string said = "I have saved the skill as " + name + ".";
    loop_.run([&] { robot_->say(said); });
    event({{"type", "said"}, {"text", said}});
    return json_response(200, {{"name", name}, {"demonstrations", s.demonstrations.size()}, {"reply", said}});
  }
  if (req.method == "POST" && action == "load") {
    const json body = req.body.empty() ? json::object() : body_json(req);
    const bool discard = body.is_object() && body.value("discard", false) == true;
    StoredSkill s;
    json loaded;  // the fingerprint of the skill loaded
    try {
      s = skills_.read(name);
    } catch (const Error& e) {
      return error(skills_.contains(name) ? 409 : 404, e.what(), e.accepted());
    }
    const auto [r, unstored] = on_loop_stored([&]() -> json {
      if (skill_unsaved() && !discard)
        return {{"accepted", false}, {"unsaved", true},
                {"reply", "The skill I have is not saved: save it first, or load with {\"discard\": true} to forget it."}};
      const Reply rep = session_->load_skill(std::move(s.skill), std::move(s.demonstrations));
      if (rep.accepted) {
        skill_name_ = name;
        saved_version_ = skill_version_.load();
        loaded = skill_fingerprint();
      }
      return {{"accepted", rep.accepted}, {"reply", rep.text}, {"demonstrations", session_->demonstrations().size()}, {"mode", mode_name(session_->mode())}};
    });
    if (!loaded.is_null()) keep_held(SkillLibrary::Held{name, loaded});
    if (!unstored.empty()) return error(507, "I could not store the loaded demonstrations: " + unstored, r);
    if (!r["accepted"].get<bool>()) return error(409, r["reply"].get<std::string>(), r);
    event({{"type", "said"}, {"text", r["reply"]}});
    return json_response(200, r);
  }
  return error(404, "no such skills route", "GET|PUT|DELETE /skills/{name}, POST /skills/{name}/save, POST /skills/{name}/load");
}

std::string App::name_object(const std::string& marker, const Command& c) {
  NamedObject named;
  try {
    named = named_.name(marker, c.object_name);
  } catch (const std::exception& e) {
    return e.what();
  }
  session_->set_grammar(named_.grammar());
  const bool now = session_->set_pool(TaskSpacePool::full(named_.catalog().names()));
  refresh_instructions();  // the publisher sends the precision view again (it watches named_.version())
  event({{"type", "object_named"}, {"name", named.name}, {"spoken", named.spoken}, {"marker", named.marker}, {"in_pool", now}});
  return "";
}

void App::start() {
  if (running_.exchange(true)) return;
  loop_.start();
  publisher_ = std::thread([this] { publish_loop(); });
  speaker_ = std::thread([this] { speech_loop(); });
}

void App::stop() {
  experiments_.stop();
  if (!running_.exchange(false)) return;
  speech_cv_.notify_all();
  if (speaker_.joinable()) speaker_.join();
  if (publisher_.joinable()) publisher_.join();
  hub_.close_all();
  loop_.stop();
}

template <class F>
auto App::on_loop_stored(F f) -> std::pair<decltype(f()), std::string> {
  auto [result, writes, learning] = loop_.run([&] {
    store_.forget_kept();  // what ticks stored is not this request's to wait for
    auto r = f();
    return std::tuple{std::move(r), store_.take(), session_->background()};
  });
  await_background(learning);
  std::string unstored = store_.wait(writes);
  if (!unstored.empty()) await_pending();  // what its undoing relearned
  return {std::move(result), std::move(unstored)};
}

void App::await_pending() { await_background(loop_.run([this] { return session_->background(); })); }

void App::await_background(const std::vector<std::shared_future<void>>& jobs) {
  if (jobs.empty()) return;
  for (const auto& j : jobs) j.wait();
  loop_.run([this] { session_->finish_background(); });
}

double App::robot_time() const {
  if (const auto t = simulator_->time()) return *t;
  return robot_->state().time;
}

void App::tick_once() {
  simulator_->before_tick();
  const double now = robot_time();
  session_->tick(now);
  // What went wrong (or right again) with the robot is said, like the session's replies.
  for (auto& f : robot_->take_faults()) {
    robot_->say(f);
    event({{"type", "said"}, {"text", f}});
  }
  // The reproduction's task-space trajectory at 100 Hz (for the trajectories view).
  if (const auto t = session_->reproduction_time(now); t && session_->mode() == Mode::reproducing && now >= next_record_) {
    const RobotSnapshot s = robot_->state();
    PoolValues pv;
    evaluate(model_, data_, session_->pool(), s.q, s.objects, recording_.values.empty() ? nullptr : &recording_.values.back(), pv, false);
    recording_.times.push_back(skill_time_at(*session_->plan(), *t));  // on the skill's time axis, as its band
    recording_.values.push_back(pv.y);
    next_record_ = now + 0.01;
  }
  for (auto& said : session_->take_events()) event({{"type", "said"}, {"text", said}});
  simulator_->after_tick();
  const Mode m = session_->mode();
  if (m == Mode::reproducing && last_mode_ != Mode::reproducing && last_mode_ != Mode::correcting) {
    simulator_->clear_drawing();
    recording_ = {};
    next_record_ = 0;
  }
  if (last_mode_ == Mode::reproducing && m != Mode::reproducing && m != Mode::correcting) finish_reproduction_result();
  last_mode_ = m;
}

void App::event(json e) {
  // What the robot says is also spoken (synthesized for the stream's clients).
  std::string speak;
  if (e["type"] == "said") speak = e["text"].get<std::string>();
  if (e["type"] == "command" && e["result"].contains("reply")) speak = e["result"]["reply"].get<std::string>();
  if (!speak.empty()) {
    std::lock_guard<std::mutex> lock(speech_mu_);
    // espeak-ng at 165 words/min (speech_loop) says ~15 characters a second; 12 and a second's start
    // leave room for a slower voice and sound_play's queue.
    const auto now = std::chrono::steady_clock::now();
    robot_voice_until_ = std::max(robot_voice_until_, now) +
                         std::chrono::milliseconds(1000 + static_cast<long>(1000.0 * static_cast<double>(speak.size()) / 12.0));
    to_speak_.push_back(speak);
    if (to_speak_.size() > 8) to_speak_.pop_front();  // never fall far behind
    speech_cv_.notify_one();
  }
  std::lock_guard<std::mutex> lock(events_mu_);
  e["seq"] = next_seq_++;
  events_.push_back(std::move(e));
  if (events_.size() > 500) events_.pop_front();
}

void App::tick_failed(const std::string& what) {
  // The loop's top-level guard: say it, stop what moves, keep ticking (the arms stay held).
  if (tick_failures_++ < 5 || tick_failures_ % 1000 == 0)
    std::fprintf(stderr, "lfd-server: control tick failed (%ld times): %s\n", tick_failures_, what.c_str());
  const Mode m = session_->mode();
  if (m == Mode::reproducing || m == Mode::teleoperation || m == Mode::correcting) {
    try {
      session_->command("stop", robot_time());
    } catch (const std::exception&) {
    }
    event({{"type", "said"}, {"text", "Something went wrong in my control loop (" + what + "), so I stopped."}});
  }
}

json App::loop_stats(bool reset) { return loop_.stats(reset); }

void App::commanding_client_gone() {
  loop_.run([this] {
    if (session_->mode() != Mode::teleoperation) return;
    session_->command("stop", robot_time());
    const std::string why = "The dashboard that drove me is gone, so I stopped.";
    robot_->say(why);
    event({{"type", "said"}, {"text", why}});
  });
}

json App::events_since(long since) {
  std::lock_guard<std::mutex> lock(events_mu_);
  json out = json::array();
  for (const auto& e : events_)
    if (e["seq"].get<long>() > since) out.push_back(e);
  return out;
}

void App::finish_reproduction_result() {
  const json r = reproduction_result(sim_scene(), simulator_->strokes(), robot_time());
  last_reproduction_ = r;
  store_.store_reproduction(r);
  ++reproductions_;
  {
    std::lock_guard<std::mutex> lock(views_mu_);
    last_recording_ = std::move(recording_);
  }
  recording_ = {};
  ++recording_version_;
  event({{"type", "reproduction"}, {"result", r}});
}

json App::health_json() const {
  // The server answers; the robot it runs may not (a ROS robot not connected, a stale state). From the
  // last stream frame (at most 1/stream_rate old): a flood of /health must not copy robot snapshots
  // under the lock the control loop takes every tick.
  json robot;
  {
    std::lock_guard<std::mutex> lock(state_cache_mu_);
    robot = state_cache_.robot;
  }
  if (robot.is_null()) {  // before the first frame
    const RobotSnapshot r = robot_->state();
    robot = {{"healthy", r.healthy}, {"status", r.status}};
  }
  return {{"ok", true}, {"backend", opt_.backend}, {"robot", std::move(robot)}};
}

namespace {
long left_out(const std::vector<Demonstration>& demos) {
  return std::count_if(demos.begin(), demos.end(), [](const Demonstration& d) { return d.excluded; });
}

json question_json(const std::optional<Question>& q) {
  if (!q) return nullptr;
  return {{"text", q->text}, {"answers", q->answers}};
}
}  // namespace

json App::state_json() {
  const RobotSnapshot s = robot_->state();
  json objects = json::object();
  for (const auto& [name, T] : s.objects) objects[name] = pose_to_json(T);
  const json scene = sim_scene();
  // What runs now, for a recording light and a progress bar: the recording's length, the reproduction's
  // time against its duration (held at the stop while a correction waits).
  const double now = robot_time();
  const auto recording = session_->recording_time(now);
  const auto reproduced = session_->reproduction_time(now);
  json reproduction = nullptr;
  if (reproduced && session_->plan())
    reproduction = {{"t", std::min(*reproduced, session_->plan()->duration)}, {"duration", session_->plan()->duration}};
  return {{"time", s.time},
          {"recording_s", recording ? json(*recording) : json(nullptr)},
          {"reproduction", reproduction},
          {"backend", opt_.backend},
          {"mode", mode_name(session_->mode())},
          {"question", question_json(session_->question())},  // what the robot waits to hear, or null
          {"joint_names", s.joint_names},
          {"q", to_json(s.q)},
          {"arm_relaxed", {s.arm_relaxed[0], s.arm_relaxed[1]}},
          {"objects", objects},
          {"scene", scene["cells"]},
          {"base_pose", {s.base_pose.x(), s.base_pose.y(), s.base_pose.z()}},
          {"pencil_cm", scene["pencil_cm"]},
          {"target_cm", scene.contains("target_cm") ? scene["target_cm"] : json(nullptr)},  // sim::target_cell's, the one rule
          {"geometry", scene.contains("geometry") ? scene["geometry"] : json(nullptr)},  // paper, table, blocks (the 3D view)
          {"true_objects", scene.contains("true_objects") ? scene["true_objects"] : json(nullptr)},  // sim: where the blocks really are
          {"demonstrations", session_->demonstrations().size()},
          {"left_out", left_out(session_->demonstrations())},  // kept, not learned from
          {"skill_learned", session_->skill().learned()},
          {"skill_name", skill_name_.empty() ? json(nullptr) : json(skill_name_)},  // the library's name for it, if any
          {"skill_saved", !skill_unsaved()},
          {"reproductions", reproductions_},  // finished since the server started
          {"has_reproduction", !last_reproduction_.is_null()},  // GET /reproductions/last has one (also from before a restart)
          {"healthy", s.healthy},
          {"status", s.status},
          {"storage", store_.status()},
          {"calibration", calibration_json()}};
}


json App::calibration_json() { return calibration_view(*session_, cfg_.learn.precision); }

json App::precision_json() {
  return loop_.run([this] {
    refresh_instructions();
    return precision_view(session_->skill(), instructions_, instruction_groups_);
  });
}

json App::trajectories_json(const std::vector<std::string>& names, int points) {
  struct Copy {
    Skill skill;
    std::vector<Demonstration> demos;  // values only (no samples)
    long version = 0;
  };
  Copy c = loop_.run([this] {
    Copy c{session_->skill(), {}, skill_version_.load()};
    c.demos = learned_from(session_->demonstrations());  // what the skill was learned from (values only)
    return c;
  });
  const Skill& s = c.skill;
  if (!s.learned()) return json::object();
  const std::vector<std::string> every = s.pool.names();
  const std::vector<std::string>& asked = names.empty() ? every : names;  // none named: every task space
  std::lock_guard<std::mutex> lock(views_mu_);
  if (aligned_version_ != c.version) {  // align as learn_skill did: DTW to the first demonstration
    aligned_.clear();
    if (!c.demos.empty()) {
      if (cfg_.learn.align) aligned_ = align_demonstrations(s.pool, c.demos, cfg_.learn.dtw);
      else
        for (const auto& d : c.demos) aligned_.push_back(d.values);
    }
    aligned_version_ = c.version;
  }
  return trajectories_view(s, aligned_, last_recording_, asked, points);
}

// ---- the stream ----------------------------------------------------------------------------------

std::shared_ptr<Subscription> App::subscribe(bool speech_audio) {
  std::lock_guard<std::mutex> lock(published_mu_);
  const Message drawing = make_message(safe_dump(json{{"type", "drawing"}, {"reset", true}, {"strokes", drawing_all_}}));
  return hub_.subscribe({last_precision_, last_trajectories_, drawing}, speech_audio ? kSpeechAudio : kViews);
}

void App::publish_loop() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / std::max(1.0, opt_.stream_rate)));
  auto next = clock::now();
  long seq = 0;
  for (const auto& e : events_since(0)) seq = std::max(seq, e["seq"].get<long>());
  long skill_seen = -1, recording_seen = -1;
  DrawingCursor cursor;
  while (running_) {
    try {
      struct Frame {
        json state, drawing;
      };
      long mutations_seen = 0;
      const Frame f = loop_.run([&] {
        mutations_seen = mutations_.load();
        Frame f{state_json(), nullptr};
        f.drawing = drawing_change(simulator_->strokes(), simulator_->drawing_epoch(), cursor);
        return f;
      });
      const auto stamp = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
      std::string state_text = safe_dump(f.state);
      hub_.publish(make_message("{\"type\":\"state\",\"stamp_us\":" + std::to_string(stamp) + ",\"state\":" + state_text + "}"), true);
      {
        std::lock_guard<std::mutex> lock(state_cache_mu_);
        state_cache_ = {std::make_shared<const std::string>(std::move(state_text)), mutations_seen, clock::now(),
                        {{"healthy", f.state["healthy"]}, {"status", f.state["status"]}}};
      }
      if (!f.drawing.is_null()) {
        // Under the lock with the update, so that a client subscribing now gets these points once: in its
        // whole drawing or in this frame, not both (publishing never blocks).
        std::lock_guard<std::mutex> lock(published_mu_);
        if (f.drawing["reset"].get<bool>()) drawing_all_ = json::array();
        for (const auto& st : f.drawing["strokes"]) {
          const size_t i = st["index"].get<size_t>();
          while (drawing_all_.size() <= i) drawing_all_.push_back(json::array());
          for (const auto& p : st["points"]) drawing_all_[i].push_back(p);
        }
        hub_.publish(make_message(safe_dump(f.drawing)));
      }
      for (auto& e : events_since(seq)) {
        seq = e["seq"].get<long>();
        hub_.publish(make_message(safe_dump(json{{"type", "event"}, {"event", e}})));
      }
      // The precision view also follows a naming (new sentences), which is no change of the skill.
      const long sv = skill_version_.load() + named_.version(), rv = recording_version_.load();
      if (sv != skill_seen || rv != recording_seen) {
        const bool skill_changed = sv != skill_seen;
        skill_seen = sv;
        recording_seen = rv;
        Message prec, traj;
        if (skill_changed) prec = make_message(safe_dump(json{{"type", "precision"}, {"precision", precision_json()}}));
        traj = make_message(safe_dump(json{{"type", "trajectories"}, {"task_spaces", trajectories_json({}, 100)}}));
        std::lock_guard<std::mutex> lock(published_mu_);  // as for the drawing: each client gets each view once
        if (prec) {
          last_precision_ = prec;
          hub_.publish(prec);
        }
        last_trajectories_ = traj;
        hub_.publish(traj);
      }
    } catch (const std::exception& e) {  // the publisher's top-level guard: log, and publish the next frame
      std::fprintf(stderr, "lfd-server: publishing failed: %s (still serving)\n", e.what());
    }
    next += period;
    const auto now = clock::now();
    if (next < now - std::chrono::milliseconds(100)) next = now;  // behind (a long view computation): skip, never burst
    std::this_thread::sleep_until(next);
  }
}

// ---- the experiment's options from POST /experiments ---------------------------------------------

sim::ExperimentOptions experiment_options(const json& b, const AppOptions& app) {
  const json example = {{"conditions", "auto,spoken"}, {"demos", 3}, {"trials", 1}, {"test_cells", "1,1;2,2"}, {"seed", 1}};
  if (!b.is_object()) throw Error("the body must be a JSON object", example.dump());
  static const std::set<std::string> known = {"conditions", "demos", "trials", "test_cells", "seed", "truth_poses", "threads",
                                              "teacher", "teacher_variability", "sigma_max", "selection", "covariance_plus",
                                              "dtw_features_plus"};
  for (auto it = b.begin(); it != b.end(); ++it)
    if (!known.count(it.key())) throw Error("unknown field '" + it.key() + "'", example.dump());
  sim::ExperimentOptions o;
  o.config_path = app.config_path;
  o.threads = 1;  // one core for the experiment; the control loop keeps the other
  o.truth_poses = app.truth_poses;
  auto integer = [&](const char* key, int lo, int hi, int fallback) {
    if (!b.contains(key)) return fallback;
    if (!b[key].is_number_integer() || (b[key].is_number_unsigned() && b[key].get<unsigned long long>() > static_cast<unsigned long long>(hi)) ||
        b[key].get<long long>() < lo || b[key].get<long long>() > hi)
      throw Error(std::string("\"") + key + "\" must be an integer " + std::to_string(lo) + ".." + std::to_string(hi), example.dump());
    return b[key].get<int>();
  };
  if (b.contains("conditions")) {
    const json& c = b["conditions"];
    std::string text;
    if (c.is_string()) text = c.get<std::string>();
    else if (c.is_array())
      for (const auto& x : c) {
        if (!x.is_string()) throw Error("\"conditions\" must be strings", "auto, spoken, correction");
        text += (text.empty() ? "" : ",") + x.get<std::string>();
      }
    else throw Error("\"conditions\" must be a string or a list of strings", "\"auto,spoken\" or [\"auto\", \"spoken\"]");
    o.conditions = sim::parse_conditions(text);
  }
  o.max_demos = integer("demos", 1, 10, 3);
  o.trials = integer("trials", 1, 10, 1);
  o.seed = static_cast<unsigned>(integer("seed", 0, 1 << 30, 1));
  o.threads = integer("threads", 1, 64, 1);
  if (b.contains("teacher")) {
    if (!b["teacher"].is_string()) throw Error("\"teacher\" must be a string", "\"human\" (the default) or \"precise\"");
    o.teacher = b["teacher"].get<std::string>();
  }
  if (b.contains("teacher_variability")) {
    if (!b["teacher_variability"].is_number() || !(b["teacher_variability"].get<double>() >= 0) || b["teacher_variability"].get<double>() > 10)
      throw Error("\"teacher_variability\" must be a number 0..10", "1 (the documented defaults)");
    o.teacher_variability = b["teacher_variability"].get<double>();
  }
  (void)sim::teacher_options(o);  // an unknown teacher is a 400 before anything runs
  if (b.contains("sigma_max")) {
    if (!b["sigma_max"].is_string() || (b["sigma_max"] != "calibrated" && b["sigma_max"] != "config"))
      throw Error("\"sigma_max\" must be \"calibrated\" or \"config\"", "\"calibrated\" (§6.1, the default) or \"config\"");
    o.calibrate = b["sigma_max"] == "calibrated";
  }
  // The + conditions' options, as lfd-experiment's --selection, --covariance-plus, --dtw-features-plus.
  auto name = [&](const char* key, const char* accepted) -> std::optional<std::string> {
    if (!b.contains(key)) return std::nullopt;
    if (!b[key].is_string()) throw Error(std::string("\"") + key + "\" must be a string", accepted);
    return b[key].get<std::string>();
  };
  if (auto v = name("selection", "inverse_variance (the default), leave_one_out or thesis")) o.selection_plus = selection_from_name(*v);
  if (auto v = name("covariance_plus", "shrinkage (the default) or sample")) o.covariance_plus = covariance_from_name(*v);
  if (auto v = name("dtw_features_plus", "derivatives (the default) or values")) o.dtw_features_plus = dtw_features_from_name(*v);
  if (b.contains("test_cells")) {
    const json& c = b["test_cells"];
    std::string text;
    if (c.is_string()) text = c.get<std::string>();
    else if (c.is_array())
      for (const auto& x : c) {
        if (!x.is_array() || x.size() != 2 || !x[0].is_number_integer() || !x[1].is_number_integer())
          throw Error("each test cell must be [column, row]", "[[1,1],[2,2]] or \"1,1;2,2\"");
        text += std::to_string(cell_index(x[0], "a test cell")) + "," + std::to_string(cell_index(x[1], "a test cell")) + ";";
      }
    else throw Error("\"test_cells\" must be a string or a list of cells", "[[1,1],[2,2]] or \"1,1;2,2\"");
    o.test_cells = sim::parse_cells(text);
  } else {
    o.test_cells = {{1, 1}, {2, 2}};
  }
  if (b.contains("truth_poses")) {
    if (!b["truth_poses"].is_boolean()) throw Error("\"truth_poses\" must be true or false");
    o.truth_poses = b["truth_poses"].get<bool>();
  }
  return o;
}

// ---- speech ---------------------------------------------------------------------------------------

namespace {
std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t b = static_cast<uint8_t>(in[i]) << 16 | (i + 1 < in.size() ? static_cast<uint8_t>(in[i + 1]) << 8 : 0) |
                       (i + 2 < in.size() ? static_cast<uint8_t>(in[i + 2]) : 0);
    out += t[b >> 18 & 63];
    out += t[b >> 12 & 63];
    out += i + 1 < in.size() ? t[b >> 6 & 63] : '=';
    out += i + 2 < in.size() ? t[b & 63] : '=';
  }
  return out;
}
}  // namespace

void App::speech_loop() {
  for (;;) {
    std::string text;
    {
      std::unique_lock<std::mutex> lock(speech_mu_);
      speech_cv_.wait(lock, [&] { return !running_ || !to_speak_.empty(); });
      if (!running_) return;
      text = std::move(to_speak_.front());
      to_speak_.pop_front();
    }
    if (hub_.clients(kSpeechAudio) == 0) continue;  // nobody to hear it
    try {
      const Audio a = synthesize(text, "en-us", 165);
      hub_.publish(make_message(safe_dump(json{{"type", "speech"}, {"text", text}, {"seconds", a.seconds()}, {"wav_base64", base64(wav_bytes(a))}})), false, kSpeechAudio);

    } catch (const std::exception& e) {
      std::fprintf(stderr, "lfd-server: cannot speak: %s\n", e.what());
    }
  }
}

std::pair<json, std::string> App::apply_spoken(const Command& c, double seconds_ago, bool only_if_moving, bool ask) {
  return on_loop_stored([&]() -> json {
    const Mode m = session_->mode();
    if (only_if_moving && m != Mode::reproducing && m != Mode::teleoperation) return nullptr;
    const double now = robot_time();
    const double said_at = now - seconds_ago * (opt_.sim_speed > 0 ? opt_.sim_speed : 1.0);
    // Not sure which command it was (SphinxOptions::RiskRule::ask_when_heard_otherwise): asked, not done.
    const Reply r = ask ? session_->ask(c, now) : session_->apply(c, now, said_at);
    return json{{"accepted", r.accepted}, {"command", command_name(c.type)}, {"reply", r.text}, {"mode", mode_name(r.mode)},
                {"spoken", true}, {"asked", ask}};
  });
}

json App::apply_heard(const Hypothesis& h, double seconds_ago, bool skip_duplicate_stop) {
  if (h.onset) return halt_on_voice(h, seconds_ago);
  const Mutation mutation(&mutations_);
  event({{"type", "heard"}, {"text", h.text}, {"heard", h.heard}, {"rejected", h.rejected()}, {"keyword", h.keyword},
         {"start", h.start}, {"end", h.end}});
  if (h.rejected()) {
    const std::string sorry = "Sorry, I did not understand that.";
    loop_.run([&] { robot_->say(sorry); });
    event({{"type", "said"}, {"text", sorry}});
    return {{"accepted", false}, {"reply", sorry}, {"heard", h.heard}};
  }
  const Command c = grammar()->parse(h.text);
  if (skip_duplicate_stop && c.type == CommandType::stop) return nullptr;  // the same word already stopped (spotter or grammar)
  // A spotted "stop" acts only where it must act fast; the grammar's own result follows anyway.
  auto [out, unstored] = apply_spoken(c, seconds_ago, h.keyword, h.ask);
  if (out.is_null()) return out;
  out["keyword"] = h.keyword;
  if (!unstored.empty()) {
    out["accepted"] = false;
    out["reply"] = "I could not store that, so I did not keep it: " + unstored;
  }
  event({{"type", "command"}, {"text", h.text}, {"result", out}, {"spoken", true}});
  return out;
}

json App::halt_on_voice(const Hypothesis& h, double seconds_ago) {
  if (!opt_.halt_on_voice) return nullptr;
  if (opt_.robot_loudspeaker) {  // perhaps the robot's own voice (see robot_voice_until_)
    std::lock_guard<std::mutex> lock(speech_mu_);
    if (std::chrono::steady_clock::now() - std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds_ago)) <
        robot_voice_until_)
      return nullptr;
  }
  const Mutation mutation(&mutations_);
  auto [out, unstored] = apply_spoken(grammar()->parse("stop"), seconds_ago, true, false);
  if (out.is_null()) return out;
  out["keyword"] = false;
  out["onset"] = true;
  if (!unstored.empty()) out["reply"] = out["reply"].get<std::string>() + " (" + unstored + ")";
  event({{"type", "heard"}, {"text", "stop"}, {"heard", ""}, {"rejected", false}, {"keyword", false}, {"onset", true}, {"start", h.start}, {"end", h.end}});
  event({{"type", "command"}, {"text", "stop"}, {"result", out}, {"spoken", true}});
  return out;
}

std::unique_ptr<Recognizer> App::recognizer(int nice, std::string* mllr_used, bool onsets) {
  const std::string mllr = speakers_.active_mllr();
  if (mllr_used) *mllr_used = mllr;
  if (!mllr.empty()) {
    try {
      return std::make_unique<RecognizerProcess>(named_.objects(), nice, mllr, onsets);
    } catch (const Error& e) {  // a transform that no longer loads must not take dictation away
      event({{"type", "said"}, {"text", "I cannot use the adaptation to " + speakers_.active() + "'s voice (" + e.what() + "); I listen without it."}});
    }
  }
  return std::make_unique<RecognizerProcess>(named_.objects(), nice, "", onsets);
}

std::unique_ptr<Dictation> App::dictation(int nice) {
  const long version = named_.version();  // before the grammar is read: a naming meanwhile makes it stale
  auto d = std::make_unique<Dictation>(recognizer(nice, nullptr, opt_.halt_on_voice), [this](const Hypothesis& h, double seconds_ago, bool duplicate_stop) {
    return apply_heard(h, seconds_ago, duplicate_stop);
  });
  d->grammar_version = version;
  return d;
}

HttpResponse App::speaker_route(const HttpRequest& req, const std::string& rest) {
  const size_t slash = rest.find('/');
  const std::string name = rest.substr(0, slash), what = slash == std::string::npos ? "" : rest.substr(slash + 1);
  SpeakerStore::check_name(name);
  if (what == "adapt") {
    Adaptation a;
    try {
      a = speakers_.adapt(name, 5);
    } catch (const SpeakerBusy& e) {
      return error_response(409, e.what(), e.accepted());
    }
    event({{"type", "speaker"}, {"name", name}, {"utterances", a.utterances}});
    return json_response(200, {{"name", name}, {"utterances", a.utterances}, {"seconds", a.seconds}, {"active", name}});
  }
  if (what.rfind("recordings/", 0) == 0) {
    const std::string k = what.substr(11);
    if (k.empty() || k.size() > 3 || !std::all_of(k.begin(), k.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return error_response(400, "'" + k.substr(0, 20) + "' is not a prompt's number", "0.." + std::to_string(speakers_.prompts().size() - 1));
    const size_t n = std::stoul(k);
    const Audio a = parse_wav(req.body);
    speakers_.record(name, n, a);
    // What the recogniser (as adapted now) made of it: the dashboard shows it beside the prompt.
    const HttpResponse heard = recognize_audio(a);
    json out = {{"name", name}, {"prompt", n}, {"text", speakers_.prompts()[n]}, {"seconds", a.seconds()}};
    if (heard.status == 200) {
      const json h = json::parse(heard.body);
      out["heard"] = h.value("heard", "");
      out["recognized"] = h["text"];
    }
    return json_response(200, out);
  }
  return error_response(404, "no such speaker route '" + rest.substr(0, 80) + "'", "POST /speakers/{name}/recordings/{k} or /speakers/{name}/adapt");
}

HttpResponse App::recognize_wav(const std::string& body) { return recognize_audio(parse_wav(body)); }

HttpResponse App::recognize_audio(const Audio& a) {
  if (a.seconds() > 30) return error(413, "at most 30 s of audio per request", "one command per WAV file");
  std::lock_guard<std::mutex> lock(file_rec_mu_);
  // None yet, another speaker chosen, or an object named since.
  if (!file_rec_ || speakers_.active_mllr() != file_rec_mllr_ || file_rec_version_ != named_.version()) {
    file_rec_.reset();
    file_rec_version_ = named_.version();
    file_rec_ = recognizer(0, &file_rec_mllr_);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Hypothesis> hs;
  try {
    hs = file_rec_->recognize(a);
  } catch (const Error& e) {
    file_rec_.reset();  // the next request starts another
    return error(503, std::string("speech recognition failed: ") + e.what(), "send the file again");
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::string text, heard;
  bool keyword = false;
  for (const auto& h : hs) {
    if (h.keyword) {
      keyword = true;
      continue;
    }
    if (!h.rejected()) text += (text.empty() ? "" : " ") + h.text;
    heard += (heard.empty() ? "" : " ") + h.heard;
  }
  json command = nullptr;
  if (!text.empty()) {
    try {
      command = command_name(grammar()->parse(text).type);
    } catch (const Error&) {
      command = nullptr;  // two commands in one file
    }
  }
  return json_response(200, {{"text", text}, {"command", command}, {"ms", ms}, {"heard", heard}, {"rejected", text.empty()},
                             {"stop_spotted", keyword}, {"seconds", a.seconds()}});
}

std::optional<HttpResponse> App::handle_now(const HttpRequest& req) {
  // Only what needs no wait: /health, and GET /state from the publisher's last frame when that frame
  // is younger than two stream periods and no request that changes anything came since it was made.
  const bool get = req.method == "GET" || req.method == "HEAD";
  if (!get || (req.path != "/api/v1/health" && req.path != "/api/v1/state")) return std::nullopt;
  try {
    if (const auto refused = refuse(req, req.path != "/api/v1/health")) return *refused;
  } catch (const Error& e) {
    return error(400, e.what());
  }
  if (req.path == "/api/v1/health") return json_response(200, health_json());
  std::lock_guard<std::mutex> lock(state_cache_mu_);
  const auto max_age = std::chrono::duration<double>(2.0 / std::max(1.0, opt_.stream_rate));
  if (!state_cache_.text || state_cache_.mutations != mutations_.load() || std::chrono::steady_clock::now() - state_cache_.made > max_age)
    return std::nullopt;
  return HttpResponse{200, "application/json", *state_cache_.text};
}

HttpResponse App::handle(const HttpRequest& req) {
  // A request that may change something makes the cached state stale before and after it runs.
  const bool mutating = req.method != "GET" && req.method != "HEAD";
  const Mutation mutation(mutating ? &mutations_ : nullptr);
  try {
    HttpRequest r = req;
    if (r.method == "HEAD") r.method = "GET";  // the transport sends the headers only
    return route(r);
  } catch (const Error& e) {
    return error(400, e.what(), e.accepted().empty() ? json(nullptr) : json(e.accepted()));
  } catch (const json::exception& e) {  // a value of the wrong type or range that a check missed
    return error(400, std::string("bad value: ") + e.what());
  } catch (const std::exception& e) {
    return error(500, std::string("internal error: ") + e.what());
  }
}

std::optional<HttpResponse> App::refuse(const HttpRequest& req, bool needs_token) const {
  if (!host_allowed(req.host, opt_.allow_hosts))
    return error(403, "Host '" + req.host + "' is not served", "an IP address, localhost, or a name given with --allow-host");
  if (!needs_token) return std::nullopt;
  const std::string bearer = "Bearer ";
  std::string given;
  if (req.authorization.rfind(bearer, 0) == 0) given = req.authorization.substr(bearer.size());
  else if (const auto q = query_param(req.query, "token")) given = *q;
  if (!token_equal(given, token_))
    return error(401, given.empty() ? "missing access token" : "wrong access token",
                 "Authorization: Bearer <token from the server's URL or <data-dir>/token>, or ?token=<token>");
  return std::nullopt;
}

std::optional<HttpResponse> App::authorize_stream(const HttpRequest& req) const {
  if (req.path != "/api/v1/stream") return error(404, "no WebSocket here", "/api/v1/stream");
  if (!origin_allowed(req.origin, opt_.allow_hosts))
    return error(403, "Origin '" + req.origin + "' may not open the stream", "a page served from an IP address, localhost or an --allow-host name");
  try {
    return refuse(req, true);
  } catch (const Error& e) {
    return error(400, e.what());
  }
}

bool App::halts(const json& text) const {
  if (!text.is_string()) return false;
  try {
    return risk(grammar()->parse(text.get<std::string>()).type) == Risk::halts;
  } catch (const Error&) {  // not a command: the handler's 422
    return false;
  }
}

bool App::halts(const HttpRequest& req) const {
  // A command's body is small; a larger one is not parsed here, on the transport's thread.
  if (req.method != "POST" || req.path != "/api/v1/commands" || req.body.size() > 1024) return false;
  const json body = parse_json_or_discarded(req.body);
  return body.is_object() && body.contains("text") && halts(body["text"]);
}

HttpResponse App::command(const json& t) {
  const Mutation mutation(&mutations_);  // a stream command changes what GET /state shows
  if (!t.is_string()) return error(400, "the body needs a string \"text\"", {{"example", {{"text", "pay attention"}}}});
  const std::string text = t.get<std::string>();
  if (!valid_utf8(text)) return error(400, "the text is not valid UTF-8", "a sentence such as \"pay attention\"");
  Command c;
  try {
    c = grammar()->parse(text);
  } catch (const Error& e) {
    const bool too_long = text.size() > CommandGrammar::kMaxLength;
    json j = {{"error", e.what()}, {"detail", too_long ? e.accepted() : "unknown command"}, {"suggestions", grammar()->suggestions(text)}};
    return json_response(422, j);
  }
  const auto [r, unstored] = on_loop_stored([&] { return session_->apply(c, robot_time()); });
  json out = {{"accepted", r.accepted}, {"command", command_name(c.type)}, {"reply", r.text}, {"mode", mode_name(r.mode)}};
  if (!unstored.empty()) {
    out["accepted"] = false;
    out["reply"] = "I could not store that, so I did not keep it: " + unstored;
  }
  event({{"type", "command"}, {"text", text}, {"result", out}});
  if (!unstored.empty()) return error(507, out["reply"].get<std::string>(), out);
  return json_response(200, out);
}

namespace {
const std::string kApi = "/api/v1";
bool in_api(const HttpRequest& req) { return req.path.rfind(kApi, 0) == 0; }
}  // namespace

std::optional<HttpResponse> App::refuse_head(const HttpRequest& head) const {
  const std::string method = head.method == "HEAD" ? "GET" : head.method;  // HEAD is GET without the body
  // /health alone is public (a liveness probe); the dashboard's files carry no data.
  if (const auto refused = refuse(head, in_api(head) && routes_.needs_token(method, head.path.substr(kApi.size())))) return refused;
  if (!in_api(head) && method != "GET") return error(405, "only GET is served outside /api/v1");
  return std::nullopt;
}

HttpResponse App::route(const HttpRequest& req) {
  if (const auto refused = refuse_head(req)) return *refused;
  if (!in_api(req)) return static_file(req.path);
  return routes_.dispatch(req, req.path.substr(kApi.size()));
}

std::string App::teachable() {
  const Mode m = session_->mode();
  if (m != Mode::idle && m != Mode::learning) return std::string("not now: the robot is ") + mode_name(m);
  if (m == Mode::idle) session_->command("pay attention", robot_time());
  return "";
}

HttpResponse App::teacher_answer(const TeacherOutcome& o, const std::string& what, const std::shared_ptr<json>& result,
                                 const std::shared_ptr<Writes>& writes, const std::function<void(json&)>& refresh) {
  if (o.kind == TeacherOutcome::timed_out) return error(504, "the " + what + " did not finish");
  if (result->is_null()) return error(409, o.why);  // refused before anything was recorded
  json r = *result;  // end() (or a refused begin()) ran, on the loop, before the outcome came
  if (const std::string unstored = store_.wait(*writes); !unstored.empty()) {  // 507: it could not be stored (nothing was kept)
    await_pending();  // what its undoing relearned
    r["accepted"] = false;
    r["reply"] = "I could not store that " + what + ", so I did not keep it: " + unstored;
    loop_.run([&] { refresh(r); });
    return error(507, r["reply"].get<std::string>(), r);
  }
  if (o.kind == TeacherOutcome::refused) return error(409, o.why, r);
  if (!r.value("accepted", false)) return error(409, r.value("reply", std::string("not accepted")), r);
  if (!o.why.empty()) r["teacher"] = o.why;  // what the teacher said it did (lfd-sim-ros)
  return json_response(200, r);
}

// The routes of the REST API (README "The operator server"), per backend.
void App::build_routes() {
  routes_.add("GET", "/health", "liveness and the backend (public)", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    return json_response(200, health_json());
  }, false);
  routes_.add("GET", "/events", "events after ?since=SEQ", [this](const HttpRequest& req, const std::string&) -> HttpResponse {
    const std::string since = query_param(req.query, "since").value_or("");
    long n = 0;
    try {
      size_t used = 0;
      n = since.empty() ? 0 : std::stol(since, &used);
      if (used != since.size()) throw std::invalid_argument(since);
    } catch (const std::exception&) {
      return error(400, "since must be a number", "/events?since=SEQ");
    }
    return json_response(200, events_since(n));
  });
  routes_.add("GET", "/diagnostics", "control-loop timing, process figures, storage", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    json proc = json::object();
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
      for (const char* key : {"Threads", "VmRSS", "VmHWM"})
        if (line.rfind(std::string(key) + ":", 0) == 0) proc[key] = std::stol(line.substr(std::strlen(key) + 1));
    return json_response(200, {{"loop", loop_stats()}, {"realtime", loop_.realtime()}, {"process", proc}, {"storage", store_.status()}});
  });
  routes_.add("GET", "/robot/urdf", "the robot's URDF as the server uses it (the 3D view)", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    return {200, "application/xml", parts_.urdf};
  });
  routes_.add("GET", "/robot/meshes/", "{package}/{path}: a mesh or image the URDF references as package://{package}/{path} (the 3D view)",
              [this](const HttpRequest&, const std::string& rest) -> HttpResponse {
                std::string why;
                const auto f = packages_.read(rest, &why);  // lfd::Error (a 400) for a request that could never be served
                if (!f) return error_response(404, why, "a file of a package on ROS_PACKAGE_PATH or in ROS's share directories");
                return {200, f->content_type, f->bytes};
              });
  routes_.add("GET", "/grammar", "every sentence of the command language and its JSGF", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    const auto g = grammar();
    return json_response(200, {{"sentences", g->sentences()}, {"jsgf", g->jsgf()}});
  });
  routes_.add("GET", "/state", "mode, robot, scene, skill summary", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    return json_response(200, loop_.run([this] { return state_json(); }));
  });
  routes_.add("POST", "/commands", "a typed command {\"text\"}", [this](const HttpRequest& req, const std::string&) -> HttpResponse {
    const json b = body_json(req);
    return command(b.is_object() && b.contains("text") ? b["text"] : json());
  });
  routes_.add("GET", "/skill", "the skill (the JSON format of the README)", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    return json_response(200, loop_.run([this] { return skill_to_json(session_->skill()); }));
  });
  routes_.add("GET", "/skill/precision", "precision over time per task space, importance, instructions", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    return json_response(200, precision_json());
  });
  routes_.add("GET", "/skill/trajectories", "?task_space=NAME[&points=P]: mean, sigma, demonstrations, last reproduction", [this](const HttpRequest& req, const std::string&) -> HttpResponse {
    const std::string name = query_param(req.query, "task_space").value_or(""), pts = query_param(req.query, "points").value_or("");
    int points = 0;
    try {
      size_t used = 0;
      points = pts.empty() ? 0 : std::stoi(pts, &used);
      if (used != pts.size() || points < 0) throw std::invalid_argument(pts);
    } catch (const std::exception&) {
      return error(400, "points must be a whole number >= 0", "/skill/trajectories?task_space=NAME&points=200");
    }
    const std::vector<std::string> names = loop_.run([this] { return session_->pool().names(); });
    if (std::find(names.begin(), names.end(), name) == names.end()) return error(404, "no task space '" + name + "'", names);
    json all = trajectories_json({name}, points);
    if (!all.contains(name)) return error(409, "no skill learned yet", "demonstrate first");
    json j = std::move(all[name]);
    j["task_space"] = name;
    return json_response(200, j);
  });
  routes_.add("GET", "/demonstrations", "the demonstrations kept", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    return json_response(200, loop_.run([this] {
      json list = json::array();
      for (const auto& d : session_->demonstrations())
        list.push_back({{"id", d.id}, {"duration", d.duration}, {"samples", d.samples.size()}, {"excluded", d.excluded}});
      return list;
    }));
  });
  routes_.add("GET", "/demonstrations/", "one demonstration's recorded joint positions over time (?rate=HZ, 25 by default; the 3D view's replay)",
              [this](const HttpRequest& req, const std::string& id) -> HttpResponse {
    const std::string rate_text = query_param(req.query, "rate").value_or("25");
    char* end = nullptr;
    const double rate = std::strtod(rate_text.c_str(), &end);
    if (end == rate_text.c_str() || *end || !(rate >= 1 && rate <= 100)) return error(400, "rate must be a number of Hz, 1 .. 100", "/demonstrations/demo-1?rate=25");
    const json out = loop_.run([&]() -> json {
      for (const auto& d : session_->demonstrations()) {
        if (d.id != id) continue;
        json samples = json::array();
        double next = -1;
        for (const auto& smp : d.samples) {
          if (smp.t + 1e-9 < next && &smp != &d.samples.back()) continue;
          samples.push_back({{"t", smp.t}, {"q", to_json(smp.q)}});
          next = smp.t + 1.0 / rate;
        }
        return {{"id", d.id}, {"duration", d.duration}, {"joint_names", model_.joint_names()}, {"samples", samples}};
      }
      return nullptr;
    });
    if (out.is_null()) return error(404, "no demonstration '" + id + "'", "an id from GET /api/v1/demonstrations");
    return json_response(200, out);
  });
  routes_.add("PUT", "/demonstrations/", "{\"excluded\": true|false}: leave one demonstration out of the skill (kept) or take it in again",
              [this](const HttpRequest& req, const std::string& id) -> HttpResponse {
    const json b = body_json(req);
    if (!b.is_object() || !b.contains("excluded") || !b["excluded"].is_boolean())
      return error(400, "the body must say whether the demonstration is left out", "{\"excluded\": true}");
    const bool excluded = b["excluded"].get<bool>();
    const auto [r, unstored] = on_loop_stored([&]() -> json {
      const bool known = has_demonstration(id);
      const Reply rep = session_->exclude_demonstration(id, excluded);
      return {{"known", known}, {"accepted", rep.accepted}, {"reply", rep.text}, {"excluded", excluded},
              {"left_out", left_out(session_->demonstrations())}, {"mode", mode_name(session_->mode())}};
    });
    if (!r["known"].get<bool>()) return error(404, "no demonstration '" + id + "'", "an id from GET /api/v1/demonstrations");
    if (!unstored.empty()) return error(507, "I could not store that, so the demonstration is as it was: " + unstored, r);
    if (!r["accepted"].get<bool>()) return error(409, r["reply"].get<std::string>(), r);
    event({{"type", "said"}, {"text", r["reply"]}});
    return json_response(200, r);
  });
  // Named skills: save the current one, list, download, upload, load, forget (skill_library.hpp).
  routes_.add("GET", "/skills", "the named skills and the one held now", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    const json current = loop_.run([this] { return skill_name_.empty() ? json(nullptr) : json(skill_name_); });
    return json_response(200, {{"skills", skills_.list()}, {"current", current}});
  });
  for (const char* method : {"GET", "PUT", "DELETE"})
    routes_.add(method, "/skills/", std::string(method) == "GET" ? "{name}: the stored skill with its demonstrations (download)"
                                   : std::string(method) == "PUT" ? "{name}: store an uploaded skill (a download, or a skill.json)" : "{name}: forget a stored skill",
                [this](const HttpRequest& req, const std::string& rest) { return skills_route(req, rest); });
  routes_.add("POST", "/skills/", "{name}/save: keep the current skill under a name; {name}/load [{\"discard\": true}]: take it up",
              [this](const HttpRequest& req, const std::string& rest) { return skills_route(req, rest); });
  routes_.add("DELETE", "/demonstrations/", "delete one demonstration (the skill relearns from the others)",
              [this](const HttpRequest&, const std::string& id) -> HttpResponse {
    const auto [r, unstored] = on_loop_stored([&]() -> json {
      const bool known = has_demonstration(id);
      const Reply rep = session_->delete_demonstration(id);
      return {{"known", known}, {"accepted", rep.accepted}, {"reply", rep.text}, {"demonstrations", session_->demonstrations().size()},
              {"mode", mode_name(session_->mode())}};
    });
    if (!r["known"].get<bool>()) return error(404, "no demonstration '" + id + "'", "an id from GET /api/v1/demonstrations");
    if (!unstored.empty()) {
      json out = r;
      out["accepted"] = false;
      out["demonstrations"] = loop_.run([this] { return session_->demonstrations().size(); });
      return error(507, "I could not remove that demonstration from the disk, so I kept it: " + unstored, out);
    }
    if (!r["accepted"].get<bool>()) return error(409, r["reply"].get<std::string>(), r);
    event({{"type", "said"}, {"text", r["reply"]}});
    return json_response(200, r);
  });
  // The sigma_max calibration of §6.1: a person moves the relaxed arm at random between start and
  // stop (in learning mode), six times; in sim, POST /sim/teacher/calibrate has the simulated teacher do it.
  routes_.add("GET", "/calibration", "the sigma_max calibration (thesis 6.1)", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    return json_response(200, loop_.run([this] { return calibration_json(); }));
  });
  routes_.add("DELETE", "/calibration", "forget the calibration", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    const auto [r, unstored] = on_loop_stored([this]() -> json {
      if (session_->mode() == Mode::recording) return {{"error", "not while recording"}};
      session_->reset_calibration();
      return calibration_json();
    });
    if (r.contains("error")) return error(409, r["error"].get<std::string>());
    if (!unstored.empty()) return error(507, "the calibration is reset, but the stored one could not be removed: " + unstored, r);
    return json_response(200, r);
  });
  auto calibration_step = [this](bool start) -> HttpResponse {
    auto [r, unstored] = on_loop_stored([&]() -> json {
      const double now = robot_time();
      const Reply rep = start ? session_->start_calibration(now) : session_->stop_calibration(now);
      event({{"type", "said"}, {"text", rep.text}});
      return {{"accepted", rep.accepted}, {"reply", rep.text}, {"mode", mode_name(rep.mode)}, {"calibration", calibration_json()}};
    });
    r["calibration"] = loop_.run([this] { return calibration_json(); });  // sigma_max as computed off the loop
    if (!unstored.empty()) return error(507, "I could not store that motion, so I did not keep it: " + unstored, r);
    if (!r["accepted"].get<bool>()) return error(409, r["reply"].get<std::string>(), r);
    return json_response(200, r);
  };
  routes_.add("POST", "/calibration/start", "start recording a calibration motion",
              [calibration_step](const HttpRequest&, const std::string&) { return calibration_step(true); });
  routes_.add("POST", "/calibration/stop", "stop recording a calibration motion",
              [calibration_step](const HttpRequest&, const std::string&) { return calibration_step(false); });
  routes_.add("GET", "/reproductions/last", "the last reproduction: strokes, d_min, d_max, length", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    const json r = loop_.run([this] { return last_reproduction_; });
    if (r.is_null()) return error(404, "no reproduction yet", "say \"imitate\" first");
    return json_response(200, r);
  });
  routes_.add("GET", "/reproductions/plan", "the hands' planned path: what \"imitate\" would follow now, or the running reproduction's",
              [this](const HttpRequest&, const std::string&) -> HttpResponse {
    // Copied on the loop, planned here (the conditioning takes milliseconds: not on the 1 kHz loop); the
    // skill is copied only when a plan is to be made (a running one needs its pool only).
    struct Input {
      std::optional<ReproductionPlan> plan;
      Scene scene;
      TaskSpacePool pool;          // the skill's: the plan's columns
      std::optional<Skill> skill;  // to plan from, when none runs
      RobotSnapshot snapshot;
    };
    Input in = loop_.run([this] {
      Input i;
      const Mode m = session_->mode();
      i.pool = session_->skill().pool;
      if (session_->plan() && (m == Mode::reproducing || m == Mode::correcting)) {
        i.plan = *session_->plan();
        i.scene = session_->plan_scene();
      } else if (session_->skill().learned()) {
        i.skill = session_->skill();
        i.snapshot = robot_->state();
      }
      return i;
    });
    const bool running = in.plan.has_value();
    if (!running) {
      if (!in.skill) return error(409, "I have not learned anything yet", "demonstrate first");
      if (!in.snapshot.healthy) return error(409, "I cannot move now: " + in.snapshot.status);
      ModelData data(model_);
      in.plan = plan_from_snapshot(model_, data, in.pool, *in.skill, in.snapshot);
      in.scene = in.snapshot.objects;
    }
    return json_response(200, plan_view(planned_hand_paths(in.pool, *in.plan, in.scene), 100, running));
  });
  routes_.add("POST", "/experiments", "start the drawing experiment of thesis 6", [this](const HttpRequest& req, const std::string&) {
    const json b = body_json(req);
    return experiments_.start(b, experiment_options(b, opt_));
  });
  routes_.add("POST", "/speech/recognize", "a WAV file transcribed", [this](const HttpRequest& req, const std::string&) -> HttpResponse {
    return recognize_wav(req.body);
  });
  // Enrolment: the prompts read, the adaptation made from them, which speaker dictation is adapted to.
  routes_.add("GET", "/speakers", "enrolled speakers, the enrolment prompts and the active speaker",
              [this](const HttpRequest&, const std::string&) { return json_response(200, speakers_.list()); });
  routes_.add("POST", "/speakers/", "{name}/recordings/{k}: a WAV of enrolment prompt k (what was heard comes back); {name}/adapt: adapt to them",
              [this](const HttpRequest& req, const std::string& rest) { return speaker_route(req, rest); });
  routes_.add("PUT", "/speakers/active", "{\"name\": NAME or null}: the speaker dictation is adapted to", [this](const HttpRequest& req, const std::string&) -> HttpResponse {
    const json b = body_json(req);
    if (!b.is_object() || !b.contains("name") || !(b["name"].is_string() || b["name"].is_null()))
      return error_response(400, "the body needs \"name\": a speaker's name or null", speakers_.list()["speakers"]);
    speakers_.choose(b["name"].is_null() ? "" : b["name"].get<std::string>());
    return json_response(200, {{"active", b["name"]}});
  });
  routes_.add("DELETE", "/speakers/", "{name}: forget a speaker's recordings and adaptation", [this](const HttpRequest&, const std::string& name) -> HttpResponse {
    try {
      if (!speakers_.remove(name)) return error(404, "there is no speaker '" + name + "'", "a name GET /speakers lists");
    } catch (const SpeakerBusy& e) {
      return error_response(409, e.what(), e.accepted());
    }
    return json_response(200, {{"removed", name}});
  });
  routes_.add("GET", "/experiments", "experiments run or running", [this](const HttpRequest&, const std::string&) { return experiments_.list(); });
  routes_.add("GET", "/experiments/", "one experiment with its result",
              [this](const HttpRequest&, const std::string& id) { return experiments_.get(id); });
  routes_.add("DELETE", "/experiments/", "cancel a running experiment",
              [this](const HttpRequest&, const std::string& id) { return experiments_.cancel(id); });
  routes_.add("GET", "/routes", "this list: method, path, summary, whether it needs the token",
              [this](const HttpRequest&, const std::string&) { return json_response(200, routes_.list()); });
  routes_.add("GET", "/openapi.json", "this API as an OpenAPI 3.0 document",
              [this](const HttpRequest&, const std::string&) { return json_response(200, routes_.openapi("lfd-server", "1", api_bodies())); });
  // The simulator's scene and its teacher (the embedded world in-process, lfd-sim-ros over ROS).
  routes_.add("GET", "/sim/scene", "block cells", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    const json cells = loop_.run([this] { return sim_scene()["cells"]; });
    if (const auto why = simulator_->no_scene(cells)) return error(409, *why);
    return json_response(200, cells);
  });
  routes_.add("PUT", "/sim/scene", "move blocks {\"blue_block\": [c, r]}, all or none; \"target_of\": the block the target is below", [this](const HttpRequest& req, const std::string&) -> HttpResponse {
    json body = body_json(req);
    std::optional<std::string> target_of;  // the simulator's key of the block named
    std::string target_name;
    if (body.is_object() && body.contains("target_of")) {
      if (!body["target_of"].is_string()) return error(400, "\"target_of\" must name a block", "\"blue_block\"");
      target_name = body["target_of"].get<std::string>();
      target_of = named_.catalog().key_of(target_name);
      body.erase("target_of");
    }
    BlockMoves moves;
    if (!target_of || !body.empty()) moves = block_moves(body);
    if (target_of) {  // checked before anything moves: all or nothing
      const json cells = loop_.run([this] { return simulator_->scene()["cells"]; });
      if (!cells.contains(*target_of)) {
        std::string blocks;
        for (auto it = cells.begin(); it != cells.end(); ++it) blocks += (blocks.empty() ? "" : ", ") + named_.catalog().name_of(it.key());
        return error(400, "unknown block '" + target_name + "' for \"target_of\"", blocks);
      }
    }
    const ObjectCatalog names = named_.catalog();  // a named block is moved by its name
    for (auto& [name, cell] : moves) name = names.key_of(name);
    if (!moves.empty())
      if (const std::string why = simulator_->place_blocks(loop_, moves); !why.empty()) return error(409, why);
    if (target_of)
      if (const std::string why = simulator_->set_target_block(loop_, *target_of); !why.empty()) return error(409, why);
    return json_response(200, loop_.run([this] { return sim_scene()["cells"]; }));
  });
  routes_.add("POST", "/sim/teacher/demonstrate", "the simulated teacher demonstrates once", [this](const HttpRequest&, const std::string&) -> HttpResponse {
    if (!loop_.running()) return error(503, "the control loop is not running");  // nothing would move the arm
    auto result = std::make_shared<json>();
    auto writes = std::make_shared<Writes>();
    TeacherSteps steps;
    steps.ready = [this] { return teachable(); };
    // At the start pose the teacher says "start demonstration", as a person would.
    steps.begin = [this]() -> std::string {
      Reply r = session_->command("start demonstration", robot_time());
      if (!r.accepted) {
        session_->command("new demonstration", robot_time());
        r = session_->command("start demonstration", robot_time());
      }
      return r.accepted ? "" : r.text;
    };
    steps.end = [this, result, writes] {
      store_.forget_kept();
      const Reply stop = session_->command("stop demonstration", robot_time());
      *writes = store_.take();
      *result = {{"accepted", stop.accepted}, {"reply", stop.text}, {"demonstrations", session_->demonstrations().size()},
                 {"mode", mode_name(session_->mode())}};
    };
    const TeacherOutcome o = simulator_->demonstrate(loop_, steps, std::chrono::seconds(120));
    await_pending();  // what it learned, in its answer
    return teacher_answer(o, "demonstration", result, writes, [this](json& r) { r["demonstrations"] = session_->demonstrations().size(); });
  });
  if (simulator_->makes_calibration_motions())
    routes_.add("POST", "/sim/teacher/calibrate", "the simulated teacher makes the calibration motions", [this](const HttpRequest& req, const std::string&) -> HttpResponse {
      int motions = 6;
      if (!req.body.empty()) {
        const json b = body_json(req);
        if (!b.is_object() || (b.contains("motions") && (!b["motions"].is_number_integer() || b["motions"].get<long>() < 2 ||
                                                         b["motions"].get<long>() > 20)))
          return error(400, "motions must be a whole number 2..20", "{\"motions\": 6} or no body (six, as §6.1)");
        motions = b.value("motions", 6);
      }
      if (!loop_.running()) return error(503, "the control loop is not running");
      auto result = std::make_shared<json>();
      auto writes = std::make_shared<Writes>();
      TeacherSteps steps;
      steps.ready = [this] { return teachable(); };
      // Each motion from the teacher's start pose, recorded between start_calibration and stop_calibration.
      steps.begin = [this, result]() -> std::string {
        const Reply r = session_->start_calibration(robot_time());
        if (r.accepted) return "";
        *result = {{"accepted", false}, {"reply", r.text}, {"calibration", calibration_json()}};
        return r.text;
      };
      steps.end = [this, result, writes] {
        store_.forget_kept();
        const Reply stop = session_->stop_calibration(robot_time());
        for (auto& w : store_.take()) writes->push_back(std::move(w));
        event({{"type", "said"}, {"text", stop.text}});
        *result = {{"accepted", stop.accepted}, {"reply", stop.text}, {"mode", mode_name(session_->mode())}, {"calibration", calibration_json()}};
      };
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
      TeacherOutcome o;
      for (int k = 0; k < motions; ++k) {
        const auto left = std::chrono::duration_cast<std::chrono::seconds>(deadline - std::chrono::steady_clock::now());
        o = simulator_->calibration_motion(loop_, steps, std::max(left, std::chrono::seconds(1)));
        if (o.kind != TeacherOutcome::done || !(*result)["accepted"].get<bool>()) break;
      }
      await_pending();  // sigma_max, computed off the loop
      if (o.kind != TeacherOutcome::timed_out && result->is_object()) (*result)["calibration"] = loop_.run([this] { return calibration_json(); });
      return teacher_answer(o, "calibration motion", result, writes, [this](json& r) { r["calibration"] = calibration_json(); });
    });
}


HttpResponse App::static_file(const std::string& path) const {
  if (opt_.web_root.empty()) return error(404, "no dashboard is served (start with --web-root DIR)");
  std::string rel = path == "/" ? "/index.html" : path;
  // No way out of the web root: reject dot segments and anything that resolves outside it.
  if (rel.empty() || rel[0] != '/' || rel.find("..") != std::string::npos || rel.find('\\') != std::string::npos || rel.find('\0') != std::string::npos)
    return error(404, "not found");
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(opt_.web_root, ec);
  const fs::path file = fs::weakly_canonical(root / rel.substr(1), ec);
  if (ec || !contained(root, file) || !fs::is_regular_file(file, ec)) return error(404, "not found");
  const std::string ext = file.extension().string();
  const std::string type = ext == ".html" ? "text/html" : ext == ".js" ? "text/javascript" : ext == ".css" ? "text/css"
                           : ext == ".png" ? "image/png" : ext == ".svg" ? "image/svg+xml" : ext == ".json" ? "application/json"
                                                                                             : "application/octet-stream";
  return {200, type, read_file(file)};
}

}  // namespace lfd::server
