#pragma once
// An App and its HttpServer on a free loopback port, started and stopped with the object (tests and
// benchmarks of the server), and this process's figures from /proc.
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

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

/// A field of /proc/self/status as a number ("Threads"; "VmRSS" in kB); -1 when absent.
inline long proc_status(const char* key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(std::string(key) + ":", 0) == 0) return std::stol(line.substr(std::strlen(key) + 1));
  return -1;
}

}  // namespace lfd::test
