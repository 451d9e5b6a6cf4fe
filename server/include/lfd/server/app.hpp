#pragma once
// The operator server's application: the simulated robot's control loop (1 kHz, paced to wall time,
// in its own thread), the teaching session, persistence in the data directory, the access token and
// the REST routes as a pure function of a request (no sockets here: http.hpp carries them).
//
// One thread owns the robot and the session: every route that reads or changes them posts a job to the
// loop and waits for it, so REST commands and the control ticks run in one order.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/session.hpp"
#include "lfd/sim/sim_backend.hpp"
#include "lfd/sim/teacher.hpp"

namespace lfd::server {

struct AppOptions {
  std::string data_dir = "lfd-data";
  std::string web_root;            // static files (the dashboard); empty: none
  double sim_speed = 1.0;          // simulated seconds per wall second; 0: as fast as possible (tests)
  bool truth_poses = false;
  std::string config_path = LFD_DEFAULT_CONFIG;
  std::string urdf_path = LFD_DEFAULT_URDF;
  size_t max_body = 1 << 20;       // bytes; larger requests get 413
};

struct HttpRequest {
  std::string method, path, query, authorization, body;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

class App {
 public:
  explicit App(AppOptions opt);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  /// Start and stop the control loop (stop is idempotent; the destructor stops too).
  void start();
  void stop();
  [[nodiscard]] const std::string& token() const { return token_; }
  [[nodiscard]] const AppOptions& options() const { return opt_; }

  /// Route a request (thread-safe). Never throws: errors become 4xx/5xx with {"error", "detail"}.
  HttpResponse handle(const HttpRequest& req);

  /// Events after sequence number `since` (what the robot said, commands and their replies, recorded
  /// demonstrations, skill changes, finished reproductions), oldest first; each has "seq" and "type".
  nlohmann::json events_since(long since);

 private:
  void loop();
  void tick_once();
  template <class F>
  auto on_loop(F f) -> decltype(f());
  HttpResponse route(const HttpRequest& req);
  HttpResponse static_file(const std::string& path) const;
  nlohmann::json state_json();
  void restore();
  void persist_demonstration(const Demonstration& d);
  void persist_skill(const Skill& s);
  void finish_reproduction_result();
  void event(nlohmann::json e);

  AppOptions opt_;
  Config cfg_;
  RobotModel model_;
  CommandGrammar grammar_;
  TaskSpacePool pool_;
  std::unique_ptr<sim::SimBackend> robot_;
  std::unique_ptr<TeachingSession> session_;
  std::string token_;

  std::thread thread_;
  std::atomic<bool> running_{false};
  std::mutex jobs_mu_;
  std::deque<std::function<void()>> jobs_;

  // Loop-thread state.
  std::optional<sim::SimulatedTeacher> teacher_;
  double teacher_start_ = 0;
  std::function<void()> teacher_done_;
  Mode last_mode_ = Mode::idle;
  nlohmann::json last_reproduction_;

  std::mutex events_mu_;
  std::deque<nlohmann::json> events_;  // the last 500
  long next_seq_ = 1;
};

}  // namespace lfd::server
