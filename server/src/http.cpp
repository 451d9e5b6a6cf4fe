#include "lfd/server/http.hpp"

#include <array>
#include <atomic>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/guard.hpp"

namespace lfd::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;

json ServerLimits::to_json() const {
  auto ms = [](std::chrono::milliseconds d) { return d.count(); };
  return {{"io_threads", io_threads}, {"handler_threads", handler_threads}, {"stream_threads", stream_threads},
          {"decode_threads", decode_threads}, {"decode_nice", decode_nice}, {"max_dictations", max_dictations},
          {"max_connections", max_connections}, {"max_pending", max_pending}, {"max_header", max_header},
          {"max_body", max_body}, {"read_timeout_ms", ms(read_timeout)}, {"write_timeout_ms", ms(write_timeout)},
          {"linger_timeout_ms", ms(linger_timeout)}, {"linger_max", linger_max}, {"ws_max_message", ws_max_message},
          {"ws_idle_timeout_ms", ms(ws_idle_timeout)}, {"ws_max_pending", ws_max_pending}};
}

namespace {

// Runs f and logs what it throws: no exception leaves a handler of the server (a thread's top-level guard).
template <class F>
void guarded(const char* where, F&& f) noexcept {
  try {
    f();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfd-server: %s: %s (still serving)\n", where, e.what());
  } catch (...) {
    std::fprintf(stderr, "lfd-server: %s: unknown exception (still serving)\n", where);
  }
}

HttpRequest to_request(const http::request<http::string_body>& req) {
  HttpRequest r;
  r.method = std::string(req.method_string());
  const std::string target(req.target());
  const auto q = target.find('?');
  r.path = target.substr(0, q);
  r.query = q == std::string::npos ? "" : target.substr(q + 1);
  r.authorization = std::string(req[http::field::authorization]);
  r.host = std::string(req[http::field::host]);
  r.origin = std::string(req[http::field::origin]);
  r.body = req.body();
  return r;
}

// Run an io_context until it stops; a handler's escape is logged and the thread goes on serving.
void serve(net::io_context& ctx, const char* who) {
  for (;;) {
    try {
      ctx.run();
      return;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "lfd-server: %s thread: %s (still serving)\n", who, e.what());
    }
  }
}

// Threads running one io_context at a given nice value (Asio's thread_pool cannot set its threads'
// priority); join() waits for the work queued so far, like thread_pool::join.
class WorkerPool {
 public:
  WorkerPool(int threads, int nice) : guard_(net::make_work_guard(ctx_)) {
    for (int i = 0; i < threads; ++i)
      threads_.emplace_back([this, nice] {
        if (nice != 0) (void)set_this_thread_nice(nice);  // where refused, it runs at the normal priority
        serve(ctx_, "worker");
      });
  }
  ~WorkerPool() { join(); }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  [[nodiscard]] net::io_context::executor_type get_executor() noexcept { return ctx_.get_executor(); }
  void join() {
    guard_.reset();
    for (auto& t : threads_)
      if (t.joinable()) t.join();
  }

 private:
  net::io_context ctx_;
  net::executor_work_guard<net::io_context::executor_type> guard_;
  std::vector<std::thread> threads_;
};

}  // namespace

struct HttpServer::Impl {
  App& app;
  const ServerLimits lim;
  std::atomic<size_t> connections{0}, streams{0}, pending{0}, refusing{0}, dictations{0};
  std::atomic<uint64_t> refused_cap{0}, refused_busy{0}, accepted{0};
  std::atomic<bool> stopping{false};
  // Memory goes back to the system after a burst: once connections fell by 64 from their peak (seen
  // within 2 s), the heap is trimmed four times 2 s apart, so up to 8 s after the fall (what the closing
  // sessions held is freed over seconds after their count fell: with one trim, lfd-bench-soak found
  // 4.5 MB more to give back);
  // keep_heap_resident keeps freed memory otherwise.
  std::atomic<size_t> peak_since_trim{0};
  int trim_rounds = 0;  // on the acceptor's strand

  // The pools outlive the I/O context: destroying the context destroys the sessions left in it, and a
  // session holds a strand of stream_work (found by UBSan: the strand service was already gone).
  net::thread_pool handlers, stream_work;
  // "stop" typed over REST (POST /commands, as the dashboard's Stop and Escape send it) or over the stream
  // (when nothing of its client's is still to run before it): a thread of its own, never behind the
  // handlers' requests or other clients' stream messages.
  net::thread_pool urgent{1};
  WorkerPool decode;
  net::io_context ioc;
  tcp::acceptor acceptor{net::make_strand(ioc)};
  net::steady_timer accept_retry{acceptor.get_executor()};
  net::steady_timer trim_timer{acceptor.get_executor()};
  std::vector<std::thread> io;
  std::mutex mu;  // guards stopped
  bool stopped = false;

  std::unique_ptr<net::ssl::context> tls;  // HTTPS and WSS only (--tls-cert/--tls-key); null: plain

  Impl(App& a, ServerLimits l)
      : app(a), lim(l), handlers(std::max(1, l.handler_threads)), stream_work(std::max(1, l.stream_threads)),
        decode(std::max(1, l.decode_threads), l.decode_nice), ioc(std::max(1, l.io_threads)) {}

  void do_accept();
  void on_accept(beast::error_code ec, tcp::socket sock);
  void trim_later();
};

namespace {

// One open connection counted against the cap for as long as it lives.
struct Slot {
  std::atomic<size_t>* counter;
  explicit Slot(std::atomic<size_t>& c) : counter(&c) { ++c; }
  Slot(Slot&& o) noexcept : counter(std::exchange(o.counter, nullptr)) {}
  Slot(const Slot&) = delete;
  ~Slot() {
    if (counter) --*counter;
  }
};

http::response<http::string_body> make_response(const HttpResponse& out, unsigned version, bool keep_alive, bool head) {
  http::response<http::string_body> res{static_cast<http::status>(out.status), version};
  res.set(http::field::server, "lfd-server");
  res.set(http::field::content_type, out.content_type);
  res.set(http::field::cache_control, "no-store");
  res.set("X-Content-Type-Options", "nosniff");
  res.keep_alive(keep_alive);
  if (head) {
    res.content_length(out.body.size());  // what GET would send, without the body
  } else {
    res.body() = out.body;
    res.prepare_payload();
  }
  return res;
}

// A connection beyond the cap: one 503 and close (it never reads the request).
class Refusal : public std::enable_shared_from_this<Refusal> {
 public:
  Refusal(HttpServer::Impl& srv, tcp::socket sock) : slot_(srv.refusing), stream_(std::move(sock)) {
    res_ = make_response(error_response(503, "the server has too many connections", "try again later"), 11, false, false);
  }
  void run() {
    stream_.expires_after(std::chrono::seconds(1));
    http::async_write(stream_, res_, [self = shared_from_this()](beast::error_code, size_t) {
      beast::error_code ec;
      self->stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    });
  }

 private:
  Slot slot_;
  beast::tcp_stream stream_;
  http::response<http::string_body> res_;
};

// Stream: beast::tcp_stream (HTTP, WS) or beast::ssl_stream<beast::tcp_stream> (HTTPS, WSS).
template <class Stream>
class WsSession : public std::enable_shared_from_this<WsSession<Stream>> {
 public:
  WsSession(HttpServer::Impl& srv, Slot slot, Stream stream)
      : srv_(srv), slot_(std::move(slot)), stream_slot_(srv.streams), ws_(std::move(stream)), write_timer_(ws_.get_executor()),
        work_(net::make_strand(srv.stream_work)), decode_(net::make_strand(srv.decode.get_executor())) {}

  ~WsSession() {
    if (sub_) {
      sub_->set_notify(nullptr);
      sub_->close();
    }
    dictation_.reset();  // its recogniser's process ends
  }

  void run(http::request<http::string_body> req, bool speech_audio) {
    speech_audio_ = speech_audio;
    websocket::stream_base::timeout t{};
    t.handshake_timeout = std::chrono::seconds(10);
    t.idle_timeout = srv_.lim.ws_idle_timeout;
    t.keep_alive_pings = true;
    ws_.set_option(t);
    ws_.read_message_max(srv_.lim.ws_max_message);
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) { res.set(http::field::server, "lfd-server"); }));
    beast::get_lowest_layer(ws_).expires_never();  // the WebSocket's own timeouts apply from here
    ws_.async_accept(req, beast::bind_front_handler(&WsSession<Stream>::on_accept, this->shared_from_this()));
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return;
    ws_.text(true);
    sub_ = srv_.app.subscribe(speech_audio_);
    std::weak_ptr<WsSession> weak = this->weak_from_this();
    auto ex = ws_.get_executor();
    sub_->set_notify([weak, ex] {
      net::post(ex, [weak] {
        if (auto s = weak.lock()) s->pump();
      });
    });
    pump();
    read();
  }

  void read() {
    if (closing_ || reading_) return;
    reading_ = true;
    ws_.async_read(in_, beast::bind_front_handler(&WsSession<Stream>::on_read, this->shared_from_this()));
  }

  void on_read(beast::error_code ec, size_t) {
    reading_ = false;
    if (ec) return finish();
    std::string msg = beast::buffers_to_string(in_.data());
    in_.consume(in_.size());
    const bool binary = ws_.got_binary();
    ++in_flight_;
    // A typed "stop" with nothing of this client's before it still to run goes to the urgent thread, not
    // behind other clients' messages on the shared command threads (two clients starting dictation at
    // once held both for 0.8 s); the next message is read once it is applied (deliver reads again), so
    // the client's order stays.
    if (!binary && in_flight_ == 1 && msg.size() <= 1024) {  // a command's message is small: others are not parsed here
      json m = parse_json_or_discarded(msg);
      if (m.is_object() && m.value("type", json()) == "command" && m.contains("text") && srv_.app.halts(m["text"])) {
        net::post(srv_.urgent, [self = this->shared_from_this(), text = std::move(m["text"])] {
          std::vector<json> out;
          guarded("stream message", [&] { out = {self->command_reply(text)}; });
          self->deliver(std::move(out));
        });
        return;
      }
    }
    // Off the I/O threads, in the order received, on this connection's command strand: typed commands
    // there (one waits for the control loop), dictation (audio and its start and end) passed on to its
    // decoding strand, on the lower-priority decoding threads; a typed command (a "stop") therefore
    // never waits behind the audio still to decode. The replies come back to this connection's strand.
    net::post(work_, [self = this->shared_from_this(), msg = std::move(msg), binary]() mutable {
      std::optional<std::string> audio_event;
      std::vector<json> out;
      guarded("stream message", [&] { out = self->process(msg, binary, audio_event); });
      if (!binary && !audio_event) return self->deliver(std::move(out));
      // The decoding strand gets the recogniser with the message (made here, at audio_start, at the
      // normal priority: the client waits for "audio_ready"); only the command strand changes dictation_.
      net::post(self->decode_, [self, dictation = self->dictation_, msg = std::move(msg), binary, audio_event = std::move(audio_event)] {
        std::vector<json> decoded;
        guarded("dictation", [&] { decoded = decode(dictation.get(), msg, binary, audio_event); });
        self->deliver(std::move(decoded));
      });
    });
    if (in_flight_ < srv_.lim.ws_max_pending) read();  // else: read again once processing caught up
  }

  // Any thread: one client message is done, with these replies.
  void deliver(std::vector<json> out) {
    net::post(ws_.get_executor(), [self = this->shared_from_this(), out = std::move(out)] {
      --self->in_flight_;
      for (const auto& r : out) self->replies_.push_back(make_message(safe_dump(r)));
      self->pump();
      if (self->in_flight_ < self->srv_.lim.ws_max_pending) self->read();
    });
  }

  // A typed command applied, and its reply message.
  json command_reply(const json& text) {
    commanded_ = true;
    const HttpResponse r = srv_.app.command(text);
    return {{"type", "reply"}, {"status", r.status}, {"result", json::parse(r.body, nullptr, false)}};
  }

  // Runs on the command strand (one message at a time, in order): a typed command's replies, or
  // (binary audio, or *audio_event set to "audio_start"/"audio_end") nothing: the decoding strand's.
  std::vector<json> process(const std::string& msg, bool binary, std::optional<std::string>& audio_event) {
    if (binary) return {};
    json reply = {{"type", "reply"}};
    const json m = parse_json_or_discarded(msg);
    const std::string type = m.is_object() && m.contains("type") && m["type"].is_string() ? m["type"].get<std::string>() : "";
    if (type == "audio_start") {
      commanded_ = true;
      if (!dictation_ || dictation_->failed() || !srv_.app.current(*dictation_)) {
        dictation_.reset();  // a failed one's count goes once the decoding strand lets it go
        // Each dictation is a recogniser process of ~90 MB: at most max_dictations at once, counted for
        // as long as the Dictation lives (the decoding strand may hold it a little after this stream).
        if (srv_.dictations.fetch_add(1) >= srv_.lim.max_dictations) {
          --srv_.dictations;
          return {{{"type", "error"},
                   {"error", "busy: " + std::to_string(srv_.lim.max_dictations) + " streams are dictating (the most this server takes at once)"},
                   {"detail", "send {\"type\": \"audio_start\"} again later, or type the command"}}};
        }
        try {
          HttpServer::Impl& srv = srv_;
          dictation_ = std::shared_ptr<Dictation>(srv_.app.dictation(srv_.lim.decode_nice).release(), [&srv](Dictation* d) {
            delete d;
            --srv.dictations;
          });
        } catch (const std::exception& e) {
          --srv_.dictations;
          return {{{"type", "error"}, {"error", std::string("dictation is not available: ") + e.what()}}};
        }
      }
    }
    if (type == "audio_start" || type == "audio_end") {
      audio_event = type;
      return {};
    }
    if (type == "command" && m.contains("text")) return {command_reply(m["text"])};
    reply["status"] = 400;
    const std::string what = !m.is_discarded() ? "unknown message"
                             : json_too_deep(msg) ? "JSON message nested deeper than " + std::to_string(kMaxJsonDepth) + " arrays and objects"
                                                  : "malformed JSON message";
    reply["result"] = {{"error", what},
                       {"detail", "{\"type\": \"command\", \"text\": \"...\"}, {\"type\": \"audio_start\"} or {\"type\": \"audio_end\"}"}};
    return {reply};
  }

  // Runs on the decoding strand: dictation audio (16 kHz mono s16le between {"type": "audio_start"}
  // and {"type": "audio_end"}), or the start or the end. d: the stream's recogniser (null before its
  // first audio_start).
  static std::vector<json> decode(Dictation* d, const std::string& msg, bool binary, const std::optional<std::string>& audio_event) {
    if (!binary) {
      if (*audio_event == "audio_end") return d ? d->finish() : std::vector<json>{};
      return {{{"type", "audio_ready"}, {"rate", kSpeechRate}, {"format", "s16le mono"}}};
    }
    if (!d) return {{{"type", "error"}, {"error", "audio before {\"type\": \"audio_start\"}"}}};
    std::vector<int16_t> pcm(msg.size() / 2);
    for (size_t i = 0; i < pcm.size(); ++i)
      pcm[i] = static_cast<int16_t>(static_cast<uint8_t>(msg[2 * i]) | static_cast<uint8_t>(msg[2 * i + 1]) << 8);
    return d->feed(pcm.data(), pcm.size());
  }

  // Write the next message: this client's own replies first, then what the hub queued for it.
  void pump() {
    if (writing_ || closing_ || !sub_) return;
    Message m;
    if (!replies_.empty()) {
      m = std::move(replies_.front());
      replies_.pop_front();
    } else {
      m = sub_->try_pop();
    }
    if (!m) {
      if (sub_->closed()) {  // too slow for its queue, or the server stops: close, the client reconnects
        closing_ = true;
        ws_.async_close(websocket::close_code::going_away, [self = this->shared_from_this()](beast::error_code) { self->finish(); });
      }
      return;
    }
    writing_ = true;
    // A client that stops taking what it is sent is dropped after write_timeout.
    write_timer_.expires_after(srv_.lim.write_timeout);
    write_timer_.async_wait([weak = this->weak_from_this()](beast::error_code ec) {
      if (ec) return;
      if (auto s = weak.lock()) {
        beast::error_code ignored;
        beast::get_lowest_layer(s->ws_).socket().close(ignored);
      }
    });
    ws_.async_write(net::buffer(*m), [self = this->shared_from_this(), m](beast::error_code ec, size_t) {
      self->writing_ = false;
      self->write_timer_.cancel();
      if (ec) return self->finish();
      self->pump();
    });
  }

  void finish() {
    if (finished_) return;
    finished_ = true;
    closing_ = true;
    if (sub_) {
      sub_->set_notify(nullptr);
      sub_->close();
    }
    write_timer_.cancel();
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
    // A dropped dashboard must not leave the base driving.
    if (commanded_) net::post(srv_.handlers, [&app = srv_.app] { guarded("client gone", [&] { app.commanding_client_gone(); }); });
  }

  HttpServer::Impl& srv_;
  Slot slot_, stream_slot_;
  websocket::stream<Stream> ws_;
  net::steady_timer write_timer_;
  net::strand<net::thread_pool::executor_type> work_;     // typed commands, and the order of every message
  net::strand<net::io_context::executor_type> decode_;    // dictation: on the decoding threads
  beast::flat_buffer in_;
  std::shared_ptr<Subscription> sub_;
  std::deque<Message> replies_;
  size_t in_flight_ = 0;
  bool speech_audio_ = false;  // ?speech=1: the robot's replies as audio too
  bool reading_ = false, writing_ = false, closing_ = false, finished_ = false;
  std::atomic<bool> commanded_{false};          // this client sent commands (typed or dictated)
  std::shared_ptr<Dictation> dictation_;  // made on the first audio_start (work_); used on decode_
};

template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  HttpSession(HttpServer::Impl& srv, Stream stream) : srv_(srv), slot_(srv.connections), stream_(std::move(stream)) {}

  void run() {
    net::dispatch(stream_.get_executor(), [self = this->shared_from_this()] {
      if constexpr (kTls) {  // the TLS handshake first, within the time a request may take to arrive
        beast::get_lowest_layer(self->stream_).expires_after(self->srv_.lim.read_timeout);
        self->stream_.async_handshake(net::ssl::stream_base::server, [self](beast::error_code ec) {
          if (ec) return self->close();  // not TLS, an unknown CA, too slow: nothing to answer
          self->read();
        });
      } else {
        self->read();
      }
    });
  }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(srv_.lim.max_header));
    // The larger limit while the header is read (beast checks a Content-Length against it then); on_header
    // sets the request's own.
    parser_->body_limit(std::max(srv_.lim.max_body, srv_.lim.max_skill_body));
    beast::get_lowest_layer(stream_).expires_after(srv_.lim.read_timeout);
    http::async_read_header(stream_, buf_, *parser_, beast::bind_front_handler(&HttpSession<Stream>::on_header, this->shared_from_this()));
  }

  // The header first: an uploaded skill from who holds the token may be larger than any other body.
  void on_header(beast::error_code ec, size_t n) {
    if (ec) return on_read(ec, n);
    const auto& h = parser_->get();
    const std::string_view target(h.target().data(), h.target().size()), auth(h[http::field::authorization].data(), h[http::field::authorization].size());
    const bool skill = h.method() == http::verb::put && target.rfind("/api/v1/skills/", 0) == 0 && auth.rfind("Bearer ", 0) == 0 &&
                       token_equal(auth.substr(7), srv_.app.token());
    const size_t limit = skill ? srv_.lim.max_skill_body : srv_.lim.max_body;
    if (const auto length = parser_->content_length(); length && *length > limit) return on_read(http::error::body_limit, n);
    // A body is read only for a request that may be served: without the token (or from a Host not
    // served) it is answered now and its body dropped as it comes, never held.
    if (parser_->chunked() || parser_->content_length().value_or(0) > 0) {
      std::optional<HttpResponse> refused;
      try {
        refused = srv_.app.refuse_head(to_request(h));
      } catch (const Error& e) {
        refused = error_response(400, e.what(), e.accepted());
      }
      if (refused) return respond(*refused, h.version() == 10 ? 10 : 11, false, false, true);
    }
    parser_->body_limit(limit);  // a chunked body is counted against it as it comes
    http::async_read(stream_, buf_, *parser_, beast::bind_front_handler(&HttpSession<Stream>::on_read, this->shared_from_this()));
  }

  void on_read(beast::error_code ec, size_t) {
    if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::operation_aborted ||
        ec == http::error::partial_message || ec == net::error::connection_reset || ec == net::error::eof)
      return close();
    if (ec == http::error::body_limit)
      return respond(error_response(413, "request body too large", "at most " + std::to_string(srv_.lim.max_body) + " bytes (an uploaded skill: " +
                                                                   std::to_string(srv_.lim.max_skill_body) + ", with the token in its Authorization header)"), 11, false, false, true);
    if (ec == http::error::header_limit)
      return respond(error_response(431, "request header too large", "at most " + std::to_string(srv_.lim.max_header) + " bytes"), 11, false, false, false);
    if (ec) {
      if (ec.category() != make_error_code(http::error::bad_method).category()) return close();  // a socket error: nobody to answer
      return respond(error_response(400, "malformed HTTP request: " + ec.message(), "HTTP/1.1, RFC 9112"), 11, false, false, true);
    }
    http::request<http::string_body> req = parser_->release();
    if (req.version() != 10 && req.version() != 11)
      return respond(error_response(505, "HTTP version not supported", "HTTP/1.0 or HTTP/1.1"), 11, false, false, true);
    HttpRequest r = to_request(req);  // what App sees, made once
    if (websocket::is_upgrade(req)) {
      if (const auto refused = srv_.app.authorize_stream(r)) return respond(*refused, req.version(), false, false, false);
      bool speech = false;
      try {
        speech = query_param(r.query, "speech").value_or("0") == "1";
      } catch (const Error&) {
      }
      std::make_shared<WsSession<Stream>>(srv_, std::move(slot_), std::move(stream_))->run(std::move(req), speech);
      return;
    }
    const unsigned version = req.version();
    const bool keep_alive = req.keep_alive(), head = req.method() == http::verb::head;
    {
      std::optional<HttpResponse> now;
      guarded("request", [&] { now = srv_.app.handle_now(r); });
      if (now) return respond(*now, version, keep_alive, head, false);  // nothing to wait for: no handler thread
    }
    // A "stop" is never refused as busy and never waits behind the handlers' requests.
    const bool urgent = srv_.app.halts(r);
    if (!urgent && srv_.pending.load() >= srv_.lim.max_pending) {
      ++srv_.refused_busy;
      return respond(error_response(503, "the server is busy", "try again later"), version, keep_alive, head, false);
    }
    ++srv_.pending;
    auto job = [self = this->shared_from_this(), r = std::move(r), version, keep_alive, head] {
      HttpResponse out = error_response(500, "internal error");
      guarded("request", [&] { out = self->srv_.app.handle(r); });
      --self->srv_.pending;
      net::post(self->stream_.get_executor(), [self, out = std::move(out), version, keep_alive, head] {
        self->respond(out, version, keep_alive, head, false);
      });
    };
    if (urgent) net::post(srv_.urgent, std::move(job));
    else net::post(srv_.handlers, std::move(job));
  }

  // linger: after an early error the client may still be sending its body; read and drop it (bounded)
  // so that the client reads the answer instead of a reset.
  void respond(const HttpResponse& out, unsigned version, bool keep_alive, bool head, bool linger) {
    res_ = std::make_shared<http::response<http::string_body>>(make_response(out, version, keep_alive, head));
    beast::get_lowest_layer(stream_).expires_after(srv_.lim.write_timeout);
    http::async_write(stream_, *res_, [self = this->shared_from_this(), keep_alive, linger](beast::error_code ec, size_t) {
      self->res_.reset();
      if (ec) return self->close();
      if (keep_alive) return self->read();
      if (linger) return self->linger();
      self->close();
    });
  }

  void linger() {
    beast::error_code ec;
    beast::get_lowest_layer(stream_).socket().shutdown(tcp::socket::shutdown_send, ec);
    buf_.consume(buf_.size());
    beast::get_lowest_layer(stream_).expires_after(srv_.lim.linger_timeout);
    drain();
  }

  void drain() {
    stream_.async_read_some(net::buffer(sink_), [self = this->shared_from_this()](beast::error_code ec, size_t n) {
      self->lingered_ += n;
      if (ec || self->lingered_ > self->srv_.lim.linger_max) return self->close();
      self->drain();
    });
  }

  void close() {
    beast::error_code ec;
    beast::get_lowest_layer(stream_).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(stream_).socket().close(ec);
  }

  static constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;
  HttpServer::Impl& srv_;
  Slot slot_;
  Stream stream_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<http::response<http::string_body>> res_;
  std::array<char, 16384> sink_{};
  size_t lingered_ = 0;
};

}  // namespace

void HttpServer::Impl::do_accept() {
  acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket sock) { on_accept(ec, std::move(sock)); });
}

void HttpServer::Impl::on_accept(beast::error_code ec, tcp::socket sock) {
  if (stopping) return;
  if (ec) {
    if (ec == net::error::operation_aborted) return;
    // Out of file descriptors (or another transient failure): try again shortly instead of spinning.
    accept_retry.expires_after(std::chrono::milliseconds(50));
    accept_retry.async_wait([this](beast::error_code e) {
      if (!e && !stopping) do_accept();
    });
    return;
  }
  ++accepted;
  peak_since_trim = std::max(peak_since_trim.load(), connections.load() + 1);
  beast::error_code ignored;
  sock.set_option(tcp::no_delay(true), ignored);  // small frames go out at once
  if (connections.load() >= lim.max_connections) {
    ++refused_cap;
    // A plain 503 (TLS: none, the client would not read it); beyond 256 refusals: the socket closes
    // here, unanswered (a flood).
    if (!tls && refusing.load() < 256) std::make_shared<Refusal>(*this, std::move(sock))->run();
  } else if (tls) {
    guarded("accept", [&] {
      using Tls = beast::ssl_stream<beast::tcp_stream>;
      std::make_shared<HttpSession<Tls>>(*this, Tls(beast::tcp_stream(std::move(sock)), *tls))->run();
    });
  } else {
    guarded("accept", [&] { std::make_shared<HttpSession<beast::tcp_stream>>(*this, beast::tcp_stream(std::move(sock)))->run(); });
  }
  do_accept();
}

void HttpServer::Impl::trim_later() {
  trim_timer.expires_after(std::chrono::seconds(2));
  trim_timer.async_wait([this](beast::error_code ec) {
    if (ec || stopping) return;
    const size_t now = connections.load();
    if (peak_since_trim.load() >= now + 64) {
      peak_since_trim = now;
      trim_rounds = 4;
    }
    if (trim_rounds > 0) {
      --trim_rounds;
      net::post(handlers, [] { release_free_memory(); });
    }
    trim_later();
  });
}

HttpServer::HttpServer(App& app, const std::string& bind, unsigned short port, ServerLimits limits, TlsFiles tls)
    : impl_(std::make_shared<Impl>(app, limits)) {
  if (tls.cert.empty() != tls.key.empty()) throw Error("TLS needs both a certificate and its key", "--tls-cert FILE.pem --tls-key KEY.pem");
  if (!tls.cert.empty()) {
    auto ctx = std::make_unique<net::ssl::context>(net::ssl::context::tls_server);
    ctx->set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 | net::ssl::context::no_sslv3 |
                     net::ssl::context::no_tlsv1 | net::ssl::context::no_tlsv1_1 | net::ssl::context::single_dh_use);
    beast::error_code e;
    ctx->use_certificate_chain_file(tls.cert, e);
    if (e) throw Error("cannot use the TLS certificate '" + tls.cert + "': " + e.message(), "a PEM certificate (chain) file");
    ctx->use_private_key_file(tls.key, net::ssl::context::pem, e);
    // OpenSSL compares the key with the certificate as it loads it ("key values mismatch").
    if (e && ERR_GET_REASON(static_cast<unsigned long>(e.value())) != X509_R_KEY_VALUES_MISMATCH)
      throw Error("cannot use the TLS key '" + tls.key + "': " + e.message(), "the certificate's private key, PEM, not encrypted");
    if (e || SSL_CTX_check_private_key(ctx->native_handle()) != 1)
      throw Error("the TLS key '" + tls.key + "' does not belong to the certificate '" + tls.cert + "'", "the key the certificate was made for");
    impl_->tls = std::move(ctx);
  }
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

unsigned short HttpServer::port() const {
  beast::error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

const ServerLimits& HttpServer::limits() const { return impl_->lim; }

bool HttpServer::tls() const { return impl_->tls != nullptr; }

json HttpServer::stats() const {
  return {{"connections", impl_->connections.load()}, {"streams", impl_->streams.load()}, {"pending", impl_->pending.load()},
          {"dictations", impl_->dictations.load()},
          {"refused_at_cap", impl_->refused_cap.load()}, {"refused_busy", impl_->refused_busy.load()}, {"accepted", impl_->accepted.load()}};
}

void HttpServer::start() {
  Impl& s = *impl_;
  net::dispatch(s.acceptor.get_executor(), [&s] {
    s.do_accept();
    s.trim_later();
  });
  for (int i = 0; i < std::max(1, s.lim.io_threads); ++i)
    s.io.emplace_back([&s] { serve(s.ioc, "I/O"); });
}

void HttpServer::stop() {
  Impl& s = *impl_;
  {
    std::lock_guard<std::mutex> lock(s.mu);
    if (s.stopped) return;
    s.stopped = true;
  }
  s.stopping = true;
  net::post(s.acceptor.get_executor(), [&s] {
    beast::error_code ec;
    s.acceptor.close(ec);
    s.accept_retry.cancel();
    s.trim_timer.cancel();
  });
  s.ioc.stop();
  for (auto& t : s.io)
    if (t.joinable()) t.join();
  // Handlers still running finish (they answer into the stopped context, which drops the answers).
  s.handlers.join();
  s.urgent.join();
  s.stream_work.join();
  s.decode.join();
  beast::error_code ec;
  s.acceptor.close(ec);
}

}  // namespace lfd::server
