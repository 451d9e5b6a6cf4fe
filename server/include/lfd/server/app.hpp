#pragma once
// The operator server's application: the teaching session on the robot it is given (make_robot in
// simulator.hpp builds the Backend and its Simulator), ticked by a ControlLoop (loop.hpp), its data in
// the data directory, the access token and the REST routes as a pure function of a request (no sockets
// here: http.hpp carries them).
//
// One thread owns the robot and the session: every route that reads or changes them posts a job to the
// loop and waits for it, so REST commands and the control ticks run in one order.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "lfd/command.hpp"
#include "lfd/server/dictation.hpp"
#include "lfd/server/experiments.hpp"
#include "lfd/server/histogram.hpp"
#include "lfd/server/loop.hpp"
#include "lfd/server/named_objects.hpp"
#include "lfd/server/package_files.hpp"
#include "lfd/server/ros_config.hpp"
#include "lfd/server/routes.hpp"
#include "lfd/server/session_store.hpp"
#include "lfd/server/skill_library.hpp"
#include "lfd/server/simulator.hpp"
#include "lfd/server/speakers.hpp"
#include "lfd/server/speech.hpp"
#include "lfd/server/stream.hpp"
#include "lfd/server/views.hpp"
#include "lfd/server/worker.hpp"
#include "lfd/config.hpp"
#include "lfd/session.hpp"
#include "lfd/sim/experiment.hpp"

namespace lfd::server {

/// The robot's options (RobotOptions: backend, sim speed, ROS config, URDF ...) and the server's own.
struct AppOptions : RobotOptions {
  std::string data_dir = "lfd-data";
  std::string web_root;            // static files (the dashboard); empty: none
  std::string config_path = LFD_DEFAULT_CONFIG;
  double stream_rate = 50;         // Hz of state frames on the stream
  std::vector<std::string> allow_hosts;  // Host names served besides IP literals and localhost (--allow-host)
  // A dictating teacher's voice halts a moving robot (a reproduction or teleoperation) at its onset,
  // before any word is known, as "stop" would (at the time the voice began); what the words were is
  // applied afterwards to the stopped robot. A needless stop is cheap, a missed one is not: real
  // people's "stop" was heard by the grammar or the spotter in 32 of 35 recordings, their voice in 35.
  // Off: --no-voice-halt (only a recognised "stop" halts).
  bool halt_on_voice = true;
  // The robot says its replies through a loudspeaker of its own (a PR2's sound_play; set for the ROS
  // backend): a voice onset while it probably still speaks may be its own and does not halt it.
  bool robot_loudspeaker = false;
};

/// The options of POST /experiments from its body, validated (lfd::Error names what is wrong and
/// what is accepted); the rest comes from the server's options.
[[nodiscard]] sim::ExperimentOptions experiment_options(const nlohmann::json& body, const AppOptions& app);

class App {
 public:
  /// The App on the robot the options name.
  explicit App(AppOptions opt);
  /// The App on a robot built elsewhere (opt's backend options are then not used).
  App(AppOptions opt, Robot robot);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  /// Start and stop the control loop (stop is idempotent; the destructor stops too).
  void start();
  void stop();
  [[nodiscard]] const std::string& token() const { return token_; }
  [[nodiscard]] const AppOptions& options() const { return opt_; }

  /// The REST routes this App serves (GET /api/v1/routes lists them).
  [[nodiscard]] const RouteTable& routes() const { return routes_; }
  /// Route a request (thread-safe). Never throws: errors become 4xx/5xx with {"error", "detail"}.
  /// Every /api/v1 route but GET /health needs the token; every request needs an allowed Host.
  HttpResponse handle(const HttpRequest& req);
  /// The answer when it needs no waiting (GET /health; GET /state from the last stream frame, at most
  /// two frames old and made after every command so far), for the transport to send at once; nullopt:
  /// call handle() on a handler thread.
  std::optional<HttpResponse> handle_now(const HttpRequest& req);
  /// What handle() would refuse from a request's head alone (its Host, its token; the method outside
  /// /api/v1), nullopt when it may go on. The transport asks before it reads a body: a client without the
  /// token never has a body held in memory (4096 connections sending 1 MiB each held 4 GB).
  std::optional<HttpResponse> refuse_head(const HttpRequest& head) const;
  /// A WebSocket upgrade: nullopt when it may open the stream, else the refusal (404 elsewhere than
  /// /api/v1/stream, 403 for a Host or Origin not allowed, 401 without the token).
  std::optional<HttpResponse> authorize_stream(const HttpRequest& req) const;
  /// A typed command from an authorised client (the body of POST /commands: its "text").
  HttpResponse command(const nlohmann::json& text);
  /// Whether a typed command's text halts the robot ("stop", lfd::Risk::halts): the transport runs it on
  /// a thread of its own, never behind other requests (a REST "stop" waited 22 s behind four long POST
  /// /speech/recognize on the handler threads, and the robot went on moving).
  [[nodiscard]] bool halts(const nlohmann::json& text) const;
  /// The same for a request: POST /api/v1/commands whose body's "text" halts.
  [[nodiscard]] bool halts(const HttpRequest& req) const;

  /// Events after sequence number `since` (what the robot said, commands and their replies, recorded
  /// demonstrations, skill changes, finished reproductions), oldest first; each has "seq" and "type".
  nlohmann::json events_since(long since);

  /// A stream client: state frames at stream_rate ({"type": "state", "stamp_us", "state"}), events
  /// ({"type": "event"}), the precision and trajectories whenever the skill changes or a reproduction
  /// ends ({"type": "precision"}, {"type": "trajectories"}), drawn points as they appear
  /// ({"type": "drawing"}). The current precision, trajectories and drawing come first. With
  /// speech_audio, also the robot's replies synthesized ({"type": "speech", "wav_base64"}).
  std::shared_ptr<Subscription> subscribe(bool speech_audio = false);

  /// Dictation on one stream (dictation.hpp): what it hears is applied like a typed command; a
  /// spotted "stop" at once (reproducing or teleoperation), with the time it was begun; speech outside
  /// the grammar gets "Sorry, I did not understand that." Its recogniser runs in a process of its own
  /// (recognizer_process.hpp) at `nice`; throws lfd::Error when it cannot be started.
  std::unique_ptr<Dictation> dictation(int nice = 0);
  /// Whether a dictation's grammar has every object named so far (else the stream makes a new one).
  [[nodiscard]] bool current(const Dictation& d) const { return d.grammar_version == named_.version(); }
  /// What a dictation applies for each result (Dictation::Apply): a rejected one gets "Sorry", one it
  /// was not sure of (Hypothesis::ask) is asked about, any other is applied like a typed command; a
  /// voice onset halts a moving robot (AppOptions::halt_on_voice), else nothing (null).
  nlohmann::json apply_heard(const Hypothesis& h, double seconds_ago, bool skip_duplicate_stop);

  /// A stream client that sent commands is gone (closed, dropped): a teleoperated base stops.
  void commanding_client_gone();

  /// The control loop's timing since start (or the last reset), ms: "late", how long after its due time
  /// on the wall clock each tick was done, and "woke", when it began (paced loops only: sim_speed > 0,
  /// ros); "jobs", the time the jobs (requests) took since the tick before, and the tick's "duration".
  nlohmann::json loop_stats(bool reset = false);
  /// Whether the control loop runs under SCHED_FIFO (paced loops, where permitted).
  [[nodiscard]] bool realtime() const { return loop_.realtime(); }

 private:
  void publish_loop();
  void speech_loop();
  HttpResponse recognize_wav(const std::string& body);
  HttpResponse recognize_audio(const Audio& a);
  nlohmann::json precision_json();
  nlohmann::json trajectories_json(const std::vector<std::string>& names, int points);
  void tick_once();
  void tick_failed(const std::string& what);
  long tick_failures_ = 0;  // loop thread
  /// loop_.run(f), then wait (not on the loop thread) for the demonstrations and calibration motions f
  /// stored: the second value is why one of them could not be stored ("" none), after its undoing.
  template <class F>
  auto on_loop_stored(F f) -> std::pair<decltype(f()), std::string>;
  /// Wait (not on the loop thread) for the learning and calibrating a request started, then apply
  /// their results (on the loop, unless a tick already has): the request's answer, and every request
  /// after it, sees the skill and sigma_max that follow from it, while the loop kept ticking meanwhile.
  void await_background(const std::vector<std::shared_future<void>>& jobs);
  /// The same for whatever the session has pending now.
  void await_pending();
  HttpResponse route(const HttpRequest& req);
  void build_routes();
  /// Loop thread: "" when the simulated teacher may teach now (idle or learning; "pay attention" first
  /// when idle), else why not.
  std::string teachable();
  /// A teacher job's answer (POST /sim/teacher/...): *result is what its end() made (null if it did
  /// not run), *writes what it stored; 504 timed out, 507 when something could not be stored (refresh,
  /// on the loop, updates the result), 409 refused, else 200. what: "demonstration", "calibration motion".
  using Writes = std::vector<std::shared_future<std::string>>;
  HttpResponse teacher_answer(const TeacherOutcome& o, const std::string& what, const std::shared_ptr<nlohmann::json>& result,
                              const std::shared_ptr<Writes>& writes, const std::function<void(nlohmann::json&)>& refresh);
  HttpResponse static_file(const std::string& path) const;
  nlohmann::json state_json();
  /// GET /health: the server is up, the backend it runs, and whether the robot answers.
  nlohmann::json health_json() const;
  nlohmann::json calibration_json();  // loop thread
  /// 403 when the request's Host is not allowed, 401 when the token is missing or wrong (nullopt: ok).
  std::optional<HttpResponse> refuse(const HttpRequest& req, bool needs_token) const;
  void finish_reproduction_result();
  /// The robot's clock (the simulator's when it has one, else the robot's).
  double robot_time() const;
  void event(nlohmann::json e);

  AppOptions opt_;
  Config cfg_;
  Robot parts_;                 // the robot, built by the composition root (make_robot)
  const RobotModel& model_;
  NamedObjects named_;          // objects named at run time: the robot's scene renamed, the grammar
  Backend* const robot_;        // named_.backend(): the robot with named objects under their names
  Simulator* const simulator_;  // the embedded world or lfd-sim-ros (simulator.hpp)
  [[nodiscard]] std::shared_ptr<const CommandGrammar> grammar() const { return named_.grammar(); }
  /// Loop thread: the sentences per task space of the session's pool (instructions_, instruction_groups_),
  /// found again when the pool or the grammar changed.
  void refresh_instructions();
  std::pair<long, long> instructions_for_{-1, -1};  // the session's pool version and the naming version they were found for
  /// Loop thread: the session keeps a demonstration with this id.
  [[nodiscard]] bool has_demonstration(const std::string& id) const;
  /// Named skills (skill_library.hpp) and which one the session holds: loop-thread state.
  HttpResponse skills_route(const HttpRequest& req, const std::string& rest);
  std::string skill_name_;      // the library skill the session's skill was saved as or loaded from ("" none)
  long saved_version_ = -1;     // skill_version_ when it was: a later change makes it unsaved
  [[nodiscard]] bool skill_unsaved() const;
  /// What makes the held skill the one saved (on the loop): its demonstrations (ids, left out), labels,
  /// corrections; skills_.held() keeps it across a restart.
  [[nodiscard]] nlohmann::json skill_fingerprint() const;
  /// Keep (or forget) which library skill is held; a write that fails is said, nothing else changes.
  void keep_held(const std::optional<SkillLibrary::Held>& held);
  /// Loop thread: the simulator's scene with named blocks under their names.
  nlohmann::json sim_scene();
  /// Loop thread: "the new object is the red cup" (TeachingSession::on_name_object).
  std::string name_object(const std::string& marker, const Command& c);
  std::unique_ptr<TeachingSession> session_;
  SerialWorker learner_;  // the session's learning (DTW, regression), off the control loop
  std::string token_;
  RouteTable routes_;            // built once in the constructor, for the backend it runs
  PackageFiles packages_ = PackageFiles::from_environment();  // the URDF's package:// meshes (GET /robot/meshes/...)
  nlohmann::json instructions_;  // task space -> level -> {"sentence", "task_spaces"}
  nlohmann::json instruction_groups_;  // every selection the grammar can say (instruction_groups_view)

  // The control loop: the simulator and the session ticked; every job on the robot and the session.
  ControlLoop loop_;
  std::atomic<bool> running_{false};  // the publisher and the speaker
  struct StateCache {
    std::shared_ptr<const std::string> text;
    long mutations = -1;
    std::chrono::steady_clock::time_point made;
    nlohmann::json robot;  // {"healthy", "status"} of that frame (GET /health)
  };
  mutable std::mutex state_cache_mu_;
  StateCache state_cache_;
  std::atomic<long> mutations_{0};  // requests that may change the state, counted at start and end

  // Loop-thread state.
  Mode last_mode_ = Mode::idle;
  nlohmann::json last_reproduction_;
  long reproductions_ = 0;  // finished since the start (the state's "reproductions"; loop thread)
  ModelData data_;
  Recorded recording_;            // the reproduction running now (100 Hz)
  double next_record_ = 0;
  std::atomic<long> skill_version_{0}, recording_version_{0};

  // Shared with the publisher and the routes (not loop-thread state).
  std::mutex views_mu_;
  Recorded last_recording_;
  long aligned_version_ = -1;
  std::vector<Eigen::MatrixXd> aligned_;  // the demonstrations as DTW aligned them for the skill

  Hub hub_;
  std::thread publisher_;
  std::mutex published_mu_;
  Message last_precision_, last_trajectories_;
  nlohmann::json drawing_all_ = nlohmann::json::array();  // every stroke so far (for new clients)

  // Speech: the robot's replies synthesized for the stream; one recogniser (process) for POST
  // /speech/recognize, started again after a failure.
  std::thread speaker_;
  std::mutex speech_mu_;
  std::condition_variable speech_cv_;
  std::deque<std::string> to_speak_;
  // Until when (steady clock) the robot's own loudspeaker is probably still saying what was queued:
  // a voice onset then may be the robot's (a PR2 speaks through sound_play, which the dashboard's
  // echo cancellation does not hear) and does not halt it; a recognised "stop" still does.
  std::chrono::steady_clock::time_point robot_voice_until_{};
  std::mutex file_rec_mu_;
  std::unique_ptr<Recognizer> file_rec_;
  std::string file_rec_mllr_;  // the speaker's adaptation file_rec_ was started with
  long file_rec_version_ = -1; // the objects named when it was started (NamedObjects::version)
  HttpResponse speaker_route(const HttpRequest& req, const std::string& rest);
  /// A recogniser process with the active speaker's adaptation (mllr_used: its file), or without one
  /// when that does not load (said on the event log). Throws lfd::Error when none can be started.
  /// A spoken command applied on the loop as said seconds_ago (robot time, at the sim's speed), or
  /// asked about ("Did you say ...?"); only_if_moving: only in a reproduction or teleoperation, else
  /// null. The result ({"accepted", "command", "reply", "mode", "spoken", "asked"}) and what could not be stored.
  std::pair<nlohmann::json, std::string> apply_spoken(const Command& c, double seconds_ago, bool only_if_moving, bool ask);
  /// A voice onset: "stop" (at the onset's time) when the robot moves by itself; null otherwise.
  nlohmann::json halt_on_voice(const Hypothesis& h, double seconds_ago);
  /// onsets: the process reports voice onsets (a dictation's, for halt_on_voice).
  std::unique_ptr<Recognizer> recognizer(int nice, std::string* mllr_used = nullptr, bool onsets = false);


  std::mutex events_mu_;
  std::deque<nlohmann::json> events_;  // the last 500
  long next_seq_ = 1;

  // POST /experiments' runs (their events go to the log above, so it is destroyed before it).
  ExperimentRunner experiments_{model_, [this](nlohmann::json e) { event(std::move(e)); }, std::filesystem::path(opt_.data_dir) / "experiments"};

  // The session in the data directory, written off the loop thread. Declared last: destroyed first,
  // after its queued writes are done (their undoing then runs inline, with the session still there).
  SessionStore store_;
  SkillLibrary skills_{std::filesystem::path(opt_.data_dir) / "skills"};
  // Enrolled speakers (speakers.hpp): dictations and file_rec_ use the active one's adaptation. After
  // store_, which makes the data directory (0700); it holds nothing that runs.
  SpeakerStore speakers_{std::filesystem::path(opt_.data_dir) / "speakers", enrolment_prompts(CommandGrammar(cfg_.objects)),
                         [](const std::vector<EnrolmentUtterance>& u, const std::string& dir) { return adapt_speaker(SphinxOptions{}, u, dir); }};
};

}  // namespace lfd::server
