// lfd-bench-server: the server's figures over real loopback sockets, as JSON on stdout.
//   stream: N WebSocket clients read the state stream while a reproduction runs; per state frame the
//           delay from the server's stamp to its arrival, and the frame rate each client sees.
//   state:  an open-loop load generator sends GET /api/v1/state at a fixed rate over keep-alive
//           connections while a reproduction runs; latency from each request's scheduled time (so a
//           stalled server cannot hide its queue: no coordinated omission).
// The skill is taught first on a fast server (three demonstrations by the simulated teacher, the spoken
// selection), then the measured server runs in real time on the same data directory.
//
//   build/lfd-bench-server [--clients 10] [--rate 500] [--seconds 5] [--quick]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "lfd/cli.hpp"
#include "lfd/error.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/http.hpp"
#include "bench/stats.hpp"
#include "server/client.hpp"

using namespace lfd;
using namespace lfd::server;
using namespace lfd::test;
namespace fs = std::filesystem;
using clk = std::chrono::steady_clock;

namespace {

int64_t now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}


struct Running {
  std::unique_ptr<App> app;
  std::unique_ptr<HttpServer> http;
  Running(const AppOptions& o) {
    app = std::make_unique<App>(o);
    http = std::make_unique<HttpServer>(*app, "127.0.0.1", 0);
    app->start();
    http->start();
  }
  ~Running() {
    http->stop();
    app->stop();
  }
  unsigned short port() const { return http->port(); }
  Result say(const std::string& t) { return request(port(), http::verb::post, "/api/v1/commands", json{{"text", t}}.dump(), app->token()); }
  std::string mode() { return request(port(), http::verb::get, "/api/v1/state", "", app->token()).j()["mode"]; }
};

void check(bool ok, const std::string& what) {
  if (!ok) throw Error("benchmark setup failed: " + what);
}

void teach(const AppOptions& base) {
  AppOptions o = base;
  o.sim_speed = 0;
  Running s(o);
  teach_skill(s.port(), s.app->token());
}

// Start a reproduction and wait until it runs.
void imitate(Running& s) {
  const Result r = s.say("imitate");
  check(r.status == 200 && r.j()["mode"] == "reproducing", "imitate: " + r.body);
}

json stream_benchmark(Running& s, int clients) {
  std::atomic<bool> go{true}, measuring{false};
  std::mutex mu;
  std::vector<double> delays_ms;
  std::vector<double> rates;
  std::vector<std::thread> threads;
  std::atomic<int> connected{0};
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&] {
      WsClient ws(s.port(), s.app->token());
      ++connected;
      std::vector<double> mine;
      int frames = 0;
      clk::time_point first{}, last{};
      while (go) {
        const json m = ws.read();
        if (m["type"] != "state") continue;
        const double d = (now_us() - m["stamp_us"].get<int64_t>()) / 1000.0;
        if (!measuring || m["state"]["mode"] != "reproducing") continue;
        mine.push_back(d);
        last = clk::now();
        if (frames++ == 0) first = last;
      }
      std::lock_guard<std::mutex> lock(mu);
      delays_ms.insert(delays_ms.end(), mine.begin(), mine.end());
      if (frames > 1) rates.push_back((frames - 1) / std::chrono::duration<double>(last - first).count());
    });
  while (connected < clients) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  imitate(s);
  measuring = true;
  while (s.mode() == "reproducing") std::this_thread::sleep_for(std::chrono::milliseconds(50));
  measuring = false;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  go = false;
  for (auto& t : threads) t.join();
  return {{"clients", clients}, {"delay", percentiles(delays_ms, "ms")}, {"rate_per_client", percentiles(rates, "Hz")}};
}

json state_benchmark(Running& s, double rate, double seconds, int connections) {
  imitate(s);
  std::mutex mu;
  std::vector<double> lat_ms;
  std::atomic<int> errors{0}, sent{0};
  const auto t0 = clk::now() + std::chrono::milliseconds(50);
  const auto period = std::chrono::duration<double>(connections / rate);
  std::vector<std::thread> threads;
  const std::string token = s.app->token();
  for (int c = 0; c < connections; ++c)
    threads.emplace_back([&, c] {
      net::io_context ioc;
      net::ip::tcp::socket sock(ioc);
      sock.connect({net::ip::make_address("127.0.0.1"), s.port()});
      beast::flat_buffer buf;
      std::vector<double> mine;
      // Connection c sends at t0 + (c / connections + k) * period: together `rate` requests per second.
      for (int k = 0;; ++k) {
        const auto due = t0 + std::chrono::duration_cast<clk::duration>(period * (k + static_cast<double>(c) / connections));
        if (due - t0 > std::chrono::duration<double>(seconds)) break;
        std::this_thread::sleep_until(due);
        http::request<http::empty_body> req{http::verb::get, "/api/v1/state", 11};
        req.set(http::field::host, "127.0.0.1");
        req.set(http::field::authorization, "Bearer " + token);
        req.keep_alive(true);
        beast::error_code ec;
        http::write(sock, req, ec);
        http::response<http::string_body> res;
        if (!ec) http::read(sock, buf, res, ec);
        ++sent;
        if (ec || res.result_int() != 200) {
          ++errors;
          continue;
        }
        mine.push_back(std::chrono::duration<double, std::milli>(clk::now() - due).count());
      }
      std::lock_guard<std::mutex> lock(mu);
      lat_ms.insert(lat_ms.end(), mine.begin(), mine.end());
    });
  for (auto& t : threads) t.join();
  const double wall = std::chrono::duration<double>(clk::now() - t0).count();
  const bool still_reproducing = s.mode() == "reproducing";
  while (s.mode() == "reproducing") std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return {{"target_rate", rate}, {"achieved_rate", sent / wall}, {"connections", connections}, {"errors", errors.load()},
          {"latency", percentiles(lat_ms, "ms")}, {"reproduction_running_throughout", still_reproducing}};
}

}  // namespace

int main(int argc, char** argv) {
  keep_heap_resident();
  int clients = 10;
  double rate = 500, seconds = 5;
  Options cli("lfd-bench-server", "[options]: stream delay and GET /state latency during a reproduction (JSON on stdout)");
  cli.integer("--clients", &clients, 1, 10000, "stream clients (default 10)")
      .number("--rate", &rate, 1, 1e6, "GET /state per second (default 500)")
      .number("--seconds", &seconds, 0.1, 1e5, "seconds of GET /state load (default 5)")
      .action("--quick", [&] {
        clients = 2;
        rate = 100;
        seconds = 1;
      }, "a smoke run: 2 clients, 100/s for 1 s");
  try {
    if (const auto code = cli.run(argc, argv)) return *code;
    AppOptions o;
    o.data_dir = (fs::temp_directory_path() / ("lfd-bench-server-" + std::to_string(::getpid()))).string();
    fs::remove_all(o.data_dir);
    std::fprintf(stderr, "teaching the skill ...\n");
    teach(o);
    Running s(o);  // real time, on the taught skill
    std::fprintf(stderr, "stream: %d clients during a reproduction ...\n", clients);
    const json stream = stream_benchmark(s, clients);
    std::fprintf(stderr, "GET /state at %.0f/s for %.1f s during a reproduction ...\n", rate, seconds);
    const json state = state_benchmark(s, rate, seconds, 8);
    const json out = {{"benchmark", "lfd-bench-server"}, {"cores", std::thread::hardware_concurrency()}, {"stream", stream}, {"state", state}};
    std::printf("%s\n", out.dump(2).c_str());
    fs::remove_all(o.data_dir);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfd-bench-server: %s\n", e.what());
    return 1;
  }
}
