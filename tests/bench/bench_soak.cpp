// lfd-bench-soak: the server under load and abuse while a reproduction runs, as JSON on stdout.
//   flood:      N connections, each one GET /api/v1/health with "Connection: close" (64 at a time)
//   slow:       M clients at once that send a request header one byte every 2 s (dropped by the
//               server's read timeout, then they come back)
//   streams:    S WebSocket clients reading the 50 Hz state stream
//   dictations: D WebSocket clients dictating out-of-grammar speech in real time, over and over
//   legit:      one client sending GET /api/v1/state at 20 Hz over keep-alive (latency from each
//               request's scheduled time) and saying "imitate" whenever no reproduction runs
// The clients run in a child process (on the same cores): the server's process is measured alone.
// Reported: the control loop's tick lateness and duration (App::loop_stats), the legitimate client's
// latency and errors, the server process's threads and RSS before the load (after one warm-up round of
// every kind of client), at its peak and after it (every client gone).
//
//   build/lfd-bench-soak [--connections 100000] [--slow 1000] [--streams 200] [--dictations 10] [--quick]
#include <utility>  // before Asio's awaitable.hpp (it uses std::exchange without including it)

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <malloc.h>
#include <sys/resource.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio/co_spawn.hpp>
#include <boost/asio/detached.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/use_awaitable.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "bench/stats.hpp"
#include "lfd/cli.hpp"
#include "lfd/error.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/http.hpp"
#include "lfd/server/speech.hpp"
#include "server/client.hpp"
#include "server/running.hpp"

using namespace lfd;
using namespace lfd::server;
using namespace lfd::test;
namespace fs = std::filesystem;
namespace net = boost::asio;
namespace websocket = boost::beast::websocket;
using tcp = net::ip::tcp;
using clk = std::chrono::steady_clock;
using net::use_awaitable;

namespace {

struct Counters {
  std::atomic<long> flood_ok{0}, flood_503{0}, flood_errors{0};
  std::atomic<long> slow_connections{0}, slow_dropped{0};
  std::atomic<long> stream_frames{0}, stream_drops{0}, streams_open{0};
  std::atomic<long> dictations_done{0}, dictation_errors{0}, dictation_replies{0};
};

const tcp::endpoint& server_ep(unsigned short port) {
  static tcp::endpoint ep;
  ep = {net::ip::make_address("127.0.0.1"), port};
  return ep;
}

std::atomic<int64_t> flood_done_us{0};  // when the last flood connection ended (steady clock)

net::awaitable<void> flood_worker(tcp::endpoint ep, std::atomic<long>& remaining, Counters& c) {
  auto ex = co_await net::this_coro::executor;
  const std::string req = "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  char buf[2048];
  while (remaining-- > 0) {
    try {
      tcp::socket s(ex);
      co_await s.async_connect(ep, use_awaitable);
      co_await net::async_write(s, net::buffer(req), use_awaitable);
      std::string got;
      for (;;) {
        boost::system::error_code ec;
        const size_t n = co_await s.async_read_some(net::buffer(buf), net::redirect_error(use_awaitable, ec));
        got.append(buf, n);
        if (ec) break;
      }
      if (got.rfind("HTTP/1.1 200", 0) == 0) ++c.flood_ok;
      else if (got.rfind("HTTP/1.1 503", 0) == 0) ++c.flood_503;
      else ++c.flood_errors;
    } catch (const std::exception&) {
      ++c.flood_errors;
    }
  }
  flood_done_us = std::chrono::duration_cast<std::chrono::microseconds>(clk::now().time_since_epoch()).count();
}

net::awaitable<void> slow_client(tcp::endpoint ep, const std::atomic<bool>& go, Counters& c) {
  auto ex = co_await net::this_coro::executor;
  const std::string req = "GET /api/v1/state HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ";
  while (go) {
    try {
      tcp::socket s(ex);
      co_await s.async_connect(ep, use_awaitable);
      ++c.slow_connections;
      for (size_t i = 0; go; ++i) {
        const char byte = i < req.size() ? req[i] : 'a';
        co_await net::async_write(s, net::buffer(&byte, 1), use_awaitable);
        net::steady_timer t(ex, std::chrono::seconds(2));
        co_await t.async_wait(use_awaitable);
      }
    } catch (const std::exception&) {
      ++c.slow_dropped;  // the server closed it (read timeout): come back after a pause
    }
    net::steady_timer pause(ex, std::chrono::milliseconds(100));
    co_await pause.async_wait(use_awaitable);
  }
}

net::awaitable<void> stream_client(tcp::endpoint ep, std::string token, const std::atomic<bool>& go, Counters& c) {
  auto ex = co_await net::this_coro::executor;
  while (go) {
    bool open = false;
    try {
      websocket::stream<tcp::socket> ws(ex);
      co_await ws.next_layer().async_connect(ep, use_awaitable);
      co_await ws.async_handshake("127.0.0.1", "/api/v1/stream?token=" + token, use_awaitable);
      ++c.streams_open;
      open = true;
      boost::beast::flat_buffer buf;
      while (go) {
        co_await ws.async_read(buf, use_awaitable);
        buf.consume(buf.size());
        ++c.stream_frames;
      }
      --c.streams_open;
      boost::system::error_code ec;
      ws.next_layer().close(ec);
    } catch (const std::exception&) {
      if (open) --c.streams_open;
      if (go) ++c.stream_drops;
    }
  }
}

net::awaitable<void> dictation_client(tcp::endpoint ep, std::string token, const std::vector<int16_t>& pcm, const std::atomic<bool>& go,
                                      Counters& c) {
  auto ex = co_await net::this_coro::executor;
  try {
    websocket::stream<tcp::socket> ws(ex);
    co_await ws.next_layer().async_connect(ep, use_awaitable);
    co_await ws.async_handshake("127.0.0.1", "/api/v1/stream?token=" + token, use_awaitable);
    // Read everything the server sends (replies, state frames) in its own coroutine.
    net::co_spawn(ex, [&ws, &c, &go]() -> net::awaitable<void> {
      boost::beast::flat_buffer buf;
      try {
        while (go) {
          co_await ws.async_read(buf, use_awaitable);
          if (boost::beast::buffers_to_string(buf.data()).find("\"type\":\"reply\"") != std::string::npos) ++c.dictation_replies;
          buf.consume(buf.size());
        }
      } catch (const std::exception&) {
      }
    }, net::detached);
    while (go) {
      ws.text(true);
      co_await ws.async_write(net::buffer(std::string(R"({"type":"audio_start"})")), use_awaitable);
      ws.binary(true);
      auto due = clk::now();
      for (size_t off = 0; off < pcm.size() && go; off += 320) {  // 20 ms chunks in real time
        co_await ws.async_write(net::buffer(pcm.data() + off, std::min<size_t>(320, pcm.size() - off) * 2), use_awaitable);
        due += std::chrono::milliseconds(20);
        net::steady_timer t(ex, due);
        co_await t.async_wait(use_awaitable);
      }
      ws.text(true);
      co_await ws.async_write(net::buffer(std::string(R"({"type":"audio_end"})")), use_awaitable);
      ++c.dictations_done;
    }
    boost::system::error_code ec;
    ws.next_layer().close(ec);
    net::steady_timer t(ex, std::chrono::milliseconds(50));  // the reader sees the close before ws goes
    co_await t.async_wait(use_awaitable);
  } catch (const std::exception&) {
    ++c.dictation_errors;
  }
}

struct Legit {
  std::vector<double> lat_ms, imitate_ms;
  long errors = 0, imitations = 0;
};

// GET /state at `rate` over one keep-alive connection, latency from the scheduled time; "imitate"
// (on a thread of its own, so that the commands' time does not delay the next GET) whenever the robot
// is neither reproducing nor taking the last "imitate".
Legit legit_client(unsigned short port, const std::string& token, double rate, const std::atomic<bool>& go) {
  Legit out;
  std::mutex mu;
  std::condition_variable cv;
  bool imitate = false, done = false;
  std::thread commander([&] {
    std::unique_lock<std::mutex> lock(mu);
    for (;;) {
      cv.wait(lock, [&] { return imitate || done; });
      if (done) return;
      lock.unlock();
      const auto t = clk::now();
      const int status = request(port, boost::beast::http::verb::post, "/api/v1/commands", R"({"text":"imitate"})", token).status;
      const double ms = std::chrono::duration<double, std::milli>(clk::now() - t).count();
      lock.lock();
      imitate = false;
      if (status == 200) {
        ++out.imitations;
        out.imitate_ms.push_back(ms);
      }
    }
  });
  net::io_context ioc;
  tcp::socket sock(ioc);
  sock.connect(server_ep(port));
  boost::beast::flat_buffer buf;
  const auto t0 = clk::now();
  for (long k = 0; go; ++k) {
    const auto due = t0 + std::chrono::duration_cast<clk::duration>(std::chrono::duration<double>(k / rate));
    std::this_thread::sleep_until(due);
    namespace http = boost::beast::http;
    http::request<http::empty_body> req{http::verb::get, "/api/v1/state", 11};
    req.set(http::field::host, "127.0.0.1");
    req.set(http::field::authorization, "Bearer " + token);
    req.keep_alive(true);
    boost::beast::error_code ec;
    http::write(sock, req, ec);
    http::response<http::string_body> res;
    if (!ec) http::read(sock, buf, res, ec);
    if (ec || res.result_int() != 200) {
      std::lock_guard<std::mutex> lock(mu);
      ++out.errors;
      sock = tcp::socket(ioc);
      sock.connect(server_ep(port), ec);
      continue;
    }
    const double ms = std::chrono::duration<double, std::milli>(clk::now() - due).count();
    std::lock_guard<std::mutex> lock(mu);
    out.lat_ms.push_back(ms);
    if (!imitate && res.body().find("\"mode\":\"idle\"") != std::string::npos) {
      imitate = true;
      cv.notify_one();
    }
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    done = true;
  }
  cv.notify_one();
  commander.join();
  return out;
}

// The load generator: a child process forked before the server starts (no thread exists then), so the
// server's threads and memory are the parent's alone, as they would be in a lab. It talks to the
// parent over two pipes, one line each way per step:
//   parent -> child "PORT TOKEN"; child -> parent "warm" after one round of every kind of client;
//   parent -> child "go"; child -> parent "end" when the load has run, then its counters as one JSON line.
struct Load {
  long connections = 100000;
  int slow = 1000, streams = 200, dictations = 10;
  double min_seconds = 30;
};

std::string read_line(int fd) {
  std::string line;
  char ch;
  while (::read(fd, &ch, 1) == 1) {
    if (ch == '\n') return line;
    line += ch;
  }
  throw Error("the other process of lfd-bench-soak is gone");
}

void write_line(int fd, const std::string& line) {
  const std::string l = line + "\n";
  for (size_t off = 0; off < l.size();) {
    const ssize_t n = ::write(fd, l.data() + off, l.size() - off);
    if (n <= 0) throw Error("the other process of lfd-bench-soak is gone");
    off += static_cast<size_t>(n);
  }
}

int run_clients(int in, int out, const Load& load) {
  std::istringstream hello(read_line(in));
  unsigned short port = 0;
  std::string token;
  hello >> port >> token;
  const tcp::endpoint ep = server_ep(port);
  // Speech the grammar does not hold (it is answered "Sorry", nothing moves): 16 kHz with a noise floor.
  Audio speech = resample(synthesize("bring me a cup of coffee and the newspaper please", "en-us", 160), kSpeechRate);
  speech.samples.insert(speech.samples.end(), 8000, 0);
  speech = add_noise(speech, 25, 3);
  Counters warm, c;
  // One warm-up round of every kind of client: what stays mapped after it (the recogniser's model
  // files, the first allocation of every pool) is the baseline.
  {
    std::atomic<bool> go{true};
    std::atomic<long> n{200};
    net::io_context ioc;
    net::co_spawn(ioc, flood_worker(ep, n, warm), net::detached);
    net::co_spawn(ioc, slow_client(ep, go, warm), net::detached);
    net::co_spawn(ioc, stream_client(ep, token, go, warm), net::detached);
    net::co_spawn(ioc, dictation_client(ep, token, speech.samples, go, warm), net::detached);
    std::thread t([&] { ioc.run(); });
    while (warm.dictations_done < 1) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    go = false;
    ioc.stop();
    t.join();
  }
  write_line(out, "warm");
  if (read_line(in) != "go") return 1;

  std::atomic<bool> go{true};
  std::atomic<long> remaining{load.connections};
  auto client_ioc = std::make_unique<net::io_context>();
  net::io_context& ioc = *client_ioc;
  for (int i = 0; i < 64; ++i) net::co_spawn(ioc, flood_worker(ep, remaining, c), net::detached);
  for (int i = 0; i < load.slow; ++i) net::co_spawn(ioc, slow_client(ep, go, c), net::detached);
  for (int i = 0; i < load.streams; ++i) net::co_spawn(ioc, stream_client(ep, token, go, c), net::detached);
  for (int i = 0; i < load.dictations; ++i) net::co_spawn(ioc, dictation_client(ep, token, speech.samples, go, c), net::detached);
  const auto t0 = clk::now();
  std::thread io([&] { ioc.run(); });
  Legit legit;
  std::thread legit_thread([&] { legit = legit_client(port, token, 20, go); });
  while (remaining > 0 || clk::now() - t0 < std::chrono::duration<double>(load.min_seconds))
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const double load_s = std::chrono::duration<double>(clk::now() - t0).count();
  const double flood_s = std::chrono::duration<double>(clk::time_point(std::chrono::microseconds(flood_done_us.load())) - t0).count();
  write_line(out, "end");
  go = false;
  legit_thread.join();
  ioc.stop();
  io.join();
  client_ioc.reset();  // the clients' sockets close with their coroutines
  const json result = {
      {"load_seconds", load_s},
      {"flood", {{"connections", load.connections}, {"ok", c.flood_ok.load()}, {"refused_503", c.flood_503.load()}, {"errors", c.flood_errors.load()},
                 {"seconds", flood_s}, {"per_second", load.connections / flood_s}}},
      {"slow_clients", {{"concurrent", load.slow}, {"connections", c.slow_connections.load()}, {"dropped_by_server", c.slow_dropped.load()}}},
      {"streams", {{"clients", load.streams}, {"frames", c.stream_frames.load()},
                   {"frames_per_client_per_s", load.streams ? c.stream_frames / (load.streams * load_s) : 0}, {"dropped", c.stream_drops.load()}}},
      {"dictations", {{"clients", load.dictations}, {"utterances", c.dictations_done.load()}, {"replies", c.dictation_replies.load()},
                      {"errors", c.dictation_errors.load()}}},
      {"legit_state", {{"latency", percentiles(legit.lat_ms, "ms")}, {"errors", legit.errors}}},
      {"legit_imitate", {{"latency", percentiles(legit.imitate_ms, "ms")}, {"count", legit.imitations}}}};
  write_line(out, result.dump());
  return 0;
}

}  // namespace

// What the process's allocations hold (every arena): RSS beyond it after the load is the allocator's
// (fragmented or kept free memory), growth of it is the server's (data kept).
double heap_in_use_mb() {
  const struct mallinfo2 m = mallinfo2();
  return static_cast<double>(m.uordblks + m.hblkhd) / (1024.0 * 1024.0);
}

int main(int argc, char** argv) {
  keep_heap_resident();
  Load load;
  Options cli("lfd-bench-soak", "[options]: the server under load and abuse during a reproduction (JSON on stdout)");
  cli.integer("--connections", &load.connections, 1, 100000000, "connections opened and closed (default 100000)")
      .integer("--slow", &load.slow, 0, 100000, "concurrent slow clients (default 1000)")
      .integer("--streams", &load.streams, 0, 100000, "stream clients (default 200)")
      .integer("--dictations", &load.dictations, 0, 1000, "concurrent dictations (default 10)")
      .number("--seconds", &load.min_seconds, 0, 1e6, "at least this long under load (default 30)")
      .action("--quick", [&] {
        load.connections = 2000;
        load.slow = 50;
        load.streams = 20;
        load.dictations = 2;
        load.min_seconds = 5;
      }, "a smoke run");
  if (const auto code = cli.run(argc, argv)) return *code;
  // Both processes hold a descriptor per connection.
  rlimit fds{};
  if (getrlimit(RLIMIT_NOFILE, &fds) == 0 && fds.rlim_cur < fds.rlim_max) {
    fds.rlim_cur = std::min<rlim_t>(fds.rlim_max, 65536);
    setrlimit(RLIMIT_NOFILE, &fds);
  }
  int to_child[2], to_parent[2];
  if (::pipe(to_child) != 0 || ::pipe(to_parent) != 0) {
    std::perror("lfd-bench-soak: pipe");
    return 1;
  }
  const pid_t child = ::fork();
  if (child < 0) {
    std::perror("lfd-bench-soak: fork");
    return 1;
  }
  if (child == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the server's process
    ::close(to_child[1]);
    ::close(to_parent[0]);
    try {
      std::_Exit(run_clients(to_child[0], to_parent[1], load));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "lfd-bench-soak (clients): %s\n", e.what());
      std::_Exit(1);
    }
  }
  ::close(to_child[0]);
  ::close(to_parent[1]);
  const int in = to_parent[0], out = to_child[1];
  auto kill_child = [&] {
    ::kill(child, SIGKILL);
    ::waitpid(child, nullptr, 0);
  };
  try {
    AppOptions o;
    o.data_dir = (fs::temp_directory_path() / ("lfd-bench-soak-" + std::to_string(::getpid()))).string();
    fs::remove_all(o.data_dir);
    std::fprintf(stderr, "teaching the skill ...\n");
    teach_skill_into(o);
    RunningServer s(o);  // real time, on the taught skill
    std::fprintf(stderr, "warm-up round ...\n");
    write_line(out, std::to_string(s.port) + " " + s.app->token());
    if (read_line(in) != "warm") throw Error("the load generator did not warm up");
    for (int i = 0; i < 400 && s.http->stats()["connections"].get<long>() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    // The server trims its heap every 2 s for 8 s after a burst of connections ends: measured after that.
    std::this_thread::sleep_for(std::chrono::seconds(9));
    const long threads0 = proc_status("Threads"), rss0 = proc_status("VmRSS");
    const double heap0 = heap_in_use_mb();
    std::fprintf(stderr, "baseline: %ld threads, %ld MB; load: %ld connections, %d slow, %d streams, %d dictations ...\n", threads0,
                 rss0 / 1024, load.connections, load.slow, load.streams, load.dictations);
    (void)s.app->loop_stats(true);
    write_line(out, "go");
    long peak_threads = 0, peak_rss = 0, peak_connections = 0;
    for (;;) {  // the peaks, every 250 ms, until the load generator says the load has run
      pollfd p{in, POLLIN, 0};
      if (::poll(&p, 1, 250) > 0) break;
      peak_threads = std::max(peak_threads, proc_status("Threads"));
      peak_rss = std::max(peak_rss, proc_status("VmRSS"));
      peak_connections = std::max(peak_connections, s.http->stats()["connections"].get<long>());
    }
    if (read_line(in) != "end") throw Error("the load generator stopped early");
    const json loop = s.app->loop_stats();
    const json during = s.http->stats();
    json clients = json::parse(read_line(in));
    ::waitpid(child, nullptr, 0);
    // Every client is gone: the server's connections close and its memory comes back.
    for (int i = 0; i < 600 && s.http->stats()["connections"].get<long>() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::this_thread::sleep_for(std::chrono::seconds(9));
    const long threads1 = proc_status("Threads"), rss1 = proc_status("VmRSS");
    const double heap1 = heap_in_use_mb();
    const long connections_after = s.http->stats()["connections"].get<long>();
    const bool alive = request(s.port, boost::beast::http::verb::get, "/api/v1/health").status == 200;
    const double tick_p99 = loop["late"]["p99"].get<double>();
    const json& state_lat = clients["legit_state"]["latency"];
    json out_json = clients;
    out_json.update({
        {"benchmark", "lfd-bench-soak"},
        {"cores", std::thread::hardware_concurrency()},
        {"alive", alive},
        {"loop_realtime", s.app->realtime()},
        {"server", {{"during", during}, {"peak_connections", peak_connections}, {"connections_after", connections_after}}},
        {"tick", loop},
        {"threads", {{"before", threads0}, {"peak", peak_threads}, {"after", threads1}}},
        {"rss_mb", {{"before", rss0 / 1024.0}, {"peak", peak_rss / 1024.0}, {"after", rss1 / 1024.0}}},
        {"heap_in_use_mb", {{"before", heap0}, {"after", heap1}}},
        {"targets", {{"tick_p99_le_2ms", tick_p99 <= 2.0},
                     {"state_p99_le_20ms", state_lat.contains("p99") && state_lat["p99"].get<double>() <= 20.0},
                     {"threads_back_within_10pc", std::abs(threads1 - threads0) <= 0.1 * threads0},
                     {"rss_back_within_10pc", std::abs(rss1 - rss0) <= 0.1 * rss0}}}});
    std::printf("%s\n", out_json.dump(2).c_str());
    fs::remove_all(o.data_dir);
    return alive ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfd-bench-soak: %s\n", e.what());
    kill_child();
    return 1;
  }
}
