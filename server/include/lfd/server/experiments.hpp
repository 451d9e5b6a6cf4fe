#pragma once
// The experiment runner behind /api/v1/experiments: the drawing experiment of thesis §6 on a thread of
// its own, one at a time (409 while one runs), with its progress as events (every 5 %), cancellable,
// and every run kept with its request, status (running, done, failed, cancelled), tables and result.
// Thread-safe; the destructor cancels what runs and waits for it.
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "lfd/robot_model.hpp"
#include "lfd/server/routes.hpp"
#include "lfd/sim/experiment.hpp"

namespace lfd::server {

class ExperimentRunner {
 public:
  /// events: called with {"type": "experiment", "id", "status", "done", "total"} from any thread.
  ExperimentRunner(const RobotModel& model, std::function<void(nlohmann::json)> events);
  ~ExperimentRunner();
  ExperimentRunner(const ExperimentRunner&) = delete;
  ExperimentRunner& operator=(const ExperimentRunner&) = delete;

  /// Start a run of validated options (body: the request as given, kept with the run): 202 with its
  /// id and url, or 409 while another runs.
  HttpResponse start(const nlohmann::json& body, sim::ExperimentOptions options);
  /// 200 with every run's summary.
  HttpResponse list() const;
  /// 200 with one run, its tables and result when done; 404 for an unknown id.
  HttpResponse get(const std::string& id) const;
  /// 202 after asking a running experiment to stop; 404 unknown, 409 not running.
  HttpResponse cancel(const std::string& id);
  /// Cancel every run and wait for them (idempotent).
  void stop();

 private:
  struct Run;
  static nlohmann::json to_json(const Run& run, bool full);
  const RobotModel& model_;
  std::function<void(nlohmann::json)> events_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Run>> runs_;
  int next_ = 1;
};

}  // namespace lfd::server
