#include "lfd/server/experiments.hpp"

#include "lfd/realtime.hpp"

#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <thread>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/server/storage.hpp"
#include "lfd/skill.hpp"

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
  double elapsed = -1;  // s, of a run read back from its file (its clock times are this process's)
  std::thread thread;
};

namespace {
// "exp-N" -> N, or 0 for anything else.
int run_number(const std::string& id) {
  if (id.rfind("exp-", 0) != 0 || id.size() < 5 || id.size() > 13) return 0;
  for (size_t i = 4; i < id.size(); ++i)
    if (id[i] < '0' || id[i] > '9') return 0;
  const long n = std::stol(id.substr(4));
  return n > 0 && n < 1000000000 ? static_cast<int>(n) : 0;
}
}  // namespace

ExperimentRunner::ExperimentRunner(const RobotModel& model, std::function<void(json)> events, std::filesystem::path dir)
    : model_(model), events_(std::move(events)), dir_(std::move(dir)) {
  if (!dir_.empty()) restore();
}

void ExperimentRunner::restore() {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) {  // the session's storage says what is wrong with the directory; runs are kept in memory
    std::fprintf(stderr, "lfd-server: experiments are not kept: cannot create %s: %s\n", dir_.c_str(), ec.message().c_str());
    dir_.clear();
    return;
  }
  ::chmod(dir_.c_str(), 0700);
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    const fs::path p = entry.path();
    if (p.extension() != ".json") continue;
    const std::string id = p.stem().string();
    const int n = run_number(id);
    next_ = std::max(next_, n + 1);  // also above a file kept aside: an id is never given twice
    try {
      if (!n) throw Error("not an experiment's file (exp-N.json)");
      json j;
      try {
        j = parse_json(read_text_file(p, 64u << 20));
      } catch (const json::exception& e) {
        throw Error(std::string("malformed JSON: ") + e.what());
      }
      if (!j.is_object() || j.value("id", "") != id) throw Error("its 'id' is not " + id);
      const std::string status = j.value("status", "");
      if (status != "done" && status != "failed" && status != "cancelled") throw Error("status '" + status + "' (done, failed or cancelled)");
      if (!j.contains("request") || !j["request"].is_object()) throw Error("no 'request' object");
      if (status == "done" && (!j.contains("result") || !j["result"].is_object() || !j["result"].contains("trials") || !j.value("tables", json()).is_string()))
        throw Error("done without its 'result' and 'tables'");
      auto run = std::make_shared<Run>();
      run->id = id;
      run->request = j["request"];
      run->status = status;
      run->done = j.value("done", 0);
      run->total = j.value("total", 0);
      run->error = j.value("error", "");
      run->elapsed = j.value("elapsed_s", 0.0);
      if (status == "done") {
        run->result = j["result"];
        run->tables = j["tables"].get<std::string>();
      }
      runs_[n] = run;
    } catch (const std::exception& e) {  // json's type errors and std::bad_alloc too: never fatal
      kept_aside_.push_back(keep_file_aside(p, e.what()));
    }
  }
}

void ExperimentRunner::keep(const Run& run) const {
  if (dir_.empty()) return;
  const json j = to_json(run, true);
  try {
    write_file_atomic((dir_ / (run.id + ".json")).string(), j.dump(-1, ' ', false, json::error_handler_t::replace));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfd-server: experiment %s not kept: %s\n", run.id.c_str(), e.what());
  }
}

ExperimentRunner::~ExperimentRunner() { stop(); }

json ExperimentRunner::to_json(const Run& run, bool full) {
  const auto end = run.status == "running" ? std::chrono::steady_clock::now() : run.finished;
  const double elapsed = run.elapsed >= 0 ? run.elapsed : std::chrono::duration<double>(end - run.started).count();
  json j = {{"id", run.id}, {"status", run.status}, {"done", run.done.load()}, {"total", run.total.load()},
            {"request", run.request}, {"elapsed_s", elapsed}};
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
    for (const auto& [n, r] : runs_)
      if (r->status == "running")
        return error_response(409, "experiment " + r->id + " is still running", "wait for it, or DELETE /api/v1/experiments/" + r->id);
    run = std::make_shared<Run>();
    const int n = next_++;
    run->id = "exp-" + std::to_string(n);
    json req = body;
    req["conditions"] = json::array();
    for (auto c : o.conditions) req["conditions"].push_back(sim::condition_name(c));
    req["demos"] = o.max_demos;
    req["trials"] = o.trials;
    req["seed"] = o.seed;
    req["test_cells"] = json::array();
    for (const auto& c : o.test_cells) req["test_cells"].push_back({c[0], c[1]});
    run->request = req;
    runs_[n] = run;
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
      keep(*r);  // on disk before anyone can see that it ended (a GET meanwhile waits for the write)
      // Told on the events under the same lock: a client that GETs the run as ended finds its event
      // (told after the lock, a GET could come between them; the run's thread is at nice 10).
      events_({{"type", "experiment"}, {"id", r->id}, {"status", status}, {"done", r->done.load()}, {"total", r->total.load()}});
    }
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

HttpResponse ExperimentRunner::get(const std::string& path) const {
  const bool csv = path.size() > 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
  const std::string id = csv ? path.substr(0, path.size() - 4) : path;
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = runs_.find(run_number(id));
  if (it == runs_.end() || it->second->id != id) return error_response(404, "no experiment '" + id + "'", "GET /api/v1/experiments lists them");
  const Run& run = *it->second;
  if (!csv) return json_response(200, to_json(run, true));
  if (run.status != "done") return error_response(409, "experiment " + id + " is " + run.status + ": no results", "a done experiment's CSV");
  std::ostringstream o;
  o << "condition,n,corrections,column,row,trial,drawn,d_min_cm,d_max_cm,length_cm,peak_speed_pct\n";
  auto num = [&](const json& t, const char* k) {
    if (t.contains(k) && t[k].is_number()) o << t[k].get<double>();
  };
  o.precision(10);
  for (const auto& t : run.result["trials"]) {
    const json cell = t.value("cell", json::array({0, 0}));
    o << t.value("condition", "") << ',' << t.value("n", 0) << ',' << t.value("corrections", 0) << ',' << cell.at(0).get<int>() << ','
      << cell.at(1).get<int>() << ',' << t.value("trial", 0) << ',' << (t.value("drawn", false) ? "true" : "false");
    for (const char* k : {"d_min_cm", "d_max_cm", "length_cm", "peak_speed_pct"}) {
      o << ',';
      num(t, k);
    }
    o << '\n';
  }
  return {200, "text/csv; charset=utf-8", o.str()};
}

HttpResponse ExperimentRunner::cancel(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = runs_.find(run_number(id));
  if (it == runs_.end() || it->second->id != id) return error_response(404, "no experiment '" + id + "'", "GET /api/v1/experiments lists them");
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
