// Headless server tests over real sockets on loopback.
#include <filesystem>
#include <fstream>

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
    ASSERT_EQ(s.say("pay attention").j()["reply"], "You have my attention.");
    const std::vector<std::array<int, 2>> cells = {{4, 1}, {2, 3}, {5, 3}};
    for (const auto& c : cells) {
      ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {c[0], c[1]}}}.dump()).status, 200);
      const Result d = s.post("/api/v1/sim/teacher/demonstrate", "{}");
      ASSERT_EQ(d.status, 200) << d.body;
      EXPECT_EQ(d.j()["accepted"], true) << d.body;
    }
    EXPECT_EQ(s.get("/api/v1/demonstrations").j().size(), 3u);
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
    EXPECT_EQ(s.get("/api/v1/skill/trajectories?task_space=right_hand.relative_position.blue_block").j()["mean"].size(), 1000u);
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
  net::io_context ioc;
  net::ip::tcp::socket sock(ioc);
  sock.connect({net::ip::make_address("127.0.0.1"), s.port});
  websocket::stream<net::ip::tcp::socket&> ws(sock);
  ws.handshake("127.0.0.1", "/api/v1/stream?token=" + s.app->token());
  beast::flat_buffer buf;
  ws.read(buf);
  json first = json::parse(beast::buffers_to_string(buf.data()));
  ASSERT_EQ(first["type"], "state");
  const auto t0 = std::chrono::steady_clock::now();
  int states = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1)) {
    buf.clear();
    ws.read(buf);
    if (json::parse(beast::buffers_to_string(buf.data()))["type"] == "state") ++states;
  }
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
