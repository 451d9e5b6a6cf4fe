#pragma once
// The server's checks of what a client sends, as pure functions (tested without sockets): the access
// token (compared in constant time), the Host and Origin headers (against DNS rebinding and cross-site
// pages), percent-decoding, containment of a static file in the web root, and JSON text that can always
// be written (invalid UTF-8 replaced, never a throw).
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace lfd::server {

/// a == b, in time that depends only on the lengths.
[[nodiscard]] bool token_equal(std::string_view a, std::string_view b);

/// The host name of a Host header or of an Origin's authority ("name:port", "[v6]:port"), lower case;
/// empty when it is malformed.
[[nodiscard]] std::string host_name(std::string_view authority);

/// Whether a request's Host may be served: an IP literal (a DNS-rebinding page names a host name, not
/// an address), "localhost", or one of `allowed` (--allow-host, case-insensitive). An empty Host
/// (HTTP/1.0) is allowed.
[[nodiscard]] bool host_allowed(std::string_view host_header, const std::vector<std::string>& allowed);

/// Whether a WebSocket's Origin may open the stream: none (not a browser), or an http(s) origin whose
/// host passes host_allowed.
[[nodiscard]] bool origin_allowed(std::string_view origin, const std::vector<std::string>& allowed);

/// %XX-decoding of a query value ('+' is a space); nullopt for a malformed escape.
[[nodiscard]] std::optional<std::string> percent_decode(std::string_view s);

/// The value of `key` in a query string, decoded; nullopt when absent; throws lfd::Error (400) for a
/// malformed escape.
[[nodiscard]] std::optional<std::string> query_param(std::string_view query, std::string_view key);

/// Whether `file` lies inside `root`, by canonical path components (not string prefixes).
[[nodiscard]] bool contained(const std::filesystem::path& root, const std::filesystem::path& file);

/// JSON text that never throws: invalid UTF-8 in any string is replaced by U+FFFD.
[[nodiscard]] std::string safe_dump(const nlohmann::json& j);

/// Whether s is valid UTF-8.
[[nodiscard]] bool valid_utf8(std::string_view s);

}  // namespace lfd::server
