#pragma once
// HTTP on one port with Boost.Beast: every connection is served on its own thread (keep-alive), the
// request body is limited (413 beyond it), and each request is routed by App::handle.
#include <chrono>
#include <memory>
#include <string>

#include "lfd/server/app.hpp"

namespace lfd::server {

class HttpServer {
 public:
  /// Binds at once (port 0: a free port); throws lfd::Error when the address cannot be bound.
  /// idle_timeout: an HTTP connection without a complete request for that long is closed (streams are exempt).
  HttpServer(App& app, const std::string& bind, unsigned short port,
             std::chrono::milliseconds idle_timeout = std::chrono::seconds(30));
  ~HttpServer();
  [[nodiscard]] unsigned short port() const;
  /// Accept in a background thread until stop().
  void start();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lfd::server
