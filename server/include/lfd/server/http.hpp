#pragma once
// HTTP and WebSocket (or, with a certificate, HTTPS and WSS: OpenSSL through Asio) on one port with Boost.Beast's asynchronous model: a fixed pool of I/O threads
// runs every connection (no thread per connection), and route handlers, which may wait for the control
// loop, run on a fixed pool of handler threads. Every resource is bounded by ServerLimits: connections
// (503 beyond the cap), requests waiting for a handler (503), header and body sizes (431, 413), the time
// a request may take to arrive, the time a response or a stream frame may take to be taken by the
// client, WebSocket message size and idleness. Requests are routed by App::handle, stream upgrades
// checked by App::authorize_stream.
#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "lfd/server/app.hpp"

namespace lfd::server {

/// Every limit of the transport, in one place (README "Limits").
struct ServerLimits {
  int io_threads = 2;                  // threads running all connections' I/O
  int handler_threads = 4;             // threads running REST handlers (they may wait for the loop)
  int stream_threads = 2;              // threads running stream commands (typed; they may wait for the loop)
  int decode_threads = 2;              // threads decoding dictation audio, ...
  int decode_nice = 5;                 // ... at this nice value: under overload (many dictations at once) the
                                       // decoding falls behind, not the I/O, the handlers or the control loop
  size_t max_dictations = 16;          // streams dictating at once, each with a recogniser process of ~90 MB
                                       // (1.4 GB at most); beyond: audio_start is refused as busy
  size_t max_connections = 4096;       // open connections (HTTP and streams); beyond: 503 and close
  size_t max_pending = 256;            // requests queued for a handler; beyond: 503
  size_t max_header = 16 * 1024;       // bytes of request line and headers; beyond: 431
  size_t max_body = 1 << 20;           // bytes of a request body; beyond: 413 (the rest is read and dropped)
  size_t max_skill_body = 64 << 20;    // ... of an uploaded skill (PUT /api/v1/skills/NAME) that carries the token
                                       // in its Authorization header: a skill with its ProMPs is several MB
  std::chrono::milliseconds read_timeout{15000};   // the next request (header and body) must arrive within it,
                                                   // counted from when the server waits for it (keep-alive too)
  std::chrono::milliseconds write_timeout{10000};  // a response or one stream message must be taken within it
  std::chrono::milliseconds linger_timeout{5000};  // after an early 413: reading the rest of the body
  size_t linger_max = 64 << 20;                    // bytes read and dropped after an early 413 at most
  size_t ws_max_message = 1 << 20;                 // bytes of one client WebSocket message (read_message_max)
  std::chrono::milliseconds ws_idle_timeout{60000};  // a stream with no data from the client for this long is
                                                     // closed; it is pinged at half of it
  size_t ws_max_pending = 64;                      // client messages queued for processing; beyond: not read until drained
  [[nodiscard]] nlohmann::json to_json() const;
};

/// A certificate (chain) and its private key, PEM files: HTTPS and WSS instead of HTTP and WS. Empty: plain.
struct TlsFiles {
  std::string cert, key;
};

class HttpServer {
 public:
  /// Binds at once (port 0: a free port); throws lfd::Error when the address cannot be bound or the
  /// TLS files cannot be used (unreadable, not PEM, a key that is not the certificate's).
  HttpServer(App& app, const std::string& bind, unsigned short port, ServerLimits limits = {}, TlsFiles tls = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;
  [[nodiscard]] unsigned short port() const;
  [[nodiscard]] const ServerLimits& limits() const;
  /// Whether it serves HTTPS and WSS.
  [[nodiscard]] bool tls() const;
  /// Counters for tests and benchmarks: open connections, streams, requests waiting for a handler,
  /// connections refused at the cap, requests refused for a full queue.
  [[nodiscard]] nlohmann::json stats() const;
  /// Serve in the background until stop().
  void start();
  /// Stop accepting, close every connection, wait for running handlers (idempotent).
  void stop();

  struct Impl;  // the transport's state (server/src/http.cpp); public only for the sessions there

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace lfd::server
