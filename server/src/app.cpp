#include "lfd/server/app.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "lfd/error.hpp"

namespace lfd::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

HttpResponse json_response(int status, const json& j) { return {status, "application/json", j.dump()}; }

HttpResponse error(int status, const std::string& what, const json& detail = nullptr) {
  json j = {{"error", what}};
  if (!detail.is_null()) j["detail"] = detail;
  return json_response(status, j);
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string new_token() {
  std::random_device rd;
  std::string t;
  const char* hex = "0123456789abcdef";
  for (int i = 0; i < 32; ++i) t += hex[rd() % 16];
  return t;
}

std::string query_value(const std::string& query, const std::string& key) {
  std::stringstream ss(query);
  for (std::string kv; std::getline(ss, kv, '&');) {
    const auto eq = kv.find('=');
    if (eq != std::string::npos && kv.substr(0, eq) == key) {
      std::string v = kv.substr(eq + 1), out;
      for (size_t i = 0; i < v.size(); ++i) {
        if (v[i] == '%' && i + 2 < v.size()) {
          out += static_cast<char>(std::stoi(v.substr(i + 1, 2), nullptr, 16));
          i += 2;
        } else {
          out += v[i] == '+' ? ' ' : v[i];
        }
      }
      return out;
    }
  }
  return "";
}

}  // namespace

App::App(AppOptions opt)
    : opt_(std::move(opt)), cfg_(load_config(opt_.config_path)), model_(RobotModel::from_urdf_file(opt_.urdf_path)),
      grammar_(cfg_.objects), pool_(TaskSpacePool::full(cfg_.object_names())) {
  fs::create_directories(fs::path(opt_.data_dir) / "demonstrations");
  const fs::path tp = fs::path(opt_.data_dir) / "token";
  if (fs::exists(tp)) token_ = read_file(tp);
  token_.erase(std::remove_if(token_.begin(), token_.end(), [](char c) { return !std::isxdigit(static_cast<unsigned char>(c)); }), token_.end());
  if (token_.size() < 16) {
    token_ = new_token();
    write_file_atomic(tp.string(), token_ + "\n");
  }
  ::chmod(tp.c_str(), 0600);
  sim::SimBackendOptions bo;
  bo.truth_poses = opt_.truth_poses;
  robot_ = std::make_unique<sim::SimBackend>(model_, bo);
  session_ = std::make_unique<TeachingSession>(model_, *robot_, pool_, cfg_.learn, cfg_.controller, grammar_);
  restore();
  session_->on_demonstration = [this](const Demonstration& d) {
    persist_demonstration(d);
    event({{"type", "demonstration"}, {"id", d.id}, {"duration", d.duration}});
  };
  session_->on_skill = [this](const Skill& s) {
    persist_skill(s);
    event({{"type", "skill"}, {"demonstrations", s.demonstrations.size()}});
  };
  session_->on_forget = [this] {
    std::error_code ec;
    fs::remove(fs::path(opt_.data_dir) / "skill.json", ec);
    for (const auto& e : fs::directory_iterator(fs::path(opt_.data_dir) / "demonstrations", ec)) fs::remove(e.path(), ec);
  };
}

App::~App() { stop(); }

void App::restore() {
  const fs::path dir(opt_.data_dir);
  std::optional<Skill> stored;
  if (fs::exists(dir / "skill.json")) {
    try {
      stored = load_skill_file((dir / "skill.json").string());
    } catch (const Error& e) {
      // Never lose data: keep the unreadable file under another name and say why.
      std::fprintf(stderr, "lfd-server: %s; kept as skill.json.unreadable\n", e.what());
      std::error_code ec;
      fs::rename(dir / "skill.json", dir / "skill.json.unreadable", ec);
    }
  }
  std::vector<std::pair<int, Demonstration>> found;
  for (const auto& e : fs::directory_iterator(dir / "demonstrations")) {
    if (e.path().extension() != ".json") continue;
    try {
      Demonstration d = demonstration_from_json(json::parse(read_file(e.path())));
      if (d.task_spaces != pool_.names()) throw Error("recorded with another task-space pool");
      int n = 0;
      std::sscanf(d.id.c_str(), "demo-%d", &n);
      found.emplace_back(n, std::move(d));
    } catch (const std::exception& ex) {
      std::fprintf(stderr, "lfd-server: skipping %s: %s\n", e.path().c_str(), ex.what());
    }
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Demonstration> demos;
  for (auto& [n, d] : found) demos.push_back(std::move(d));
  if (demos.empty()) return;
  const Skill* previous = stored && stored->pool.names() == pool_.names() ? &*stored : nullptr;
  Skill skill = learn_skill(pool_, demos, cfg_.learn, previous);
  session_->restore(std::move(skill), std::move(demos));
}

void App::persist_demonstration(const Demonstration& d) {
  write_file_atomic((fs::path(opt_.data_dir) / "demonstrations" / (d.id + ".json")).string(), to_json(d).dump());
}

void App::persist_skill(const Skill& s) { save_skill_file(s, (fs::path(opt_.data_dir) / "skill.json").string()); }

void App::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { loop(); });
}

void App::stop() {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
}

template <class F>
auto App::on_loop(F f) -> decltype(f()) {
  using R = decltype(f());
  auto task = std::make_shared<std::packaged_task<R()>>(std::move(f));
  auto fut = task->get_future();
  {
    std::lock_guard<std::mutex> lock(jobs_mu_);
    jobs_.push_back([task] { (*task)(); });
  }
  if (!running_) {  // no loop thread (not started): run it here
    std::deque<std::function<void()>> jobs;
    {
      std::lock_guard<std::mutex> lock(jobs_mu_);
      jobs.swap(jobs_);
    }
    for (auto& j : jobs) j();
  }
  return fut.get();
}

void App::loop() {
  using clock = std::chrono::steady_clock;
  auto wall0 = clock::now();
  double sim0 = robot_->state().time;
  while (running_) {
    std::deque<std::function<void()>> jobs;
    {
      std::lock_guard<std::mutex> lock(jobs_mu_);
      jobs.swap(jobs_);
    }
    for (auto& j : jobs) j();
    tick_once();
    if (opt_.sim_speed > 0) {
      const double sim = robot_->state().time;
      const auto due = wall0 + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>((sim - sim0) / opt_.sim_speed));
      const auto now = clock::now();
      if (due > now) std::this_thread::sleep_until(due);
      else if (now - due > std::chrono::milliseconds(100)) {  // fell behind: re-sync instead of racing
        wall0 = now;
        sim0 = sim;
      }
    }
  }
}

void App::tick_once() {
  sim::World& w = robot_->world();
  if (teacher_) teacher_->apply(w, w.time() - teacher_start_);
  robot_->step();
  session_->tick(w.time());
  for (auto& said : session_->take_events()) event({{"type", "said"}, {"text", said}});
  if (teacher_ && w.time() - teacher_start_ >= teacher_->duration()) {
    teacher_.reset();
    if (teacher_done_) {
      auto done = std::move(teacher_done_);
      teacher_done_ = nullptr;
      done();
    }
  }
  const Mode m = session_->mode();
  if (m == Mode::reproducing && last_mode_ != Mode::reproducing && last_mode_ != Mode::correcting) w.clear_drawing();
  if (last_mode_ == Mode::reproducing && m != Mode::reproducing && m != Mode::correcting) finish_reproduction_result();
  last_mode_ = m;
}

void App::event(json e) {
  std::lock_guard<std::mutex> lock(events_mu_);
  e["seq"] = next_seq_++;
  events_.push_back(std::move(e));
  if (events_.size() > 500) events_.pop_front();
}

json App::events_since(long since) {
  std::lock_guard<std::mutex> lock(events_mu_);
  json out = json::array();
  for (const auto& e : events_)
    if (e["seq"].get<long>() > since) out.push_back(e);
  return out;
}

void App::finish_reproduction_result() {
  sim::World& w = robot_->world();
  const auto cell = w.block_cell("blue_block");
  json poly = json::array();
  for (const auto& s : w.strokes()) {
    json stroke = json::array();
    for (const auto& p : s.points) stroke.push_back({100 * p.x(), 100 * p.y()});
    poly.push_back(stroke);
  }
  json r = {{"strokes_cm", poly}, {"blue_block", {cell[0], cell[1]}}, {"time", w.time()}};
  if (w.paper().valid(cell[0], cell[1] + 1)) {
    const Eigen::Vector2d target = w.paper().cell_center_paper(cell[0], cell[1] + 1);
    const sim::DrawingMetrics m = sim::drawing_metrics(w.strokes(), target);
    r["target_cm"] = {100 * target.x(), 100 * target.y()};
    r["drawn"] = m.drawn;
    if (m.drawn) {
      r["d_min_cm"] = 100 * m.d_min;
      r["d_max_cm"] = 100 * m.d_max;
      r["length_cm"] = 100 * m.length;
    }
  }
  last_reproduction_ = r;
  event({{"type", "reproduction"}, {"result", r}});
}

json App::state_json() {
  const RobotSnapshot s = robot_->state();
  json objects = json::object();
  for (const auto& [name, T] : s.objects) objects[name] = pose_to_json(T);
  json cells = json::object();
  for (const char* b : {"blue_block", "green_block"}) cells[b] = robot_->world().block_cell(b);
  return {{"time", s.time},
          {"mode", mode_name(session_->mode())},
          {"joint_names", s.joint_names},
          {"q", to_json(s.q)},
          {"arm_relaxed", {s.arm_relaxed[0], s.arm_relaxed[1]}},
          {"objects", objects},
          {"scene", cells},
          {"base_pose", {s.base_pose.x(), s.base_pose.y(), s.base_pose.z()}},
          {"pencil_cm", [&] {
             const Eigen::Vector2d p = robot_->world().paper().to_paper(robot_->world().pencil_tip());
             return json{100 * p.x(), 100 * p.y()};
           }()},
          {"demonstrations", session_->demonstrations().size()},
          {"skill_learned", session_->skill().learned()},
          {"healthy", s.healthy}};
}

HttpResponse App::handle(const HttpRequest& req) {
  try {
    return route(req);
  } catch (const Error& e) {
    return error(400, e.what(), e.accepted().empty() ? json(nullptr) : json(e.accepted()));
  } catch (const std::exception& e) {
    return error(500, std::string("internal error: ") + e.what());
  }
}

HttpResponse App::route(const HttpRequest& req) {
  const std::string api = "/api/v1";
  if (req.path.rfind(api, 0) != 0) {
    if (req.method != "GET" && req.method != "HEAD") return error(405, "only GET is served outside /api/v1");
    return static_file(req.path);
  }
  const std::string p = req.path.substr(api.size());
  const bool mutating = req.method != "GET" && req.method != "HEAD";
  if (mutating) {
    const std::string bearer = "Bearer ";
    const std::string given = req.authorization.rfind(bearer, 0) == 0 ? req.authorization.substr(bearer.size())
                                                                       : query_value(req.query, "token");
    if (given != token_) return error(401, given.empty() ? "missing access token" : "wrong access token",
                                      "Authorization: Bearer <token from the server's URL or <data-dir>/token>");
  }
  auto body_json = [&]() -> json {
    try {
      return json::parse(req.body);
    } catch (const json::parse_error& e) {
      throw Error(std::string("malformed JSON: ") + e.what(), "a JSON object");
    }
  };
  if (req.method == "GET" && p == "/health") return json_response(200, {{"ok", true}, {"backend", "sim"}});
  if (req.method == "GET" && p == "/events") {
    const std::string since = query_value(req.query, "since");
    long n = 0;
    try {
      n = since.empty() ? 0 : std::stol(since);
    } catch (const std::exception&) {
      return error(400, "since must be a number", "/events?since=SEQ");
    }
    return json_response(200, events_since(n));
  }
  if (req.method == "GET" && p == "/grammar") return json_response(200, {{"sentences", grammar_.sentences()}, {"jsgf", grammar_.jsgf()}});
  if (req.method == "GET" && p == "/state") return json_response(200, on_loop([this] { return state_json(); }));
  if (req.method == "POST" && p == "/commands") {
    const json b = body_json();
    if (!b.is_object() || !b.contains("text") || !b["text"].is_string()) return error(400, "the body needs a string \"text\"", {{"example", {{"text", "pay attention"}}}});
    const std::string text = b["text"].get<std::string>();
    Command c;
    try {
      c = grammar_.parse(text);
    } catch (const Error& e) {
      json j = {{"error", e.what()}, {"detail", "unknown command"}, {"suggestions", grammar_.suggestions(text)}};
      return json_response(422, j);
    }
    const Reply r = on_loop([&] { return session_->apply(c, robot_->world().time()); });
    const json out = {{"accepted", r.accepted}, {"command", command_name(c.type)}, {"reply", r.text}, {"mode", mode_name(r.mode)}};
    event({{"type", "command"}, {"text", text}, {"result", out}});
    return json_response(200, out);
  }
  if (req.method == "GET" && p == "/skill") return json_response(200, on_loop([this] { return skill_to_json(session_->skill()); }));
  if (req.method == "GET" && p == "/skill/precision") {
    return json_response(200, on_loop([this] {
      const Skill& s = session_->skill();
      json spaces = json::object();
      if (s.learned())
        for (int i = 0; i < s.pool.size(); ++i)
          spaces[s.pool.spaces()[i].name] = {{"importance", importance_name(s.importance[i])}, {"precision", to_json(Eigen::VectorXd(s.precision.col(i)))}};
      return json{{"learned", s.learned()}, {"times", s.learned() ? to_json(s.times()) : json::array()}, {"task_spaces", spaces}};
    }));
  }
  if (req.method == "GET" && p == "/skill/trajectories") {
    const std::string name = query_value(req.query, "task_space");
    return on_loop([&]() -> HttpResponse {
      const Skill& s = session_->skill();
      const int i = s.pool.index(name);
      if (i < 0) return error(404, "no task space '" + name + "'", s.pool.names());
      if (!s.learned()) return error(409, "no skill learned yet");
      const TrajectoryBand b = trajectory_band(s, i);
      return json_response(200, {{"task_space", name}, {"times", to_json(b.times)}, {"mean", to_json(b.mean)}, {"std", to_json(b.std)}});
    });
  }
  if (req.method == "GET" && p == "/demonstrations") {
    return json_response(200, on_loop([this] {
      json list = json::array();
      for (const auto& d : session_->demonstrations())
        list.push_back({{"id", d.id}, {"duration", d.duration}, {"samples", d.samples.size()}});
      return list;
    }));
  }
  if (req.method == "GET" && p == "/reproductions/last") {
    const json r = on_loop([this] { return last_reproduction_; });
    if (r.is_null()) return error(404, "no reproduction yet", "say \"imitate\" first");
    return json_response(200, r);
  }
  if (p == "/sim/scene" && req.method == "GET")
    return json_response(200, on_loop([this] { return state_json()["scene"]; }));
  if (p == "/sim/scene" && req.method == "PUT") {
    const json b = body_json();
    if (!b.is_object()) return error(400, "the body must map block names to cells", {{"blue_block", {2, 5}}});
    return on_loop([&]() -> HttpResponse {
      for (auto it = b.begin(); it != b.end(); ++it) {
        const json& v = it.value();
        if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer())
          return error(400, "cell of '" + it.key() + "' must be [column, row]", {{"blue_block", {2, 5}}});
        robot_->world().place_block(it.key(), v[0].get<int>(), v[1].get<int>());
      }
      robot_->refresh_perception();  // the next command sees the new scene
      return json_response(200, state_json()["scene"]);
    });
  }
  if (p == "/sim/teacher/demonstrate" && req.method == "POST") {
    auto done = std::make_shared<std::promise<json>>();
    auto fut = done->get_future();
    const json started = on_loop([&]() -> json {
      if (teacher_) return {{"error", "the teacher is already demonstrating"}};
      const Mode m = session_->mode();
      if (m != Mode::idle && m != Mode::learning) return {{"error", std::string("not now: the robot is ") + mode_name(m)}};
      sim::World& w = robot_->world();
      const double now = w.time();
      if (m == Mode::idle) session_->command("pay attention", now);
      // The teacher takes the arm to the start pose, then says "start demonstration" as a person would.
      if ((w.pencil_tip() - sim::teacher_start_tip(w)).norm() > 0.03) w.reset(sim::posture_for_tip(w, sim::teacher_start_tip(w)));
      Reply r = session_->command("start demonstration", now);
      if (!r.accepted) {
        session_->command("new demonstration", now);
        r = session_->command("start demonstration", now);
      }
      if (!r.accepted) return {{"error", r.text}};
      const auto cell = w.block_cell("blue_block");
      if (!w.paper().valid(cell[0], cell[1] + 1)) return {{"error", "the blue block is on the last row: no cell below it"}};
      static std::mt19937 rng(1);
      teacher_.emplace(w, w.paper().cell_center(cell[0], cell[1] + 1), rng);
      teacher_start_ = now;
      teacher_done_ = [this, done] {
        const Reply stop = session_->command("stop demonstration", robot_->world().time());
        done->set_value({{"accepted", stop.accepted}, {"reply", stop.text}, {"demonstrations", session_->demonstrations().size()},
                         {"mode", mode_name(session_->mode())}});
      };
      return {{"started", true}};
    });
    if (started.contains("error")) return error(409, started["error"].get<std::string>());
    if (!running_) return error(503, "the control loop is not running");
    if (fut.wait_for(std::chrono::seconds(120)) != std::future_status::ready) return error(504, "the demonstration did not finish");
    return json_response(200, fut.get());
  }
  return error(404, "no route " + req.method + " " + req.path);
}

HttpResponse App::static_file(const std::string& path) const {
  if (opt_.web_root.empty()) return error(404, "no dashboard is served (start with --web-root DIR)");
  std::string rel = path == "/" ? "/index.html" : path;
  // No way out of the web root: reject dot segments and anything that resolves outside it.
  if (rel.find("..") != std::string::npos || rel.find('\\') != std::string::npos || rel.find('\0') != std::string::npos)
    return error(404, "not found");
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(opt_.web_root, ec);
  const fs::path file = fs::weakly_canonical(root / rel.substr(1), ec);
  const auto rs = root.string(), fsn = file.string();
  if (ec || fsn.compare(0, rs.size(), rs) != 0 || !fs::is_regular_file(file)) return error(404, "not found");
  const std::string ext = file.extension().string();
  const std::string type = ext == ".html" ? "text/html" : ext == ".js" ? "text/javascript" : ext == ".css" ? "text/css"
                           : ext == ".png" ? "image/png" : ext == ".svg" ? "image/svg+xml" : ext == ".json" ? "application/json"
                                                                                             : "application/octet-stream";
  return {200, type, read_file(file)};
}

}  // namespace lfd::server
