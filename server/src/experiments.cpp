#include "lfd/server/experiments.hpp"

#include "lfd/realtime.hpp"

#include <atomic>
#include <chrono>
#include <thread>

namespace lfd::server {

using nlohmann::json;

struct ExperimentRunner::Run {
  std::string id;
  json request;
  sim::ExperimentOptions options;
  std::atomic<int> done{0}, total{0};
  std::atomic<bool> cancel{false};
  std::string status = "running";  // running, done, failed, cancelled (under mu_)
  std::string error, tables;
  json result;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now(), finished;
  std::thread thread;
};

ExperimentRunner::ExperimentRunner(const RobotModel& model, std::function<void(json)> events) : model_(model), events_(std::move(events)) {}

ExperimentRunner::~ExperimentRunner() { stop(); }

json ExperimentRunner::to_json(const Run& run, bool full) {
  const auto end = run.status == "running" ? std::chrono::steady_clock::now() : run.finished;
  json j = {{"id", run.id}, {"status", run.status}, {"done", run.done.load()}, {"total", run.total.load()},
            {"request", run.request}, {"elapsed_s", std::chrono::duration<double>(end - run.started).count()}};
  if (!run.error.empty()) j["error"] = run.error;
  if (full && run.status == "done") {
    j["result"] = run.result;
    j["tables"] = run.tables;
  }
  return j;
}

HttpResponse ExperimentRunner::start(const json& body, sim::ExperimentOptions o) {
  std::shared_ptr<Run> run;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [id, r] : runs_)
      if (r->status == "running")
        return error_response(409, "experiment " + id + " is still running", "wait for it, or DELETE /api/v1/experiments/" + id);
    run = std::make_shared<Run>();
    run->id = "exp-" + std::to_string(next_++);
    json req = body;
    req["conditions"] = json::array();
    for (auto c : o.conditions) req["conditions"].push_back(sim::condition_name(c));
    req["demos"] = o.max_demos;
    req["trials"] = o.trials;
    req["seed"] = o.seed;
    req["test_cells"] = json::array();
    for (const auto& c : o.test_cells) req["test_cells"].push_back({c[0], c[1]});
    run->request = req;
    runs_[run->id] = run;
  }
  Run* r = run.get();
  o.progress = [this, r](int done, int total) {
    const int before = r->done.exchange(done);
    r->total = total;
    if (total && (done == total || done * 20 / total != before * 20 / total))  // every 5 %
      events_({{"type", "experiment"}, {"id", r->id}, {"status", "running"}, {"done", done}, {"total", total}});
  };
  o.cancelled = [r] { return r->cancel.load(); };
  run->options = o;
  events_({{"type", "experiment"}, {"id", run->id}, {"status", "running"}, {"done", 0}, {"total", 0}});
  run->thread = std::thread([this, r] {
    // A study is bulk work: it yields the cores to serving, dictation (nice 5) and the control loop
    // (real-time); its worker threads inherit this.
    (void)set_this_thread_nice(10);
    std::string status = "done", err, tables;
    json result;
    try {
      const sim::ExperimentResult res = sim::run_experiment(model_, r->options);
      result = sim::experiment_json(res, r->options);
      tables = sim::format_tables(res, r->options);
    } catch (const std::exception& e) {
      status = r->cancel ? "cancelled" : "failed";
      err = e.what();
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      r->status = status;
      r->error = err;
      r->result = std::move(result);
      r->tables = std::move(tables);
      r->finished = std::chrono::steady_clock::now();
    }
    events_({{"type", "experiment"}, {"id", r->id}, {"status", status}, {"done", r->done.load()}, {"total", r->total.load()}});
  });
  std::lock_guard<std::mutex> lock(mu_);
  json j = to_json(*run, false);
  j["url"] = "/api/v1/experiments/" + run->id;
  return json_response(202, j);
}

HttpResponse ExperimentRunner::list() const {
  std::lock_guard<std::mutex> lock(mu_);
  json out = json::array();
  for (const auto& [id, run] : runs_) out.push_back(to_json(*run, false));
  return json_response(200, out);
}

HttpResponse ExperimentRunner::get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = runs_.find(id);
  if (it == runs_.end()) return error_response(404, "no experiment '" + id + "'", "GET /api/v1/experiments lists them");
  return json_response(200, to_json(*it->second, true));
}

HttpResponse ExperimentRunner::cancel(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = runs_.find(id);
  if (it == runs_.end()) return error_response(404, "no experiment '" + id + "'", "GET /api/v1/experiments lists them");
  if (it->second->status != "running") return error_response(409, "experiment " + id + " is not running");
  it->second->cancel = true;
  return json_response(202, to_json(*it->second, false));
}

void ExperimentRunner::stop() {
  std::vector<std::shared_ptr<Run>> runs;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [id, run] : runs_) {
      run->cancel = true;
      runs.push_back(run);
    }
  }
  for (auto& run : runs)
    if (run->thread.joinable()) run->thread.join();
}

}  // namespace lfd::server
