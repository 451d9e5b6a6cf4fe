// The server against clients it did not make: floods of connections, bytes that are not UTF-8, malformed
// HTTP, slow and silent clients, half-sent frames, huge messages, foreign Hosts and Origins, a data
// directory that cannot be written or holds bad files. Each test is one defect that was seen (issue 12),
// over real loopback sockets.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lfd/error.hpp"
#include "lfd/server/guard.hpp"
#include "lfd/server/http.hpp"
#include "lfd/server/speech.hpp"
#include "sanitized.hpp"
#include "scratch.hpp"
#include "server/client.hpp"
#include "server/running.hpp"

using namespace lfd;
using namespace lfd::server;
using namespace lfd::test;
using nlohmann::json;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
namespace fs = std::filesystem;
using tcp = net::ip::tcp;

namespace {

using Server = RunningServer;

AppOptions options(const std::string& name) {
  AppOptions o;
  o.data_dir = lfd::test::scratch_path("attack-" + name).string();
  o.sim_speed = 0;
  return o;
}

// Raw bytes in, the whole answer out (until the server closes or `max` bytes).
std::string raw(unsigned short port, const std::string& bytes, size_t max = 1 << 20) {
  net::io_context ioc;
  tcp::socket s(ioc);
  s.connect({net::ip::make_address("127.0.0.1"), port});
  beast::error_code ec;
  net::write(s, net::buffer(bytes), ec);
  std::string out;
  char buf[4096];
  while (out.size() < max) {
    const size_t n = s.read_some(net::buffer(buf), ec);
    out.append(buf, n);
    if (ec) break;
  }
  return out;
}

int status_of(const std::string& response) {
  if (response.rfind("HTTP/1.1 ", 0) != 0) return 0;
  return std::stoi(response.substr(9, 3));
}

// Wait (bounded) for a condition that the server reaches on its own (a close, a counter).
template <class P>
bool eventually(P pred, int tries = 400) {
  for (int i = 0; i < tries; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  return pred();
}

}  // namespace

// Each connection's thread was kept until shutdown: ~32,000 connections killed the process.
TEST(Attack, ThousandsOfConnectionsKeepNoThreadsAndNoMemory) {
  Server s(options("connections"));
  ASSERT_TRUE(s.alive());
  const long threads0 = proc_status("Threads");
  for (int i = 0; i < 5000; ++i) {
    const std::string r = raw(s.port, "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    ASSERT_EQ(status_of(r), 200) << "connection " << i << ": " << r;
  }
  EXPECT_TRUE(eventually([&] { return s.http->stats()["connections"] == 0; }));
  EXPECT_EQ(proc_status("Threads"), threads0) << "no thread per connection";
  EXPECT_EQ(s.http->stats()["accepted"].get<long>(), 5000 + 1);
  EXPECT_TRUE(s.alive());
}

TEST(Attack, ConnectionsBeyondTheCapGet503AndTheServerGoesOn) {
  ServerLimits lim;
  lim.max_connections = 20;
  Server s(options("cap"), lim);
  net::io_context ioc;
  std::vector<std::unique_ptr<tcp::socket>> held;
  for (int i = 0; i < 20; ++i) {
    held.push_back(std::make_unique<tcp::socket>(ioc));
    held.back()->connect({net::ip::make_address("127.0.0.1"), s.port});
  }
  ASSERT_TRUE(eventually([&] { return s.http->stats()["connections"] == 20; }));
  const std::string r = raw(s.port, "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  EXPECT_EQ(status_of(r), 503) << r;
  EXPECT_NE(r.find("too many connections"), std::string::npos);
  held.clear();
  EXPECT_TRUE(eventually([&] { return s.http->stats()["connections"] == 0; }));
  EXPECT_TRUE(s.alive());
}

// One byte of invalid UTF-8 made the error reply's json::dump() throw inside the catch block.
TEST(Attack, InvalidUtf8AnywhereIsA4xxNeverACrash) {
  Server s(options("utf8"));
  const std::string bad = "\xff\xfe stop \xc3";
  const Result cmd = s.post("/api/v1/commands", "{\"text\": \"" + bad + "\"}");
  EXPECT_EQ(cmd.status, 400) << cmd.body;
  EXPECT_NO_THROW((void)cmd.j());
  const Result key = s.put("/api/v1/sim/scene", "{\"" + bad + "\": [1, 1]}");
  EXPECT_EQ(key.status, 400) << key.body;
  // A WAV whose chunk id is not text.
  std::string wav = "RIFF\x24\x00\x00\x00WAVE\xff\xfe\xfd\xfc\x10\x00\x00\x00";
  wav += std::string(16, '\0');
  const Result w = s.post("/api/v1/speech/recognize", wav);
  EXPECT_EQ(w.status, 400) << w.body;
  EXPECT_NO_THROW((void)w.j());
  // Over the stream: a command frame with bad bytes (Beast refuses invalid UTF-8 in text frames and
  // closes; a binary frame holding JSON is parsed and answered).
  WsClient c(s.port, s.app->token());
  c.ws.binary(false);
  beast::error_code ec;
  c.ws.write(net::buffer("{\"type\": \"command\", \"text\": \"" + bad + "\"}"), ec);
  EXPECT_TRUE(s.alive());
  // Suggestions for a text that is not UTF-8 are still written.
  const Result unknown = s.post("/api/v1/commands", "{\"text\": \"pay attentio\xe9n\"}");
  EXPECT_TRUE(unknown.status == 400 || unknown.status == 422) << unknown.body;
  EXPECT_TRUE(s.alive());
  EXPECT_EQ(s.say("pay attention").status, 200);
}

TEST(Attack, ClientErrorsAre4xxNot500) {
  Server s(options("client-errors"));
  EXPECT_EQ(s.get("/api/v1/events?since=%zz").status, 400);
  EXPECT_EQ(s.get("/api/v1/events?since=%4").status, 400);
  EXPECT_EQ(s.get("/api/v1/events?since=12abc").status, 400);
  EXPECT_EQ(s.get("/api/v1/skill/trajectories?task_space=%G0").status, 400);
  EXPECT_EQ(s.post("/api/v1/commands", R"({"text": 1e400})").status, 400);
  EXPECT_EQ(s.post("/api/v1/experiments", R"({"demos": 1e400})").status, 400);
  // No truncation: 4294967298 is not 2.
  const json before = s.get("/api/v1/sim/scene").j();
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": [4294967298, 2]})").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": [2.5, 2]})").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": [-1, 2]})").status, 400);
  // All or nothing: a valid move and a bad one move nothing.
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": [3, 3], "red_block": [1, 1]})").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": [3, 3], "green_block": [9, 1]})").status, 400);
  EXPECT_EQ(s.get("/api/v1/sim/scene").j(), before);
  // Two blocks on one cell is refused; a swap is one consistent move.
  const auto blue = before["blue_block"], green = before["green_block"];
  EXPECT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", green}}.dump()).status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", green}, {"green_block", blue}}.dump()).status, 200);
  EXPECT_EQ(s.get("/api/v1/sim/scene").j()["blue_block"], green);
  // Malformed HTTP gets a status, not silence.
  EXPECT_EQ(status_of(raw(s.port, "GARBAGE\r\n\r\n")), 400);
  const int v99 = status_of(raw(s.port, "GET / HTTP/9.9\r\nHost: 127.0.0.1\r\n\r\n"));
  EXPECT_TRUE(v99 == 400 || v99 == 505) << v99;
  EXPECT_EQ(status_of(raw(s.port, "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: x\r\n\r\n")), 400);
  EXPECT_EQ(status_of(raw(s.port, "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX: " + std::string(64 << 10, 'a') + "\r\n\r\n")), 431);
  // HEAD: the headers GET would send, no body.
  const std::string get = raw(s.port, "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  const std::string head = raw(s.port, "HEAD /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(status_of(head), 200) << head;
  const std::string body = get.substr(get.find("\r\n\r\n") + 4);
  EXPECT_NE(head.find("Content-Length: " + std::to_string(body.size())), std::string::npos) << head;
  EXPECT_EQ(head.substr(head.find("\r\n\r\n") + 4), "") << "no body after HEAD";
  EXPECT_TRUE(s.alive());
}

// A client that sends its whole body before reading (Python's urllib) got a reset instead of the 413.
// Every body up to 1 MiB was read before the token was checked: 3000 connections without it, each
// sending a header and 1 MiB, held 1.3 GB of the server's memory until their read timeout (4096, the
// connection cap, would hold 4 GB). Now a request with a body that will be refused (no token, a Host not
// served, a method outside /api/v1) is answered at its header and its body dropped as it comes: the
// answer arrives before any byte of the body is sent.
TEST(Attack, ABodyIsNotReadForARequestThatWillBeRefused) {
  Server s(options("body-refused"));
  const std::string token = s.app->token();
  auto head = [](const std::string& request_line, const std::string& fields) { return request_line + " HTTP/1.1\r\n" + fields + "\r\n"; };
  const std::string json_body = "Content-Type: application/json\r\nContent-Length: 1000000\r\n";
  const std::string no_token = raw(s.port, head("POST /api/v1/commands", "Host: 127.0.0.1\r\n" + json_body));
  EXPECT_EQ(status_of(no_token), 401) << no_token;
  EXPECT_NE(no_token.find("missing access token"), std::string::npos) << no_token;
  const std::string wrong = raw(s.port, head("PUT /api/v1/skills/big", "Host: 127.0.0.1\r\nAuthorization: Bearer 0123\r\n" + json_body));
  EXPECT_EQ(status_of(wrong), 401) << wrong;
  const std::string chunked = raw(s.port, head("POST /api/v1/commands", "Host: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n") + "100000\r\n");
  EXPECT_EQ(status_of(chunked), 401) << chunked;
  const std::string host = raw(s.port, head("POST /api/v1/commands?token=" + token, "Host: evil.example\r\n" + json_body));
  EXPECT_EQ(status_of(host), 403) << host;
  const std::string outside = raw(s.port, head("POST /index.html", "Host: 127.0.0.1\r\n" + json_body));
  EXPECT_EQ(status_of(outside), 405) << outside;
  const std::string bad_query = raw(s.port, head("POST /api/v1/commands?token=%zz", "Host: 127.0.0.1\r\n" + json_body));
  EXPECT_EQ(status_of(bad_query), 400) << bad_query;
  // Many at once: each answered at its header.
  std::vector<std::thread> clients;
  std::atomic<int> refused{0};
  for (int i = 0; i < 8; ++i)
    clients.emplace_back([&] {
      for (int k = 0; k < 40; ++k)
        if (status_of(raw(s.port, head("POST /api/v1/commands", "Host: 127.0.0.1\r\n" + json_body))) == 401) ++refused;
    });
  for (auto& c : clients) c.join();
  EXPECT_EQ(refused.load(), 320);
  // With the token the body is read and served as before; without a body, the refusal is the route's.
  EXPECT_EQ(s.say("pay attention").status, 200);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/v1/commands", json{{"text", "pay attention"}}.dump()).status, 401);
  EXPECT_EQ(status_of(raw(s.port, "GET /api/v1/state HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")), 401);
}

TEST(Attack, AClientThatSendsAWholeLargeBodyFirstReadsThe413) {
  Server s(options("413"));
  const std::string body(8 << 20, 'x');
  const std::string req = "POST /api/v1/commands HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer " + s.app->token() +
                          "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  const std::string r = raw(s.port, req);
  EXPECT_EQ(status_of(r), 413) << r.substr(0, 200);
  EXPECT_NE(r.find("at most"), std::string::npos);
  EXPECT_TRUE(s.alive());
}

// The containment check compared string prefixes: /x/lfd-data starts with /x/lfd.
TEST(Attack, NoFileOutsideTheWebRoot) {
  const fs::path base = lfd::test::scratch_path("contain");
  fs::create_directories(base / "lfd");
  std::ofstream(base / "lfd" / "index.html") << "<html>dashboard</html>";
  AppOptions o = options("contain");
  o.data_dir = (base / "lfd-data").string();
  o.web_root = (base / "lfd").string();
  Server s(o);
  EXPECT_EQ(s.get("/").status, 200);
  const std::string token_path = fs::weakly_canonical(base / "lfd-data" / "token").string();
  EXPECT_EQ(s.get("/" + token_path).status, 404);
  EXPECT_EQ(status_of(raw(s.port, "GET /" + token_path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")), 404);
  EXPECT_EQ(s.get("/../lfd-data/token").status, 404);
  EXPECT_EQ(s.get("/%2e%2e/lfd-data/token").status, 404);
  EXPECT_FALSE(contained(base / "lfd", base / "lfd-data" / "token"));
  EXPECT_TRUE(contained(base / "lfd", base / "lfd" / "index.html"));
  EXPECT_TRUE(contained(base / "lfd/", base / "lfd" / "a" / "b"));
  EXPECT_FALSE(contained(base / "lfd", base / "lfd" / ".." / "lfd-data"));
}

// The GET routes answered anyone with any Host and Origin: a page the operator visits could read them
// by DNS rebinding, and open the stream.
TEST(Attack, TokenHostAndOriginAreChecked) {
  AppOptions o = options("host");
  o.allow_hosts = {"lab-pc.example.org"};
  Server s(o);
  const std::string tok = s.app->token();
  auto get_with = [&](const std::string& host, const std::string& auth) {
    return status_of(raw(s.port, "GET /api/v1/state HTTP/1.1\r\nHost: " + host + "\r\n" + auth + "Connection: close\r\n\r\n"));
  };
  const std::string bearer = "Authorization: Bearer " + tok + "\r\n";
  EXPECT_EQ(get_with("127.0.0.1:" + std::to_string(s.port), ""), 401);
  EXPECT_EQ(get_with("127.0.0.1:" + std::to_string(s.port), "Authorization: Bearer " + tok.substr(1) + "0\r\n"), 401);
  EXPECT_EQ(get_with("127.0.0.1:" + std::to_string(s.port), bearer), 200);
  EXPECT_EQ(get_with("localhost:" + std::to_string(s.port), bearer), 200);
  EXPECT_EQ(get_with("[::1]:" + std::to_string(s.port), bearer), 200);
  EXPECT_EQ(get_with("LAB-PC.example.org:" + std::to_string(s.port), bearer), 200);
  EXPECT_EQ(get_with("attacker.example:" + std::to_string(s.port), bearer), 403);
  EXPECT_EQ(get_with("attacker.example", ""), 403);
  // The dashboard's files need the right Host too (a rebinding page gets nothing).
  EXPECT_EQ(status_of(raw(s.port, "GET / HTTP/1.1\r\nHost: attacker.example\r\n\r\n")), 403);
  // /health is public (a liveness probe).
  EXPECT_EQ(request(s.port, http::verb::get, "/api/v1/health").status, 200);
  // WebSocket: Origin checked, token needed.
  auto handshake = [&](const std::string& origin, const std::string& target) {
    net::io_context ioc;
    tcp::socket sock(ioc);
    sock.connect({net::ip::make_address("127.0.0.1"), s.port});
    websocket::stream<tcp::socket&> ws(sock);
    ws.set_option(websocket::stream_base::decorator([&](websocket::request_type& r) {
      if (!origin.empty()) r.set(http::field::origin, origin);
    }));
    beast::error_code ec;
    ws.handshake("127.0.0.1:" + std::to_string(s.port), target, ec);
    return !ec;
  };
  EXPECT_TRUE(handshake("", "/api/v1/stream?token=" + tok));
  EXPECT_TRUE(handshake("http://127.0.0.1:" + std::to_string(s.port), "/api/v1/stream?token=" + tok));
  EXPECT_TRUE(handshake("http://localhost:" + std::to_string(s.port), "/api/v1/stream?token=" + tok));
  EXPECT_FALSE(handshake("http://attacker.example", "/api/v1/stream?token=" + tok));
  EXPECT_FALSE(handshake("null", "/api/v1/stream?token=" + tok));
  EXPECT_FALSE(handshake("", "/api/v1/stream"));
  EXPECT_FALSE(handshake("", "/api/v1/stream?token=" + tok + "x"));
  EXPECT_FALSE(handshake("", "/api/v1/other?token=" + tok));
  // Constant-time comparison, and the header parsing behind the rules.
  EXPECT_TRUE(token_equal("abc", "abc"));
  EXPECT_FALSE(token_equal("abc", "abd"));
  EXPECT_FALSE(token_equal("abc", "abcd"));
  EXPECT_EQ(host_name("[::1]:80"), "::1");
  EXPECT_EQ(host_name("Example.ORG:8080"), "example.org");
  EXPECT_EQ(host_name("a b"), "");
  EXPECT_TRUE(host_allowed("10.1.2.3:80", {}));
  EXPECT_FALSE(host_allowed("10.1.2.3.attacker.example", {}));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1/path", {}));
}

// A WebSocket ping froze the client's stream (the synchronous read kept blocking after answering it).
TEST(Attack, APingIsAnsweredAndTheStreamFlowsOn) {
  Server s(options("ping"));
  WsClient c(s.port, s.app->token());
  bool pong = false;
  c.ws.control_callback([&](websocket::frame_type kind, beast::string_view) {
    if (kind == websocket::frame_type::pong) pong = true;
  });
  ASSERT_TRUE(c.until([](const json& m) { return m["type"] == "state"; }));
  c.ws.ping({});
  int states = 0;
  for (int i = 0; i < 400 && states < 25; ++i)
    if (c.read()["type"] == "state") ++states;
  EXPECT_TRUE(pong);
  EXPECT_EQ(states, 25) << "state frames keep coming after a ping";
}

// A half-sent frame held a thread forever; a client that stops reading was never dropped.
TEST(Attack, HalfSentFramesAndClientsThatStopReadingAreDropped) {
  ServerLimits lim;
  lim.ws_idle_timeout = std::chrono::milliseconds(1000);
  lim.write_timeout = std::chrono::milliseconds(1000);
  AppOptions o = options("half");
  o.sim_speed = 1;
  Server s(o, lim);
  const long threads0 = proc_status("Threads");
  {
    WsClient half(s.port, s.app->token());
    // The first two bytes of a masked text frame of 100 bytes, then nothing.
    const unsigned char header[2] = {0x81, 0x80 | 100};
    net::write(half.sock, net::buffer(header, 2));
    ASSERT_TRUE(eventually([&] { return s.http->stats()["streams"] == 1; }));
    // The server closes it: reads end.
    beast::error_code ec;
    for (int i = 0; i < 2000 && !ec; ++i) {
      half.buf.clear();
      half.ws.read(half.buf, ec);
    }
    EXPECT_TRUE(ec) << "the half-sent frame's connection was closed";
    EXPECT_TRUE(eventually([&] { return s.http->stats()["streams"] == 0; }));
  }
  {
    WsClient sleeper(s.port, s.app->token(), 2048);  // never reads; its socket fills at once
    ASSERT_TRUE(eventually([&] { return s.http->stats()["streams"] == 1; }));
    EXPECT_TRUE(eventually([&] { return s.http->stats()["streams"] == 0; })) << "a client that takes nothing is dropped";
  }
  EXPECT_EQ(proc_status("Threads"), threads0);
  EXPECT_TRUE(s.alive());
}

// A 16 MiB command frame ran for over 120 s; a 1 MiB command text for long too.
TEST(Attack, HugeMessagesAndCommandsAreRefusedAtOnce) {
  Server s(options("huge"));
  {
    WsClient c(s.port, s.app->token());
    beast::error_code ec;
    c.ws.write(net::buffer(std::string(2 << 20, 'a')), ec);  // above read_message_max: the server closes
    for (int i = 0; i < 2000 && !ec; ++i) {
      c.buf.clear();
      c.ws.read(c.buf, ec);
    }
    EXPECT_TRUE(ec);
  }
  const Result r = s.post("/api/v1/commands", json{{"text", std::string(900 << 10, 'a')}}.dump());
  EXPECT_EQ(r.status, 422) << r.body.substr(0, 200);
  EXPECT_NE(r.body.find("at most"), std::string::npos);
  WsClient c(s.port, s.app->token());
  c.ws.write(net::buffer(json{{"type", "command"}, {"text", std::string(500 << 10, 'b')}}.dump()));
  const auto reply = c.until([](const json& m) { return m["type"] == "reply"; });
  ASSERT_TRUE(reply);
  EXPECT_EQ((*reply)["status"], 422);
  EXPECT_TRUE(s.alive());
}

// Copying, comparing and writing a JSON value recurse once per level: a request body of a million
// nested arrays overflowed the handler thread's stack and took the server down (2026-12-25). Every route
// that takes a body, every stream message and every file the server reads back refuses JSON nested
// deeper than kMaxJsonDepth with a 400 or by keeping the file aside.
TEST(Attack, DeeplyNestedJsonIsA400NeverACrash) {
  const AppOptions o = options("deep");
  const std::string nest = std::string(400000, '[') + std::string(400000, ']');
  const std::string deep_object = [] {
    std::string t;
    for (int i = 0; i < 150000; ++i) t += "{\"a\":";
    return t + "1" + std::string(150000, '}');
  }();
  fs::create_directories(fs::path(o.data_dir) / "demonstrations");
  fs::create_directories(fs::path(o.data_dir) / "skills");
  std::ofstream(fs::path(o.data_dir) / "demonstrations" / "demo-1.json") << deep_object;
  std::ofstream(fs::path(o.data_dir) / "skills" / "deep.json") << "{\"format\": " << nest << "}";
  Server s(o);
  EXPECT_TRUE(fs::exists(fs::path(o.data_dir) / "demonstrations" / "demo-1.json.rejected"));
  EXPECT_TRUE(s.get("/api/v1/demonstrations").j().empty());
  const json skills = s.get("/api/v1/skills").j()["skills"];
  ASSERT_EQ(skills.size(), 1u) << skills.dump();
  EXPECT_NE(skills[0].value("error", "").find("nested deeper"), std::string::npos) << skills.dump();
  // A stored skill that does not read is the server's own error (500, as for any damaged file), with why.
  const Result load = s.get("/api/v1/skills/deep");
  EXPECT_EQ(load.status, 500) << load.body;
  EXPECT_NE(load.body.find("nested deeper than 64"), std::string::npos) << load.body;
  // Every route that takes a body, from the server's own list; those that read JSON say why.
  const std::set<std::string> reads_json = {"POST /api/v1/commands",    "PUT /api/v1/sim/scene",         "PUT /api/v1/skills/{id}",
                                            "POST /api/v1/experiments", "PUT /api/v1/speakers/active", "PUT /api/v1/demonstrations/{id}"};
  int json_routes = 0;
  for (const json& r : s.get("/api/v1/routes").j()) {
    const std::string method = r["method"], path = r["path"];
    if (method != "POST" && method != "PUT") continue;
    std::string target = path;
    if (const auto at = target.find("{id}"); at != std::string::npos) target.replace(at, 4, path.find("demonstrations") != std::string::npos ? "demo-1" : "x1");
    for (const std::string& body : {nest, "{\"text\": " + nest + "}", deep_object}) {
      const Result res = request(s.port, method == "POST" ? http::verb::post : http::verb::put, target, body, s.app->token());
      EXPECT_GE(res.status, 200) << method << " " << target << ": " << res.body.substr(0, 200);
      EXPECT_LT(res.status, 500) << method << " " << target << ": " << res.body.substr(0, 200);
      if (reads_json.count(method + " " + path)) {
        EXPECT_EQ(res.status, 400) << method << " " << target;
        EXPECT_NE(res.body.find("nested deeper than 64"), std::string::npos) << method << " " << target << ": " << res.body.substr(0, 200);
      }
      ASSERT_TRUE(s.alive()) << method << " " << target;
    }
    json_routes += reads_json.count(method + " " + path) ? 1 : 0;
  }
  EXPECT_EQ(json_routes, static_cast<int>(reads_json.size()));
  // Over the stream: a command whose text is nested a million levels (under the message limit).
  WsClient c(s.port, s.app->token());
  c.ws.write(net::buffer("{\"type\": \"command\", \"text\": " + nest + "}"));
  const auto reply = c.until([](const json& m) { return m["type"] == "reply"; });
  ASSERT_TRUE(reply);
  EXPECT_EQ((*reply)["status"], 400);
  EXPECT_NE((*reply)["result"].value("error", "").find("nested deeper"), std::string::npos) << reply->dump();
  c.ws.write(net::buffer(std::string(900000, '[')));
  const auto reply2 = c.until([](const json& m) { return m["type"] == "reply"; });
  ASSERT_TRUE(reply2);
  EXPECT_EQ((*reply2)["status"], 400);
  EXPECT_TRUE(s.alive());
  EXPECT_EQ(s.say("pay attention").status, 200);
}

// A REST "stop" (the dashboard's Stop button and Escape send one) waited for a handler thread: four POST
// /speech/recognize of 29 s of real speech held all four for 40 s, and a "stop" sent while the robot
// reproduced was applied 22 s later, after the reproduction had ended. Now it runs on a thread of its
// own: with the one handler thread decoding and another decode waiting, the moving robot's "stop" is
// answered first, and stops it.
TEST(Attack, AStopNeverWaitsBehindSlowRequests) {
  ServerLimits lim;
  lim.handler_threads = 1;
  Server s(options("urgent-stop"), lim);
  Audio speech{16000, {}};  // 12 s of real people saying other words, one clip after another
  std::vector<fs::path> clips;
  for (const auto& e : fs::directory_iterator(fs::path(LFD_SOURCE_DIR) / "tests/data/speech-commands-dev/_unknown_")) clips.push_back(e.path());
  std::sort(clips.begin(), clips.end());
  ASSERT_GE(clips.size(), 12u);
  for (size_t i = 0; i < 12; ++i) {
    std::stringstream ss;
    ss << std::ifstream(clips[i], std::ios::binary).rdbuf();
    const Audio a = parse_wav(ss.str());
    speech.samples.insert(speech.samples.end(), a.samples.begin(), a.samples.end());
  }
  const std::string wav = wav_bytes(speech);
  const json moving = s.say("move forward").j();
  ASSERT_TRUE(moving["accepted"].get<bool>()) << moving;
  ASSERT_EQ(moving["mode"], "teleoperation");
  std::atomic<int> finished{0};
  int decoded_at[2] = {0, 0};
  std::vector<std::thread> slow;
  for (int i = 0; i < 2; ++i)
    slow.emplace_back([&, i] {
      const Result r = s.post("/api/v1/speech/recognize", wav);
      EXPECT_EQ(r.status, 200) << r.body.substr(0, 200);
      decoded_at[i] = ++finished;
    });
  ASSERT_TRUE(eventually([&] { return s.http->stats()["pending"] == 2; })) << s.http->stats();  // one decoding, one waiting
  const Result stop = s.say("stop");
  const int stopped_at = ++finished;
  for (auto& t : slow) t.join();
  ASSERT_EQ(stop.status, 200) << stop.body;
  EXPECT_TRUE(stop.j()["accepted"].get<bool>()) << stop.body;
  EXPECT_NE(stop.j()["mode"], "teleoperation") << stop.body;
  EXPECT_EQ(stopped_at, 1) << "the stop was answered after " << stopped_at - 1 << " decodes";
  EXPECT_EQ(decoded_at[0] + decoded_at[1], 5);
  EXPECT_NE(s.get("/api/v1/state").j()["mode"], "teleoperation");
}

// The same over the stream: a client's typed "stop" waited for one of the threads every client's stream
// commands share, and a client's audio_start holds one while its recogniser process starts (two clients
// starting dictation at once delayed a third's "stop" by 0.8 s). Now a "stop" with nothing of its client's
// before it goes to the urgent thread: with the one stream thread starting a recogniser, the teleoperated
// robot's "stop" is answered before that recogniser is ready.
TEST(Attack, AStreamStopNeverWaitsBehindAnotherClientsDictation) {
  ServerLimits lim;
  lim.stream_threads = 1;
  Server s(options("urgent-stream-stop"), lim);
  const json moving = s.say("move forward").j();
  ASSERT_EQ(moving["mode"], "teleoperation") << moving;
  WsClient dictating(s.port, s.app->token()), stopping(s.port, s.app->token());
  std::atomic<int> order{0};
  int ready_at = 0, stopped_at = 0;
  json stop_reply;
  dictating.ws.write(net::buffer(std::string(R"({"type": "audio_start"})")));
  ASSERT_TRUE(eventually([&] { return s.http->stats()["dictations"] == 1; }));  // its recogniser is starting
  std::thread ready([&] {
    if (dictating.until([](const json& m) { return m["type"] == "audio_ready"; })) ready_at = ++order;
  });
  stopping.ws.write(net::buffer(json{{"type", "command"}, {"text", "stop"}}.dump()));
  if (const auto r = stopping.until([](const json& m) { return m["type"] == "reply"; })) {
    stopped_at = ++order;
    stop_reply = *r;
  }
  ready.join();
  EXPECT_EQ(stopped_at, 1) << "the stop came after the other client's recogniser was ready";
  EXPECT_EQ(ready_at, 2);
  EXPECT_EQ(stop_reply["status"], 200) << stop_reply;
  EXPECT_TRUE(stop_reply["result"]["accepted"].get<bool>()) << stop_reply;
  EXPECT_NE(s.get("/api/v1/state").j()["mode"], "teleoperation");
  // In order: a "stop" sent right after a command of the same client is applied after it.
  stopping.ws.write(net::buffer(json{{"type", "command"}, {"text", "move backward"}}.dump()));
  stopping.ws.write(net::buffer(json{{"type", "command"}, {"text", "stop"}}.dump()));
  std::vector<std::string> replies;
  for (int i = 0; i < 2; ++i)
    if (const auto r = stopping.until([](const json& m) { return m["type"] == "reply"; })) replies.push_back(r->at("result").value("command", ""));
  EXPECT_EQ(replies, (std::vector<std::string>{"move", "stop"}));
  EXPECT_NE(s.get("/api/v1/state").j()["mode"], "teleoperation");
}

// Stream clients used a polling thread each (2 ms): 200 of them cost a core.
TEST(Attack, TwoHundredStreamClientsCostLittle) {
  AppOptions o = options("idle-streams");
  o.sim_speed = 1;  // real time: the simulation takes a few per cent of a core
  Server s(o);
  auto cpu = [](const rusage& r) { return r.ru_utime.tv_sec + r.ru_stime.tv_sec + 1e-6 * (r.ru_utime.tv_usec + r.ru_stime.tv_usec); };
  // The server alone first (the real-time simulation and its camera: what it costs without clients
  // depends on the host), so that what is compared is what the clients cost.
  rusage i0{}, i1{};
  getrusage(RUSAGE_SELF, &i0);
  const auto idle_t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  getrusage(RUSAGE_SELF, &i1);
  const double alone = (cpu(i1) - cpu(i0)) / std::chrono::duration<double>(std::chrono::steady_clock::now() - idle_t0).count();
  std::vector<std::unique_ptr<WsClient>> clients;
  for (int i = 0; i < 200; ++i) clients.push_back(std::make_unique<WsClient>(s.port, s.app->token()));
  ASSERT_TRUE(eventually([&] { return s.http->stats()["streams"] == 200; }));
  std::atomic<bool> go{true};
  std::atomic<double> reader_cpu{0};
  std::thread drain([&] {  // every client reads what it gets (one reader for all: they are idle dashboards)
    while (go) {
      for (auto& c : clients) {
        beast::error_code ec;
        while (c->sock.available(ec) > 0) {
          c->buf.clear();
          c->ws.read(c->buf, ec);
          if (ec) break;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      timespec ts{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      reader_cpu = ts.tv_sec + 1e-9 * ts.tv_nsec;
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  rusage r0{}, r1{};
  getrusage(RUSAGE_SELF, &r0);
  const double reader0 = reader_cpu;
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  getrusage(RUSAGE_SELF, &r1);
  const double reader1 = reader_cpu;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  go = false;
  drain.join();
  const double cores = (cpu(r1) - cpu(r0) - (reader1 - reader0)) / wall;  // the server's share
  std::printf("200 stream clients at 50 Hz: the server takes %.2f cores, %.2f without clients (its real-time simulation); the clients' "
              "reader %.2f\n", cores, alone, (reader1 - reader0) / wall);
  if (!kSanitized) {
    EXPECT_LT(cores - alone, 0.5) << "what 200 idle dashboards cost the server (a polling loop took a core)";
  }
  EXPECT_EQ(s.http->stats()["streams"], 200);
  EXPECT_TRUE(s.alive());
}

// Ten dictations started at once corrupted the heap (recognisers made without a lock); each kept
// ~92 MB after it ended. Each recogniser now runs in a process of its own, which ends with its stream.
TEST(Attack, ConcurrentDictationsAndTheirMemoryReturns) {
  Server s(options("dictations"));
  const long rss0 = proc_status("VmRSS");
  {
    std::vector<std::unique_ptr<WsClient>> clients;
    for (int i = 0; i < 6; ++i) clients.push_back(std::make_unique<WsClient>(s.port, s.app->token()));
    for (auto& c : clients) c->ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
    for (auto& c : clients) {
      const auto ready = c->until([](const json& m) { return m["type"] == "audio_ready" || m["type"] == "error"; });
      ASSERT_TRUE(ready);
      EXPECT_EQ((*ready)["type"], "audio_ready") << ready->dump();
    }
    EXPECT_EQ(child_processes("lfd-recognizer").size(), 6u) << "six recognisers, each in its own process";
    const std::vector<int16_t> silence(1600, 0);
    for (auto& c : clients) {
      c->ws.binary(true);
      c->ws.write(net::buffer(silence.data(), silence.size() * 2));
      c->ws.binary(false);
      c->ws.write(net::buffer(std::string(R"({"type":"audio_end"})")));
    }
    EXPECT_TRUE(s.alive());
    if (!kSanitized) {
      EXPECT_LT(proc_status("VmRSS"), rss0 + 40 * 1024) << "the recognisers' memory is theirs, not the server's";
    }
  }
  ASSERT_TRUE(eventually([&] { return s.http->stats()["streams"] == 0; }));
  EXPECT_TRUE(eventually([&] { return child_processes("lfd-recognizer").empty(); })) << "a closed stream's recogniser ends";
  if (!kSanitized) {  // ASan keeps freed memory in its quarantine
    EXPECT_TRUE(eventually([&] { return proc_status("VmRSS") < rss0 + 20 * 1024; }))
        << "RSS " << proc_status("VmRSS") << " kB after, " << rss0 << " kB before";
  }
  EXPECT_TRUE(s.alive());
}

// Every dictation is a recogniser process of ~90 MB: 4096 streams saying audio_start would have asked
// for 368 GB. At most ServerLimits::max_dictations at once; beyond, audio_start is refused as busy, and
// a place freed by a closed stream is taken by the next.
TEST(Attack, DictationsAtOnceAreCapped) {
  ServerLimits lim;
  lim.max_dictations = 2;
  Server s(options("dictation-cap"), lim);
  const auto start = [&](WsClient& c) {
    c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
    return c.until([](const json& m) { return m["type"] == "audio_ready" || m["type"] == "error"; });
  };
  auto a = std::make_unique<WsClient>(s.port, s.app->token());
  WsClient b(s.port, s.app->token()), c(s.port, s.app->token());
  EXPECT_EQ((*start(*a))["type"], "audio_ready");
  EXPECT_EQ((*start(b))["type"], "audio_ready");
  const auto refused = start(c);
  ASSERT_TRUE(refused);
  EXPECT_EQ((*refused)["type"], "error");
  EXPECT_NE((*refused)["error"].get<std::string>().find("busy: 2 streams are dictating"), std::string::npos) << refused->dump();
  EXPECT_EQ(child_processes("lfd-recognizer").size(), 2u);
  EXPECT_EQ(s.http->stats()["dictations"], 2);
  a.reset();  // a closed stream frees its place
  ASSERT_TRUE(eventually([&] { return s.http->stats()["dictations"] == 1; }));
  EXPECT_EQ((*start(c))["type"], "audio_ready");
  EXPECT_EQ(child_processes("lfd-recognizer").size(), 2u);
  EXPECT_TRUE(s.alive());
}

// A recogniser that aborts (PocketSphinx asserts: acmod.c once aborted the whole server in a benchmark)
// takes only its own process: the stream is told, typed commands still work, and the next audio_start
// starts another recogniser that hears again.
TEST(Attack, ARecogniserThatDiesTakesOnlyItsOwnProcess) {
  Server s(options("recogniser-dies"));
  WsClient c(s.port, s.app->token());
  const auto send_text = [&](const std::string& t) {
    c.ws.binary(false);
    c.ws.write(net::buffer(t));
  };
  const auto send_audio = [&](const std::vector<int16_t>& pcm) {
    c.ws.binary(true);
    c.ws.write(net::buffer(pcm.data(), pcm.size() * 2));
  };
  send_text(R"({"type":"audio_start"})");
  ASSERT_TRUE(c.until([](const json& m) { return m["type"] == "audio_ready"; }));
  const auto pids = child_processes("lfd-recognizer");
  ASSERT_EQ(pids.size(), 1u);
  ASSERT_EQ(::kill(pids[0], SIGKILL), 0);
  send_audio(std::vector<int16_t>(1600, 0));
  const auto err = c.until([](const json& m) { return m["type"] == "error"; });
  ASSERT_TRUE(err);
  EXPECT_NE((*err)["error"].get<std::string>().find("signal 9"), std::string::npos) << err->dump();
  EXPECT_TRUE(s.alive());
  send_text(R"({"type":"command","text":"pay attention"})");
  const auto typed = c.until([](const json& m) { return m["type"] == "reply"; });
  ASSERT_TRUE(typed);
  EXPECT_EQ((*typed)["status"], 200) << typed->dump();
  send_text(R"({"type":"audio_start"})");
  ASSERT_TRUE(c.until([](const json& m) { return m["type"] == "audio_ready" || m["type"] == "error"; }));
  const auto again = child_processes("lfd-recognizer");
  ASSERT_EQ(again.size(), 1u);
  EXPECT_NE(again[0], pids[0]);
  send_audio(std::vector<int16_t>(1600, 0));
  send_text(R"({"type":"audio_end"})");
  send_text(R"({"type":"command","text":"pay attention"})");
  const auto after = c.until([](const json& m) { return m["type"] == "reply" || m["type"] == "error"; });
  ASSERT_TRUE(after);
  EXPECT_EQ((*after)["type"], "reply") << "the new recogniser heard silence without failing: " << after->dump();
  EXPECT_TRUE(s.alive());
}

// A write error on the control loop's thread aborted the server; over REST the count still rose.
TEST(Attack, AnUnwritableDataDirIsSaidAndChangesNothing) {
  const AppOptions o = options("readonly");
  Server s(o);
  ASSERT_EQ(s.say("pay attention").status, 200);
  ASSERT_EQ(s.post("/api/v1/sim/teacher/demonstrate", "{}").status, 200);
  ASSERT_EQ(s.get("/api/v1/demonstrations").j().size(), 1u);
  // The demonstrations directory becomes a file: every write there fails (whoever runs the test, root too).
  const fs::path demos = fs::path(o.data_dir) / "demonstrations";
  fs::rename(demos, fs::path(o.data_dir) / "demonstrations.moved");
  std::ofstream(demos) << "not a directory";
  const Result d = s.post("/api/v1/sim/teacher/demonstrate", "{}");
  EXPECT_EQ(d.status, 507) << d.body;
  EXPECT_NE(d.body.find("could not store"), std::string::npos) << d.body;
  EXPECT_EQ(s.get("/api/v1/demonstrations").j().size(), 1u) << "nothing changed in memory";
  const json st = s.get("/api/v1/state").j();
  EXPECT_EQ(st["storage"].get<std::string>().rfind("read-only: ", 0), 0u) << st["storage"];
  EXPECT_EQ(st["mode"], "learning");
  // Repaired: the next demonstration is stored, and counted.
  fs::remove(demos);
  fs::rename(fs::path(o.data_dir) / "demonstrations.moved", demos);
  const Result again = s.post("/api/v1/sim/teacher/demonstrate", "{}");
  EXPECT_EQ(again.status, 200) << again.body;
  EXPECT_EQ(s.get("/api/v1/demonstrations").j().size(), 2u);
  EXPECT_EQ(s.get("/api/v1/state").j()["storage"], "ok");
  // Files are 0600.
  for (const auto& e : fs::directory_iterator(demos))
    EXPECT_EQ(fs::status(e.path()).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write) << e.path();
}

// A write stalled in the kernel (a hung network mount, a dying disk) held the control-loop thread: every
// write ran there. Now the writer thread waits; the loop ticks, commands and reproductions go on.
TEST(Attack, AStalledWriteDoesNotStallTheControlLoop) {
  const AppOptions o = options("stalled");
  Server s(o);
  ASSERT_EQ(s.say("pay attention").status, 200);
  // skill.json's temporary file is a FIFO: writing the skill blocks in open(2) until someone reads it.
  const fs::path fifo = fs::path(o.data_dir) / "skill.json.tmp";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const Result d = s.post("/api/v1/sim/teacher/demonstrate", "{}");
  ASSERT_EQ(d.status, 200) << d.body << " (the demonstration is stored before the skill's write stalls)";
  const double t0 = s.get("/api/v1/state").j()["time"].get<double>();
  const Result imitate = s.say("imitate");
  ASSERT_EQ(imitate.status, 200) << imitate.body;
  EXPECT_TRUE(imitate.j()["accepted"].get<bool>()) << imitate.body;
  ASSERT_TRUE(eventually([&] { return s.get("/api/v1/state").j()["time"].get<double>() > t0 + 1.0; }))
      << "the robot's clock stands still while a write is stalled";
  EXPECT_EQ(s.get("/api/v1/demonstrations").j().size(), 1u);
  // The disk comes back: the reader drains the FIFO, the write fails (fsync of a pipe), which is said.
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY);
    char buf[65536];
    if (fd >= 0)
      while (::read(fd, buf, sizeof buf) > 0) {
      }
    if (fd >= 0) ::close(fd);
  });
  reader.join();
  ASSERT_TRUE(eventually([&] { return s.get("/api/v1/state").j()["storage"].get<std::string>().rfind("read-only: ", 0) == 0; }));
  const json events = s.get("/api/v1/events").j();
  bool said = false;
  for (const auto& e : events)
    said = said || (e["type"] == "said" && e["text"].get<std::string>().rfind("I could not store the skill", 0) == 0);
  EXPECT_TRUE(said) << events.dump();
  EXPECT_EQ(s.get("/api/v1/demonstrations").j().size(), 1u) << "a skill that is not stored loses no demonstration";
}

// A new id was demos.size() + 1: after a skipped file the next demonstration overwrote a valid one; a
// parseable-but-wrong demonstration or a skill.json with n_points 2e9 stopped the server from starting.
TEST(Attack, BadFilesAreKeptAsideAndIdsAreNeverReused) {
  const AppOptions o = options("files");
  {
    Server s(o);
    ASSERT_EQ(s.say("pay attention").status, 200);
    for (int i = 0; i < 3; ++i) {
      const Result d = s.post("/api/v1/sim/teacher/demonstrate", "{}");
      ASSERT_EQ(d.status, 200) << d.body;
      s.say("new demonstration");
    }
  }
  const fs::path demos = fs::path(o.data_dir) / "demonstrations";
  // demo-2: parseable, with the wrong number of points; demo-3's content is what must survive.
  json two = json::parse(std::ifstream(demos / "demo-2.json"));
  two["values"].erase(two["values"].begin(), two["values"].begin() + 10);
  std::ofstream(demos / "demo-2.json") << two.dump();
  std::ofstream(demos / "demo-9.json") << "{ not json";
  const std::string three = [&] { std::stringstream ss; ss << std::ifstream(demos / "demo-3.json").rdbuf(); return ss.str(); }();
  json skill = json::parse(std::ifstream(fs::path(o.data_dir) / "skill.json"));
  skill["n_points"] = 2e9;
  std::ofstream(fs::path(o.data_dir) / "skill.json") << skill.dump();
  std::ofstream(fs::path(o.data_dir) / "last_reproduction.json") << R"({"format_version": 1, "result": {"drawn": "yes"}})";
  Server s(o);
  const json list = s.get("/api/v1/demonstrations").j();
  ASSERT_EQ(list.size(), 2u) << list.dump();
  EXPECT_EQ(list[0]["id"], "demo-1");
  EXPECT_EQ(list[1]["id"], "demo-3");
  EXPECT_TRUE(fs::exists(demos / "demo-2.json.rejected"));
  EXPECT_TRUE(fs::exists(demos / "demo-9.json.rejected"));
  EXPECT_TRUE(fs::exists(fs::path(o.data_dir) / "skill.json.rejected"));
  EXPECT_TRUE(fs::exists(fs::path(o.data_dir) / "last_reproduction.json.rejected"));
  EXPECT_EQ(s.get("/api/v1/reproductions/last").status, 404) << "an unusable result is not served";
  std::stringstream why;
  why << std::ifstream(demos / "demo-2.json.rejected.why").rdbuf();
  EXPECT_NE(why.str().find("points"), std::string::npos) << why.str();
  EXPECT_EQ(s.get("/api/v1/state").j()["skill_learned"], true) << "learned again from the two good ones";
  // The said events name what was put aside.
  bool said = false;
  for (const auto& e : s.get("/api/v1/events?since=0").j())
    if (e["type"] == "said" && e["text"].get<std::string>().find("demo-2.json") != std::string::npos) said = true;
  EXPECT_TRUE(said);
  // The next demonstration is demo-10 (above every id in the directory, kept-aside ones too).
  ASSERT_EQ(s.say("pay attention").status, 200);
  s.say("new demonstration");
  const Result d = s.post("/api/v1/sim/teacher/demonstrate", "{}");
  ASSERT_EQ(d.status, 200) << d.body;
  EXPECT_EQ(s.get("/api/v1/demonstrations").j().back()["id"], "demo-10");
  const std::string now3 = [&] { std::stringstream ss; ss << std::ifstream(demos / "demo-3.json").rdbuf(); return ss.str(); }();
  EXPECT_EQ(now3, three) << "demo-3 was not overwritten";
}

// Traffic was plain HTTP only: the token and the robot's commands crossed the lab's network readable.
// With --tls-cert/--tls-key the same port serves HTTPS and WSS (a client verifies the certificate),
// plain text on it gets no answer, and files that cannot be used are a clear error at start.
TEST(Attack, TlsServesHttpsAndWssAndNothingInPlainText) {
  const fs::path dir = lfd::test::scratch_path("tls");
  fs::create_directories(dir);
  const std::string cert = (dir / "cert.pem").string(), key = (dir / "key.pem").string(), other = (dir / "other.pem").string();
  auto openssl = [&](const std::string& args) { return std::system(("openssl " + args + " >/dev/null 2>&1").c_str()); };
  ASSERT_EQ(openssl("req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2 -subj /CN=127.0.0.1 "
                    "-addext subjectAltName=IP:127.0.0.1 -keyout " + key + " -out " + cert), 0) << "the openssl tool (setup.sh installs it)";
  ASSERT_EQ(openssl("genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out " + other), 0);
  AppOptions o = options("tls");
  App app(o);
  // Files that cannot be used: said at start, naming the file.
  auto refused = [&](TlsFiles t) -> std::string {
    try {
      HttpServer bad(app, "127.0.0.1", 0, {}, t);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(refused({(dir / "missing.pem").string(), key}).find("cannot use the TLS certificate"), std::string::npos);
  EXPECT_NE(refused({cert, other}).find("does not belong to the certificate"), std::string::npos);
  EXPECT_NE(refused({cert, ""}).find("both a certificate and its key"), std::string::npos);

  HttpServer http(app, "127.0.0.1", 0, {}, {cert, key});
  ASSERT_TRUE(http.tls());
  app.start();
  http.start();
  const unsigned short port = http.port();
  net::ssl::context client(net::ssl::context::tls_client);
  client.load_verify_file(cert);
  client.set_verify_mode(net::ssl::verify_peer);
  auto https_get = [&](const std::string& target) {
    net::io_context ioc;
    beast::ssl_stream<beast::tcp_stream> s(ioc, client);
    s.set_verify_callback(net::ssl::host_name_verification("127.0.0.1"));
    beast::get_lowest_layer(s).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    s.handshake(net::ssl::stream_base::client);
    http::request<http::string_body> req{http::verb::get, target, 11};
    req.set(http::field::host, "127.0.0.1");
    req.set(http::field::authorization, "Bearer " + app.token());
    http::write(s, req);
    beast::flat_buffer b;
    http::response<http::string_body> res;
    http::read(s, b, res);
    return std::pair{res.result_int(), res.body()};
  };
  const auto [hs, hb] = https_get("/api/v1/health");
  EXPECT_EQ(hs, 200) << hb;
  const auto [ss, sb] = https_get("/api/v1/state");
  EXPECT_EQ(ss, 200);
  EXPECT_EQ(json::parse(sb)["mode"], "idle");
  {  // the stream over WSS, and a command on it
    net::io_context ioc;
    websocket::stream<beast::ssl_stream<beast::tcp_stream>> ws(ioc, client);
    ws.next_layer().set_verify_callback(net::ssl::host_name_verification("127.0.0.1"));
    beast::get_lowest_layer(ws).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    ws.next_layer().handshake(net::ssl::stream_base::client);
    ws.handshake("127.0.0.1", "/api/v1/stream?token=" + app.token());
    ws.write(net::buffer(std::string(R"({"type":"command","text":"pay attention"})")));
    bool state = false, replied = false;
    for (int i = 0; i < 500 && !(state && replied); ++i) {
      beast::flat_buffer b;
      ws.read(b);
      const json m = json::parse(beast::buffers_to_string(b.data()));
      state = state || m["type"] == "state";
      if (m["type"] == "reply") {
        replied = true;
        EXPECT_EQ(m["status"], 200) << m.dump();
        EXPECT_EQ(m["result"]["mode"], "learning") << m.dump();
      }
    }
    EXPECT_TRUE(state && replied);
  }
  // Plain HTTP on the TLS port: no HTTP answer (nothing readable leaves), and the server serves on.
  const std::string plain = raw(port, "GET /api/v1/state?token=" + app.token() + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  EXPECT_EQ(plain.find("HTTP/1.1 200"), std::string::npos) << plain;
  EXPECT_EQ(plain.find(app.token()), std::string::npos);
  // A client that does not trust the certificate gets no connection.
  net::ssl::context untrusting(net::ssl::context::tls_client);
  untrusting.set_verify_mode(net::ssl::verify_peer);
  {
    net::io_context ioc;
    beast::ssl_stream<beast::tcp_stream> s(ioc, untrusting);
    beast::get_lowest_layer(s).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    beast::error_code ec;
    s.handshake(net::ssl::stream_base::client, ec);
    EXPECT_TRUE(ec) << "an unverified certificate was accepted";
  }
  EXPECT_EQ(https_get("/api/v1/health").first, 200);
  http.stop();
  app.stop();
}
