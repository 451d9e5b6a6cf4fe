// Headless server tests over real sockets on loopback.
#include <filesystem>
#include <fstream>
#include <atomic>
#include <optional>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lfd/server/http.hpp"

using namespace lfd;
using namespace lfd::server;
using nlohmann::json;
namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
namespace fs = std::filesystem;

namespace {

struct Result {
  int status;
  std::string body;
  json j() const { return json::parse(body); }
};

Result request(unsigned short port, http::verb verb, const std::string& target, const std::string& body = "",
               const std::string& token = "") {
  net::io_context ioc;
  net::ip::tcp::socket sock(ioc);
  sock.connect({net::ip::make_address("127.0.0.1"), port});
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!token.empty()) req.set(http::field::authorization, "Bearer " + token);
  if (!body.empty()) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  req.prepare_payload();
  beast::error_code ec;
  http::write(sock, req, ec);  // the server may answer (413) and close before the whole body is sent
  beast::flat_buffer buf;
  http::response<http::string_body> res;
  http::read(sock, buf, res, ec);
  return {static_cast<int>(res.result_int()), res.body()};
}

struct Server {
  std::unique_ptr<App> app;
  std::unique_ptr<HttpServer> http;
  unsigned short port = 0;
  explicit Server(const AppOptions& opt) {
    app = std::make_unique<App>(opt);
    http = std::make_unique<HttpServer>(*app, "127.0.0.1", 0);
    app->start();
    http->start();
    port = http->port();
  }
  ~Server() {
    http->stop();
    app->stop();
  }
  Result get(const std::string& t) { return request(port, http::verb::get, t); }
  Result post(const std::string& t, const std::string& body) { return request(port, http::verb::post, t, body, app->token()); }
  Result put(const std::string& t, const std::string& body) { return request(port, http::verb::put, t, body, app->token()); }
  Result say(const std::string& text) { return post("/api/v1/commands", json{{"text", text}}.dump()); }
};

// A WebSocket client of /api/v1/stream that reads JSON messages.
struct WsClient {
  net::io_context ioc;
  net::ip::tcp::socket sock{ioc};
  beast::websocket::stream<net::ip::tcp::socket&> ws{sock};
  beast::flat_buffer buf;
  WsClient(unsigned short port, const std::string& token, int rcvbuf = 0) {
    if (rcvbuf > 0) {  // a small receive buffer: a client that does not read fills it at once
      sock.open(net::ip::tcp::v4());
      sock.set_option(net::socket_base::receive_buffer_size(rcvbuf));
    }
    sock.connect({net::ip::make_address("127.0.0.1"), port});
    ws.handshake("127.0.0.1", "/api/v1/stream?token=" + token);
  }
  json read() {
    buf.clear();
    ws.read(buf);
    return json::parse(beast::buffers_to_string(buf.data()));
  }
  // Read until a message satisfies pred (false after max messages).
  template <class P>
  std::optional<json> until(P pred, int max = 5000) {
    for (int i = 0; i < max; ++i) {
      json m = read();
      if (pred(m)) return m;
    }
    return std::nullopt;
  }
};

// A dashboard: reads the stream in its own thread and keeps every message but the state frames.
struct Watcher {
  WsClient client;
  std::atomic<bool> watching{true};
  std::vector<json> seen;
  int drawn_points_before_result = 0;
  bool result_seen = false;
  std::thread reader;
  Watcher(unsigned short port, const std::string& token) : client(port, token) {
    reader = std::thread([this] {
      try {
        while (watching) {
          json m = client.read();
          if (m["type"] == "state") continue;
          if (m["type"] == "drawing" && !result_seen)
            for (const auto& st : m["strokes"]) drawn_points_before_result += static_cast<int>(st["points"].size());
          if (m["type"] == "event" && m["event"]["type"] == "reproduction") result_seen = true;
          seen.push_back(std::move(m));
        }
      } catch (const std::exception&) {
      }
    });
  }
  void stop() {
    watching = false;
    if (reader.joinable()) reader.join();  // a state frame arrives within 20 ms
  }
  ~Watcher() { stop(); }
};

AppOptions options(const std::string& name) {
  AppOptions o;
  o.data_dir = (fs::path(::testing::TempDir()) / ("lfd-server-" + name + "-" + std::to_string(::getpid()))).string();
  fs::remove_all(o.data_dir);
  o.sim_speed = 0;  // as fast as the machine allows
  return o;
}

}  // namespace

TEST(Server, RoutesAndBadInputAndItKeepsServing) {
  AppOptions opt = options("routes");
  const fs::path web = fs::path(opt.data_dir + "-web");
  fs::create_directories(web);
  std::ofstream(web / "index.html") << "<html>dashboard</html>";
  std::ofstream(fs::path(opt.data_dir + "-secret.txt")) << "secret";
  opt.web_root = web.string();
  Server s(opt);
  EXPECT_EQ(s.get("/api/v1/health").j()["ok"], true);
  EXPECT_EQ(s.get("/api/v1/state").j()["mode"], "idle");
  // The token: the file in the data dir, mode 0600; mutating routes need it.
  EXPECT_EQ((fs::status(fs::path(opt.data_dir) / "token").permissions() & fs::perms::all), fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/v1/commands", R"({"text":"pay attention"})").status, 401);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/v1/commands", R"({"text":"pay attention"})", "wrong").status, 401);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/v1/commands?token=" + s.app->token(), R"({"text":"pay attention"})").status, 200);
  // Unknown text: 422 with suggestions.
  const Result u = s.say("start the demonstration");
  EXPECT_EQ(u.status, 422);
  EXPECT_EQ(u.j()["suggestions"][0], "start demonstration");
  // Malformed JSON, wrong types, oversized bodies, unknown routes.
  EXPECT_EQ(s.post("/api/v1/commands", "{\"text\": ").status, 400);
  EXPECT_EQ(s.post("/api/v1/commands", R"({"text": 42})").status, 400);
  EXPECT_EQ(s.post("/api/v1/commands", R"([1,2])").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": [9, 9]})").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"red_block": [1, 1]})").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": "2,5"})").status, 400);
  EXPECT_EQ(s.post("/api/v1/commands", std::string(2 << 20, 'x')).status, 413);
  EXPECT_EQ(s.get("/api/v1/nothing").status, 404);
  EXPECT_EQ(s.get("/api/v1/skill/trajectories?task_space=right_foot.position").status, 404);
  EXPECT_EQ(s.get("/api/v1/reproductions/last").status, 404);
  // Static files, and no way out of the web root.
  EXPECT_EQ(s.get("/").body, "<html>dashboard</html>");
  EXPECT_EQ(s.get("/../" + fs::path(opt.data_dir + "-secret.txt").filename().string()).status, 404);
  EXPECT_EQ(s.get("/%2e%2e/secret").status, 404);
  EXPECT_EQ(s.get("/missing.js").status, 404);
  // Still serving.
  EXPECT_EQ(s.get("/api/v1/health").status, 200);
  EXPECT_EQ(s.say("that's all").j()["mode"], "idle");
}

TEST(Server, AWholeTeachingSessionOverRestAndARestart) {
  const AppOptions opt = options("session");
  {
    Server s(opt);
    // A dashboard watching the stream all along.
    Watcher watcher(s.port, s.app->token());
    ASSERT_EQ(s.say("pay attention").j()["reply"], "You have my attention.");
    const std::vector<std::array<int, 2>> cells = {{4, 1}, {2, 3}, {5, 3}};
    for (const auto& c : cells) {
      ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {c[0], c[1]}}}.dump()).status, 200);
      const Result d = s.post("/api/v1/sim/teacher/demonstrate", "{}");
      ASSERT_EQ(d.status, 200) << d.body;
      EXPECT_EQ(d.j()["accepted"], true) << d.body;
    }
    EXPECT_EQ(s.get("/api/v1/demonstrations").j().size(), 3u);
    // The task-space table's control for the right hand's position says the sentence a teacher says.
    const json table = s.get("/api/v1/skill/precision").j();
    const json control = table["task_spaces"]["right_hand.position"]["instructions"]["unimportant"];
    EXPECT_EQ(control["sentence"], "the right hand's position is unimportant");
    EXPECT_EQ(control["task_spaces"], json::array({"right_hand.position"}));
    EXPECT_EQ(s.say(control["sentence"]).j()["accepted"], true);
    for (const char* t : {"the position of the right hand is unimportant", "the green block is unimportant",
                          "the blue block is very important"})
      ASSERT_EQ(s.say(t).j()["accepted"], true) << t;
    ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {2, 2}}}.dump()).status, 200);  // not a training cell
    const Result im = s.say("imitate");
    ASSERT_EQ(im.j()["mode"], "reproducing") << im.body;
    for (int i = 0; i < 600 && s.get("/api/v1/state").j()["mode"] == "reproducing"; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const Result last = s.get("/api/v1/reproductions/last");
    ASSERT_EQ(last.status, 200) << last.body;
    ASSERT_EQ(last.j()["drawn"], true) << last.body;
    EXPECT_LE(last.j()["d_min_cm"].get<double>(), 1.5) << last.body;
    const json prec = s.get("/api/v1/skill/precision").j();
    EXPECT_EQ(prec["task_spaces"]["right_hand.position"]["importance"], "unimportant");
    // Trajectories: mean and band, the three aligned demonstrations and the last reproduction.
    const json tr = s.get("/api/v1/skill/trajectories?task_space=right_hand.relative_position.blue_block").j();
    EXPECT_EQ(tr["mean"].size(), 1000u);
    EXPECT_EQ(tr["mean"][0].size(), 3u);
    ASSERT_EQ(tr["demonstrations"].size(), 3u);
    EXPECT_EQ(tr["demonstrations"][2].size(), 1000u);
    ASSERT_TRUE(tr["reproduction"].is_object()) << tr["reproduction"].dump();
    const json& rt = tr["reproduction"]["times"];
    EXPECT_GT(rt.size(), 100u);
    EXPECT_NEAR(rt.back().get<double>(), tr["times"].back().get<double>(), 0.6);  // the skill's duration + tail
    // When the mean is lowest (the pencil on the paper), the reproduction is where the mean is, relative
    // to the blue block (the task space said to be very important), within 2 cm.
    size_t low = 0;
    for (size_t k = 0; k < tr["mean"].size(); ++k)
      if (tr["mean"][k][2].get<double>() < tr["mean"][low][2].get<double>()) low = k;
    const double t_low = tr["times"][low].get<double>();
    size_t near = 0;
    for (size_t k = 0; k < rt.size(); ++k)
      if (std::abs(rt[k].get<double>() - t_low) < std::abs(rt[near].get<double>() - t_low)) near = k;
    for (int d = 0; d < 3; ++d)
      EXPECT_NEAR(tr["reproduction"]["values"][near][d].get<double>(), tr["mean"][low][d].get<double>(), 0.02) << d << " at t " << t_low;
    const json small = s.get("/api/v1/skill/trajectories?task_space=right_hand.position&points=50").j();
    EXPECT_EQ(small["times"].size(), 50u);
    EXPECT_EQ(small["demonstrations"][0].size(), 50u);
    EXPECT_EQ(s.get("/api/v1/skill/trajectories?task_space=right_hand.position&points=x").status, 400);
    // The watcher got the precision and trajectories on every skill change and drawn points while the
    // pencil drew (before the result event).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    watcher.stop();
    int precisions = 0, trajectories = 0;
    json last_prec, last_traj;
    for (const auto& m : watcher.seen) {
      if (m["type"] == "precision") {
        ++precisions;
        last_prec = m["precision"];
      }
      if (m["type"] == "trajectories") {
        ++trajectories;
        last_traj = m["task_spaces"];
      }
    }
    EXPECT_GE(precisions, 4);  // start, after each demonstration (3), after each selection
    EXPECT_EQ(last_prec["task_spaces"]["right_hand.relative_position.blue_block"]["importance"], "very_important");
    EXPECT_EQ(last_traj["right_hand.position"]["times"].size(), 100u);
    EXPECT_EQ(last_traj["right_hand.position"]["demonstrations"].size(), 3u);
    EXPECT_TRUE(last_traj["right_hand.position"]["reproduction"].is_object());
    EXPECT_GT(watcher.drawn_points_before_result, 0);
    EXPECT_TRUE(watcher.result_seen);
  }
  // Restart on the same data dir: the skill and the demonstrations are back.
  Server again(opt);
  EXPECT_EQ(again.get("/api/v1/demonstrations").j().size(), 3u);
  const json st = again.get("/api/v1/state").j();
  EXPECT_EQ(st["skill_learned"], true);
  EXPECT_EQ(again.get("/api/v1/skill/precision").j()["task_spaces"]["right_hand.relative_position.blue_block"]["importance"], "very_important");
}

TEST(Server, WebSocketStreamsStateAt50HzAndTakesCommands) {
  Server s(options("stream"));
  namespace websocket = beast::websocket;
  WsClient c(s.port, s.app->token());
  auto& ws = c.ws;
  auto& buf = c.buf;
  net::io_context ioc;
  // A new client gets the current views at once: the precision (nothing learned yet) and the drawing.
  const json first = c.read();
  ASSERT_EQ(first["type"], "drawing") << first.dump();
  EXPECT_EQ(first["reset"], true);
  const auto prec = c.until([](const json& m) { return m["type"] == "precision"; }, 20);
  ASSERT_TRUE(prec);
  EXPECT_EQ((*prec)["precision"]["learned"], false);
  const json st = *c.until([](const json& m) { return m["type"] == "state"; });
  EXPECT_EQ(st["state"]["mode"], "idle");
  const auto stamp = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  EXPECT_NEAR(st["stamp_us"].get<double>(), static_cast<double>(stamp), 1e6);
  const auto t0 = std::chrono::steady_clock::now();
  int states = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1))
    if (c.read()["type"] == "state") ++states;
  EXPECT_GE(states, 45);
  EXPECT_LE(states, 55);
  ws.write(net::buffer(json{{"type", "command"}, {"text", "pay attention"}}.dump()));
  bool replied = false, event = false;
  for (int i = 0; i < 200 && !(replied && event); ++i) {
    buf.clear();
    ws.read(buf);
    const json m = json::parse(beast::buffers_to_string(buf.data()));
    if (m["type"] == "reply") {
      EXPECT_EQ(m["result"]["reply"], "You have my attention.");
      replied = true;
    }
    // Every client hears about the command as an event, whoever sent it.
    if (m["type"] == "event" && m["event"]["type"] == "command") {
      EXPECT_EQ(m["event"]["text"], "pay attention");
      event = true;
    }
  }
  EXPECT_TRUE(replied);
  EXPECT_TRUE(event);
  const json events = s.get("/api/v1/events?since=0").j();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back()["type"], "command");
  EXPECT_EQ(s.get("/api/v1/events?since=x").status, 400);
  ws.close(websocket::close_code::normal);
  // Without the token there is no stream.
  net::ip::tcp::socket sock2(ioc);
  sock2.connect({net::ip::make_address("127.0.0.1"), s.port});
  websocket::stream<net::ip::tcp::socket&> ws2(sock2);
  beast::error_code ec;
  ws2.handshake("127.0.0.1", "/api/v1/stream", ec);
  EXPECT_TRUE(ec);
  EXPECT_EQ(s.get("/api/v1/health").status, 200);
}
