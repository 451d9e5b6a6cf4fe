// The HTTP request parser as the server uses it: Beast's request_parser with the server's header and
// body limits, then the request as App sees it (target split, headers) and the checks on it (Host,
// Origin, query parameters, percent-decoding).
#include <cstddef>
#include <cstdint>
#include <string>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "lfd/error.hpp"
#include "lfd/server/guard.hpp"
#include "lfd/server/http.hpp"

namespace http = boost::beast::http;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const lfd::server::ServerLimits lim;
  http::request_parser<http::string_body> p;
  p.header_limit(static_cast<std::uint32_t>(lim.max_header));
  p.body_limit(lim.max_body);
  p.eager(true);
  boost::beast::error_code ec;
  p.put(boost::asio::buffer(data, size), ec);
  if (ec || !p.is_header_done()) return 0;
  const auto& req = p.get();
  const std::string target(req.target());
  const auto q = target.find('?');
  const std::string query = q == std::string::npos ? "" : target.substr(q + 1);
  (void)lfd::server::host_allowed(std::string(req[http::field::host]), {"lab-pc"});
  (void)lfd::server::origin_allowed(std::string(req[http::field::origin]), {"lab-pc"});
  for (const char* key : {"token", "since", "task_space", "points", "speech"}) {
    try {
      (void)lfd::server::query_param(query, key);
    } catch (const lfd::Error&) {
    }
  }
  (void)lfd::server::percent_decode(target);
  (void)lfd::server::valid_utf8(req.body());
  (void)lfd::server::safe_dump(nlohmann::json{{"error", target}, {"detail", req.body()}});
  return 0;
}
