#include "lfd/server/storage.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/session.hpp"

namespace lfd::server {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_text_file(const fs::path& p, uintmax_t max_bytes) {
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  if (ec) throw Error("cannot read: " + ec.message());
  if (size > max_bytes) throw Error("too large (" + std::to_string(size) + " bytes)", "at most " + std::to_string(max_bytes) + " bytes");
  std::ifstream in(p, std::ios::binary);
  if (!in) throw Error("cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace {

constexpr uintmax_t kMaxFile = 256u << 20;  // a demonstration of 10 minutes at 100 Hz is ~30 MB

}  // namespace

Storage::Storage(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_ / "demonstrations", ec);
  if (ec) throw Error("cannot create the data directory '" + (dir_ / "demonstrations").string() + "': " + ec.message(), "a writable --data-dir");
  for (const fs::path& p : {dir_, dir_ / "demonstrations"}) ::chmod(p.c_str(), 0700);
}

std::string Storage::token() {
  const fs::path tp = dir_ / "token";
  std::string t;
  std::error_code ec;
  if (fs::exists(tp, ec)) {
    try {
      t = read_text_file(tp, 4096);
    } catch (const Error&) {
      t.clear();
    }
    ::chmod(tp.c_str(), 0600);  // a token file left readable by an older version
  }
  t.erase(std::remove_if(t.begin(), t.end(), [](char c) { return !std::isxdigit(static_cast<unsigned char>(c)); }), t.end());
  if (t.size() >= 16) return t;
  std::random_device rd;  // getrandom(2)
  t.clear();
  const char* hex = "0123456789abcdef";
  for (int i = 0; i < 8; ++i) {
    const uint32_t r = rd();
    for (int k = 0; k < 4; ++k) t += hex[r >> (4 * k) & 15];
  }
  write_file_atomic(tp.string(), t + "\n");
  return t;
}

template <class F>
void Storage::write(const std::string& what, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mu_);
    failures_[what] = e.what();
    throw Error(std::string("the data directory cannot be written: ") + e.what(), "free space and write permission in " + dir_.string());
  }
  std::lock_guard<std::mutex> lock(mu_);
  failures_.erase(what);
}

void Storage::save_demonstration(const Demonstration& d) {
  write("demonstrations", [&] { write_file_atomic((dir_ / "demonstrations" / (d.id + ".json")).string(), to_json(d).dump()); });
}

void Storage::save_skill(const Skill& s) {
  write("skill", [&] { save_skill_file(s, (dir_ / "skill.json").string()); });
}

void Storage::save_calibration(const std::vector<Demonstration>& motions) {
  write("calibration", [&] {
    const fs::path cp = dir_ / "calibration.json";
    if (motions.empty()) {
      std::error_code ec;
      fs::remove(cp, ec);
      if (ec) throw Error("cannot remove calibration.json: " + ec.message());
      return;
    }
    json list = json::array();
    for (const Demonstration& m : motions) list.push_back(to_json(without_samples(m)));
    write_file_atomic(cp.string(), json{{"format_version", 1}, {"motions", list}}.dump());
  });
}

void Storage::save_reproduction(const json& result) {
  write("reproduction", [&] {
    write_file_atomic((dir_ / "last_reproduction.json").string(), json{{"format_version", 1}, {"result", result}}.dump());
  });
}

void Storage::remove_demonstration(const std::string& id) {
  write("demonstrations", [&] {
    std::error_code ec;
    fs::remove(dir_ / "demonstrations" / (id + ".json"), ec);
    if (ec) throw Error("cannot remove demonstrations/" + id + ".json: " + ec.message());
  });
}

void Storage::forget() {
  write("forget", [&] {
    std::error_code ec;
    fs::remove(dir_ / "skill.json", ec);
    if (ec) throw Error("cannot remove skill.json: " + ec.message());
    for (const auto& e : fs::directory_iterator(dir_ / "demonstrations")) {
      if (e.path().extension() != ".json") continue;
      fs::remove(e.path(), ec);
      if (ec) throw Error("cannot remove " + e.path().string() + ": " + ec.message());
    }
  });
}

std::string Storage::status() const {
  std::lock_guard<std::mutex> lock(mu_);
  return failures_.empty() ? "ok" : "read-only: " + failures_.begin()->second;
}

std::string keep_file_aside(const fs::path& p, const std::string& why) {
  fs::path to = p;
  to += ".rejected";
  std::error_code ec;
  for (int k = 2; fs::exists(to, ec); ++k) {
    to = p;
    to += ".rejected." + std::to_string(k);
  }
  fs::rename(p, to, ec);
  const std::string what = p.filename().string() + ": " + why;
  if (ec) {
    std::fprintf(stderr, "lfd-server: not using %s (could not move it aside: %s)\n", what.c_str(), ec.message().c_str());
  } else {
    std::fprintf(stderr, "lfd-server: not using %s; kept as %s\n", what.c_str(), to.filename().c_str());
    try {
      write_file_atomic(to.string() + ".why", why + "\n");
    } catch (const std::exception&) {
    }
  }
  return what;
}

void Storage::keep_aside(const fs::path& p, const std::string& why, Restored& r) { r.kept_aside.push_back(keep_file_aside(p, why)); }

namespace {
// A pool learned before an object was named has a part of the current pool's task spaces.
bool within(const std::vector<std::string>& names, const TaskSpacePool& pool) {
  return std::all_of(names.begin(), names.end(), [&](const std::string& n) { return pool.index(n) >= 0; });
}
}  // namespace

Restored Storage::restore(const TaskSpacePool& given, const LearnOptions& learn, int n_points) {
  Restored r;
  r.pool = given;
  const TaskSpacePool& pool = r.pool;
  const fs::path sp = dir_ / "skill.json";
  std::error_code ec;
  if (fs::exists(sp, ec)) {
    try {
      Skill s = skill_from_text(read_text_file(sp, kMaxFile));
      if (s.pool.names() != given.names() && !within(s.pool.names(), given)) throw Error("learned with another task-space pool");
      if (s.pool.names() != given.names()) r.pool = s.pool;  // learned before an object was named: its demonstrations too
      if (s.learned() && s.n_points != n_points) throw Error("has " + std::to_string(s.n_points) + " points", std::to_string(n_points));
      r.skill = std::move(s);
    } catch (const std::exception& e) {  // std::bad_alloc included: never fatal
      keep_aside(sp, e.what(), r);
    }
  }
  const fs::path cp = dir_ / "calibration.json";
  if (fs::exists(cp, ec)) {
    try {
      const json j = parse_json(read_text_file(cp, kMaxFile));
      if (!j.is_object() || j.value("format_version", 0) != 1 || !j.contains("motions") || !j["motions"].is_array())
        throw Error("not a calibration file (format_version 1 with a motions array)");
      std::vector<Demonstration> motions;
      for (const auto& m : j["motions"]) {
        Demonstration d = demonstration_from_json(m);
        // One pool for all motions, the current one or one before an object was named.
        if (motions.empty() ? !within(d.task_spaces, given) : d.task_spaces != motions.front().task_spaces)
          throw Error("motion '" + d.id + "' was recorded with another task-space pool");
        if (d.values.rows() != n_points) throw Error("motion '" + d.id + "' has " + std::to_string(d.values.rows()) + " points", std::to_string(n_points));
        if (!d.values.allFinite() || !std::isfinite(d.duration) || d.duration <= 0) throw Error("motion '" + d.id + "' is not finite");
        motions.push_back(std::move(d));
      }
      if (motions.size() >= 2) (void)calibrate_sigma_max(TaskSpacePool::from_names(motions.front().task_spaces), motions, learn);
      r.calibration = std::move(motions);
    } catch (const std::exception& e) {
      keep_aside(cp, e.what(), r);
    }
  }
  const fs::path rp = dir_ / "last_reproduction.json";
  if (fs::exists(rp, ec)) {
    try {
      json j = parse_json(read_text_file(rp, kMaxFile));
      if (!j.is_object() || j.value("format_version", 0) != 1 || !j.contains("result") || !j["result"].is_object() ||
          !j["result"].contains("drawn") || !j["result"]["drawn"].is_boolean() || !j["result"].contains("strokes_cm") ||
          !j["result"]["strokes_cm"].is_array())
        throw Error("not a reproduction file (format_version 1 with a result that has drawn and strokes_cm)");
      r.last_reproduction = std::move(j["result"]);
    } catch (const std::exception& e) {
      keep_aside(rp, e.what(), r);
    }
  }
  std::vector<std::pair<int, Demonstration>> found;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir_ / "demonstrations", ec)) {
    const std::string name = e.path().filename().string();
    // Every id ever used counts, also of files kept aside: a new demonstration never takes its name.
    if (name.rfind("demo-", 0) == 0) r.next_demonstration = std::max(r.next_demonstration, demonstration_number(name.substr(0, name.find('.'))) + 1);
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  for (const auto& p : files) {
    try {
      Demonstration d = demonstration_from_json(parse_json(read_text_file(p, kMaxFile)));
      if (d.id != p.stem().string()) throw Error("its id '" + d.id + "' is not its file name");
      if (demonstration_number(d.id) <= 0) throw Error("its id '" + d.id + "' is not demo-N");
      // Without a usable skill the demonstrations say the pool (all one, from before a naming or not).
      if (d.task_spaces != pool.names() && !r.skill && found.empty() && within(d.task_spaces, given)) r.pool = TaskSpacePool::from_names(d.task_spaces);
      if (d.task_spaces != pool.names()) throw Error("recorded with another task-space pool");
      if (d.values.rows() != n_points) throw Error("has " + std::to_string(d.values.rows()) + " points", std::to_string(n_points));
      if (!std::isfinite(d.duration) || d.duration <= 0) throw Error("its duration is not a positive number");
      (void)learn_skill(pool, {d}, learn);  // learnable on its own (finite, enough points)
      found.emplace_back(demonstration_number(d.id), std::move(d));
    } catch (const std::exception& e) {
      keep_aside(p, e.what(), r);
    }
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [n, d] : found) r.demonstrations.push_back(std::move(d));
  return r;
}

}  // namespace lfd::server
