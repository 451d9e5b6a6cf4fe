#pragma once
// Clients of the server for tests and benchmarks over real loopback sockets: one HTTP request per
// connection, and a WebSocket client of /api/v1/stream that reads JSON messages.
#include <optional>
#include <stdexcept>
#include <string>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

namespace lfd::test {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using nlohmann::json;

struct Result {
  int status;
  std::string body;
  json j() const { return json::parse(body); }
};

inline Result request(unsigned short port, http::verb verb, const std::string& target, const std::string& body = "",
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
  if (ec) return {0, "no answer: " + ec.message()};  // status 0: the connection failed
  return {static_cast<int>(res.result_int()), res.body()};
}

// A WebSocket client of /api/v1/stream that reads JSON messages.
struct WsClient {
  net::io_context ioc;
  net::ip::tcp::socket sock{ioc};
  beast::websocket::stream<net::ip::tcp::socket&> ws{sock};
  beast::flat_buffer buf;
  WsClient(unsigned short port, const std::string& token, int rcvbuf = 0, const std::string& query = "") {
    if (rcvbuf > 0) {  // a small receive buffer: a client that does not read fills it at once
      sock.open(net::ip::tcp::v4());
      sock.set_option(net::socket_base::receive_buffer_size(rcvbuf));
    }
    sock.connect({net::ip::make_address("127.0.0.1"), port});
    ws.handshake("127.0.0.1", "/api/v1/stream?token=" + token + query);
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

/// Teach the drawing skill over REST: three demonstrations by the simulated teacher on three cells,
/// the spoken selection of thesis §6.1, "that's all". Throws std::runtime_error naming the failed step.
inline void teach_skill(unsigned short port, const std::string& token) {
  auto need = [](const Result& r, const std::string& what) {
    if (r.status != 200) throw std::runtime_error("teaching failed at " + what + ": " + r.body);
  };
  auto say = [&](const std::string& t) { need(request(port, http::verb::post, "/api/v1/commands", json{{"text", t}}.dump(), token), t); };
  say("pay attention");
  const int cells[3][2] = {{4, 1}, {2, 3}, {5, 3}};
  for (const auto& c : cells) {
    need(request(port, http::verb::put, "/api/v1/sim/scene", json{{"blue_block", {c[0], c[1]}}}.dump(), token), "scene");
    need(request(port, http::verb::post, "/api/v1/sim/teacher/demonstrate", "{}", token), "demonstration");
  }
  for (const char* t : {"the position of the right hand is unimportant", "the green block is unimportant", "the blue block is very important"}) say(t);
  say("that's all");
}

}  // namespace lfd::test
