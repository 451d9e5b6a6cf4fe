// Every JSON route body through App::handle: the first byte picks the route, the rest is the body.
// The App is made once and not started (jobs run inline, nothing moves in real time); POST /experiments
// is fuzzed through experiment_options (its validation), not run.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <unistd.h>

#include "lfd/error.hpp"
#include "lfd/server/app.hpp"
#include "lfd/server/guard.hpp"

using namespace lfd::server;

namespace {
App& app() {
  static std::unique_ptr<App> a = [] {
    AppOptions o;
    o.data_dir = (std::filesystem::temp_directory_path() / ("lfd-fuzz-routes-" + std::to_string(::getpid()))).string();
    o.sim_speed = 0;
    return std::make_unique<App>(o);
  }();
  return *a;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  struct Route {
    const char* method;
    const char* path;
  };
  static const Route routes[] = {{"POST", "/api/v1/commands"}, {"PUT", "/api/v1/sim/scene"}, {"GET", "/api/v1/events"},
                                 {"GET", "/api/v1/skill/trajectories"}, {"GET", "/api/v1/state"}, {"GET", "/api/v1/skill/precision"}};
  const std::string rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  const uint8_t pick = data[0] % (sizeof routes / sizeof routes[0] + 1);
  if (pick == sizeof routes / sizeof routes[0]) {  // the experiment request's validation
    const nlohmann::json b = nlohmann::json::parse(rest, nullptr, false);
    if (b.is_discarded()) return 0;
    try {
      (void)experiment_options(b, app().options());
    } catch (const lfd::Error&) {
    }
    return 0;
  }
  HttpRequest r;
  r.method = routes[pick].method;
  r.path = routes[pick].path;
  r.authorization = "Bearer " + app().token();
  r.host = "127.0.0.1";
  if (r.method == "GET") r.query = rest;  // query strings: since=, task_space=, points=
  else r.body = rest;
  const HttpResponse res = app().handle(r);
  if (res.status >= 500) {
    std::fprintf(stderr, "status %d for %s %s: %s\n", res.status, r.method.c_str(), r.path.c_str(), res.body.c_str());
    __builtin_trap();  // a client's input must never be a server error
  }
  if (!lfd::server::valid_utf8(res.body)) __builtin_trap();
  return 0;
}
