#pragma once
// An App and its HttpServer on a free loopback port, started and stopped with the object (tests and
// benchmarks of the server), and this process's figures from /proc.
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "lfd/server/http.hpp"
#include "server/client.hpp"

namespace lfd::test {

struct RunningServer {
  std::unique_ptr<server::App> app;
  std::unique_ptr<server::HttpServer> http;
  unsigned short port = 0;
  explicit RunningServer(const server::AppOptions& opt, server::ServerLimits lim = {}) {
    app = std::make_unique<server::App>(opt);
    http = std::make_unique<server::HttpServer>(*app, "127.0.0.1", 0, lim);
    app->start();
    http->start();
    port = http->port();
  }
  ~RunningServer() {
    http->stop();
    app->stop();
  }
  Result get(const std::string& t) { return request(port, http::verb::get, t, "", app->token()); }
  Result post(const std::string& t, const std::string& body) { return request(port, http::verb::post, t, body, app->token()); }
  Result put(const std::string& t, const std::string& body) { return request(port, http::verb::put, t, body, app->token()); }
  Result say(const std::string& text) { return post("/api/v1/commands", json{{"text", text}}.dump()); }
  bool alive() { return request(port, http::verb::get, "/api/v1/health").status == 200; }
};

/// Teach the drawing skill (teach_skill) into opt's data directory with a server that runs as fast as
/// it can, then stop it: a real-time server started on that directory afterwards has the skill.
inline void teach_skill_into(const server::AppOptions& opt) {
  server::AppOptions fast = opt;
  fast.sim_speed = 0;
  RunningServer t(fast);
  teach_skill(t.port, t.app->token());
}

/// A field of /proc/self/status as a number ("Threads"; "VmRSS" in kB); -1 when absent.
inline long proc_status(const char* key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(std::string(key) + ":", 0) == 0) return std::stol(line.substr(std::strlen(key) + 1));
  return -1;
}

/// The pids of this process's children running `name` (their /proc/PID/stat: comm and parent).
inline std::vector<int> child_processes(const std::string& name) {
  std::vector<int> out;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.empty() || !std::isdigit(static_cast<unsigned char>(pid[0]))) continue;
    std::ifstream in(e.path() / "stat");
    std::string stat;
    if (!std::getline(in, stat)) continue;
    const auto open = stat.find('('), close = stat.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    char state = 0;
    int ppid = 0;
    rest >> state >> ppid;
    if (stat.substr(open + 1, close - open - 1) == name.substr(0, 15) && ppid == ::getpid() && state != 'Z') out.push_back(std::stoi(pid));
  }
  return out;
}

}  // namespace lfd::test
