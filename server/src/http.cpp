#include "lfd/server/http.hpp"

#include <chrono>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "lfd/error.hpp"

namespace lfd::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

struct HttpServer::Impl {
  App& app;
  net::io_context ioc;
  tcp::acceptor acceptor{ioc};
  std::thread accept_thread;
  std::mutex mu;
  std::set<std::shared_ptr<tcp::socket>> sockets;
  std::vector<std::thread> workers;
  bool stopping = false;
  // Idle HTTP connections (no complete request for idle_timeout) are shut down by the reaper, so a
  // client that stops sending cannot hold its thread for ever; streams are exempt.
  std::map<const tcp::socket*, std::chrono::steady_clock::time_point> activity;
  std::thread reaper;
  std::chrono::milliseconds idle_timeout{30000};

  void touch(const tcp::socket* s, bool exempt = false) {
    std::lock_guard<std::mutex> lock(mu);
    if (exempt) activity.erase(s);
    else activity[s] = std::chrono::steady_clock::now();
  }

  explicit Impl(App& a) : app(a) {}

  // GET /api/v1/stream (WebSocket, token required): the messages of App::subscribe (state at 50 Hz,
  // events, precision, trajectories, drawing); the client may send {"type": "command", "text": "..."}
  // and gets {"type": "reply", ...}. One thread per client does both (a Beast stream must not be read
  // and written from two threads).
  void stream(const std::shared_ptr<tcp::socket>& sock, http::request<http::string_body> req) {
    const std::string target(req.target());
    const auto q = target.find('?');
    const std::string path = target.substr(0, q), query = q == std::string::npos ? "" : target.substr(q + 1);
    const std::string token = "token=" + app.token();
    const std::string auth(req[http::field::authorization]);
    const bool authorised = auth == "Bearer " + app.token() || ("&" + query + "&").find("&" + token + "&") != std::string::npos;
    beast::error_code ec;
    if (path != "/api/v1/stream" || !authorised) {
      http::response<http::string_body> res{path != "/api/v1/stream" ? http::status::not_found : http::status::unauthorized, req.version()};
      res.set(http::field::content_type, "application/json");
      res.body() = path != "/api/v1/stream" ? R"({"error":"no WebSocket here","detail":"/api/v1/stream"})"
                                            : R"({"error":"missing or wrong access token","detail":"?token=<token>"})";
      res.prepare_payload();
      http::write(*sock, res, ec);
      return;
    }
    beast::websocket::stream<tcp::socket&> ws(*sock);
    ws.accept(req, ec);
    if (ec) return;
    ws.text(true);
    // The hub queues this client's messages (bounded); this thread alone reads and writes the socket,
    // so a slow client slows nobody but itself.
    const std::shared_ptr<Subscription> sub = app.subscribe();
    std::unique_ptr<App::Dictation> dictation;  // made on the first audio_start (loads the recogniser)
    bool commanded = false;                      // this client sent commands (typed or dictated)
    beast::flat_buffer in;
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(mu);
        if (stopping) break;
      }
      if (sub->closed()) break;  // too slow for its queue, or the server stops
      if (sock->available(ec) > 0) {
        in.clear();
        ws.read(in, ec);
        if (ec) break;
        std::vector<nlohmann::json> replies;
        if (ws.got_binary()) {
          // Dictation audio: 16 kHz mono s16le between {"type": "audio_start"} and {"type": "audio_end"}.
          const std::string bytes = beast::buffers_to_string(in.data());
          if (!dictation) {
            replies.push_back({{"type", "error"}, {"error", "audio before {\"type\": \"audio_start\"}"}});
          } else {
            std::vector<int16_t> pcm(bytes.size() / 2);
            for (size_t i = 0; i < pcm.size(); ++i)
              pcm[i] = static_cast<int16_t>(static_cast<uint8_t>(bytes[2 * i]) | static_cast<uint8_t>(bytes[2 * i + 1]) << 8);
            replies = dictation->feed(pcm.data(), pcm.size());
          }
        } else {
          nlohmann::json reply = {{"type", "reply"}};
          try {
            const auto msg = nlohmann::json::parse(beast::buffers_to_string(in.data()));
            const std::string type = msg.is_object() ? msg.value("type", "") : "";
            if (type == "audio_start") {
              commanded = true;
              if (!dictation) dictation = app.dictation();
              replies.push_back({{"type", "audio_ready"}, {"rate", kSpeechRate}, {"format", "s16le mono"}});
            } else if (type == "audio_end") {
              if (dictation) replies = dictation->finish();
            } else {
              if (type != "command" || !msg.contains("text") || !msg["text"].is_string())
                throw std::runtime_error("expected {\"type\": \"command\", \"text\": \"...\"}, audio_start or audio_end");
              commanded = true;
              const HttpResponse r = app.handle({"POST", "/api/v1/commands", "", "Bearer " + app.token(), nlohmann::json{{"text", msg["text"]}}.dump()});
              reply["status"] = r.status;
              reply["result"] = nlohmann::json::parse(r.body);
              replies.push_back(reply);
            }
          } catch (const std::exception& e) {
            reply["status"] = 400;
            reply["result"] = {{"error", e.what()}};
            replies.push_back(reply);
          }
        }
        for (const auto& r : replies) {
          ws.write(net::buffer(r.dump()), ec);
          if (ec) break;
        }
        if (ec) break;
      }
      if (const Message m = sub->pop(std::chrono::milliseconds(2))) {
        ws.write(net::buffer(*m), ec);
        if (ec) break;
      }
    }
    ws.close(beast::websocket::close_code::going_away, ec);
    if (commanded) app.commanding_client_gone();  // a dropped dashboard must not leave the base driving
  }

  void serve(std::shared_ptr<tcp::socket> sock) {
    beast::flat_buffer buffer;
    beast::error_code ec;
    for (;;) {
      http::request_parser<http::string_body> parser;
      parser.body_limit(app.options().max_body);
      http::read(*sock, buffer, parser, ec);
      if (ec == http::error::body_limit) {
        http::response<http::string_body> res{http::status::payload_too_large, 11};
        res.set(http::field::content_type, "application/json");
        res.body() = R"({"error":"request body too large","detail":"at most )" + std::to_string(app.options().max_body) + R"( bytes"})";
        res.keep_alive(false);
        res.prepare_payload();
        http::write(*sock, res, ec);
        break;
      }
      if (ec) break;
      if (beast::websocket::is_upgrade(parser.get())) {
        touch(sock.get(), true);
        stream(sock, parser.release());
        break;
      }
      touch(sock.get(), true);  // a request being handled (a demonstration may take a while) is not idle
      const auto& req = parser.get();
      HttpRequest r;
      r.method = std::string(req.method_string());
      const std::string target(req.target());
      const auto q = target.find('?');
      r.path = target.substr(0, q);
      r.query = q == std::string::npos ? "" : target.substr(q + 1);
      r.authorization = std::string(req[http::field::authorization]);
      r.body = req.body();
      const HttpResponse out = app.handle(r);
      http::response<http::string_body> res{static_cast<http::status>(out.status), req.version()};
      res.set(http::field::content_type, out.content_type);
      res.set(http::field::cache_control, "no-store");
      res.keep_alive(req.keep_alive());
      res.body() = r.method == "HEAD" ? std::string() : out.body;
      res.prepare_payload();
      http::write(*sock, res, ec);
      if (ec || !req.keep_alive()) break;
      touch(sock.get());
    }
    sock->shutdown(tcp::socket::shutdown_both, ec);
    std::lock_guard<std::mutex> lock(mu);
    activity.erase(sock.get());
    sockets.erase(sock);
  }
};

HttpServer::HttpServer(App& app, const std::string& bind, unsigned short port, std::chrono::milliseconds idle_timeout)
    : impl_(std::make_unique<Impl>(app)) {
  impl_->idle_timeout = idle_timeout;
  beast::error_code ec;
  const auto addr = net::ip::make_address(bind, ec);
  if (ec) throw Error("cannot use the address '" + bind + "': " + ec.message(), "an IPv4 or IPv6 address such as 127.0.0.1");
  const tcp::endpoint ep(addr, port);
  impl_->acceptor.open(ep.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(ep, ec);
  if (!ec) impl_->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw Error("cannot listen on " + bind + ":" + std::to_string(port) + ": " + ec.message(), "a free port (or --port 0)");
}

HttpServer::~HttpServer() { stop(); }

unsigned short HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

void HttpServer::start() {
  impl_->reaper = std::thread([this] {
    for (;;) {
      std::this_thread::sleep_for(std::min<std::chrono::milliseconds>(std::chrono::milliseconds(500), impl_->idle_timeout / 4));
      std::lock_guard<std::mutex> lock(impl_->mu);
      if (impl_->stopping) return;
      const auto now = std::chrono::steady_clock::now();
      for (const auto& s : impl_->sockets) {
        auto it = impl_->activity.find(s.get());
        if (it != impl_->activity.end() && now - it->second > impl_->idle_timeout) {
          beast::error_code ec;
          s->shutdown(tcp::socket::shutdown_both, ec);
          impl_->activity.erase(it);
        }
      }
    }
  });
  impl_->accept_thread = std::thread([this] {
    for (;;) {
      auto sock = std::make_shared<tcp::socket>(impl_->ioc);
      beast::error_code ec;
      impl_->acceptor.accept(*sock, ec);
      std::lock_guard<std::mutex> lock(impl_->mu);
      if (impl_->stopping) break;
      if (ec) continue;
      // Small frames go out at once (Nagle would hold a frame until the previous one is acknowledged).
      sock->set_option(tcp::no_delay(true), ec);
      impl_->sockets.insert(sock);
      impl_->activity[sock.get()] = std::chrono::steady_clock::now();
      impl_->workers.emplace_back([this, sock] { impl_->serve(sock); });
    }
  });
}

void HttpServer::stop() {
  beast::error_code ec;
  tcp::endpoint self;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    if (impl_->stopping) return;
    impl_->stopping = true;
    self = impl_->acceptor.local_endpoint(ec);
    for (const auto& s : impl_->sockets) s->shutdown(tcp::socket::shutdown_both, ec);
  }
  // A blocking accept() is not woken by closing the acceptor on Linux: connect once to release it.
  if (impl_->reaper.joinable()) impl_->reaper.join();
  if (impl_->accept_thread.joinable()) {
    if (self.address().is_unspecified()) self.address(self.address().is_v6() ? net::ip::address(net::ip::address_v6::loopback())
                                                                             : net::ip::address(net::ip::address_v4::loopback()));
    tcp::socket wake(impl_->ioc);
    wake.connect(self, ec);
    impl_->accept_thread.join();
  }
  impl_->acceptor.close(ec);
  std::vector<std::thread> workers;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    workers.swap(impl_->workers);
  }
  for (auto& t : workers) t.join();
}

}  // namespace lfd::server
