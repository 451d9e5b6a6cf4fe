#pragma once
// The experiment runner behind /api/v1/experiments: the drawing experiment of thesis §6 on a thread of
// its own, one at a time (409 while one runs), with its progress as events (every 5 %), cancellable,
// and every run kept with its request, status (running, done, failed, cancelled), tables and result.
// With a directory, every run that ended is written there as <id>.json (off the control loop, by the
// run's own thread) and read back at start: results survive a restart (a file that cannot be used is
// kept aside, never fatal; ids go on above every one found). A done run's trials are also CSV.
// Thread-safe; the destructor cancels what runs and waits for it.
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lfd/robot_model.hpp"
#include "lfd/server/routes.hpp"
#include "lfd/sim/experiment.hpp"

namespace lfd::server {

class ExperimentRunner {
 public:
  /// events: called with {"type": "experiment", "id", "status", "done", "total"} from any thread; a
  /// run's end is told under the runner's lock (so it must not call back into the runner), and a GET
  /// that sees the run ended comes after it.
  /// dir: where ended runs are kept ("" keeps them in memory only); created 0700 if needed.
  ExperimentRunner(const RobotModel& model, std::function<void(nlohmann::json)> events, std::filesystem::path dir = {});
  ~ExperimentRunner();
  ExperimentRunner(const ExperimentRunner&) = delete;
  ExperimentRunner& operator=(const ExperimentRunner&) = delete;

  /// Start a run of validated options (body: the request as given, kept with the run): 202 with its
  /// id and url, or 409 while another runs.
  HttpResponse start(const nlohmann::json& body, sim::ExperimentOptions options);
  /// 200 with every run's summary.
  HttpResponse list() const;
  /// 200 with one run, its tables and result when done; 404 for an unknown id. "<id>.csv": the done
  /// run's trials as text/csv (condition, n, corrections, column, row, trial, drawn, d_min_cm, d_max_cm,
  /// length_cm, peak_speed_pct; a metric not measured is empty), 409 when it is not done.
  HttpResponse get(const std::string& id) const;
  /// Files kept aside at start ("file: why").
  [[nodiscard]] const std::vector<std::string>& kept_aside() const { return kept_aside_; }
  /// 202 after asking a running experiment to stop; 404 unknown, 409 not running.
  HttpResponse cancel(const std::string& id);
  /// Cancel every run and wait for them (idempotent).
  void stop();

 private:
  struct Run;
  static nlohmann::json to_json(const Run& run, bool full);
  void restore();
  void keep(const Run& run) const;  // write <dir>/<id>.json (the run's thread, after it ended, under mu_)
  const RobotModel& model_;
  std::function<void(nlohmann::json)> events_;
  mutable std::mutex mu_;
  std::map<int, std::shared_ptr<Run>> runs_;  // by number (exp-N), so the list is in the order they ran
  int next_ = 1;
  std::filesystem::path dir_;
  std::vector<std::string> kept_aside_;
};

}  // namespace lfd::server
