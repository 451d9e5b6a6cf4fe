#include "lfd/server/guard.hpp"

#include <algorithm>
#include <cctype>

#include <boost/asio/ip/address.hpp>

#include "lfd/error.hpp"

namespace lfd::server {

bool token_equal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

std::string host_name(std::string_view authority) {
  std::string h;
  if (!authority.empty() && authority.front() == '[') {
    const auto close = authority.find(']');
    if (close == std::string_view::npos) return "";
    h = std::string(authority.substr(1, close - 1));
    const std::string_view rest = authority.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') return "";
  } else {
    const auto colon = authority.find(':');
    h = std::string(authority.substr(0, colon));
  }
  for (char& c : h) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (h.empty() || std::any_of(h.begin(), h.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)) || c == '/' || c == '@'; }))
    return "";
  return h;
}

bool host_allowed(std::string_view host_header, const std::vector<std::string>& allowed) {
  if (host_header.empty()) return true;
  const std::string h = host_name(host_header);
  if (h.empty()) return false;
  boost::system::error_code ec;
  (void)boost::asio::ip::make_address(h, ec);
  if (!ec) return true;  // an IP literal
  if (h == "localhost") return true;
  return std::any_of(allowed.begin(), allowed.end(), [&](const std::string& a) {
    std::string l = a;
    for (char& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return l == h;
  });
}

bool origin_allowed(std::string_view origin, const std::vector<std::string>& allowed) {
  if (origin.empty()) return true;
  for (std::string_view scheme : {"http://", "https://"})
    if (origin.substr(0, scheme.size()) == scheme) {
      const std::string_view authority = origin.substr(scheme.size());
      if (authority.find('/') != std::string_view::npos) return false;
      return host_allowed(authority, allowed);
    }
  return false;  // "null", file://, other schemes
}

std::optional<std::string> percent_decode(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int a = hex(s[i + 1]), b = hex(s[i + 2]);
      if (a < 0 || b < 0) return std::nullopt;
      out += static_cast<char>(a * 16 + b);
      i += 2;
    } else {
      out += s[i] == '+' ? ' ' : s[i];
    }
  }
  return out;
}

std::optional<std::string> query_param(std::string_view query, std::string_view key) {
  size_t pos = 0;
  while (pos <= query.size()) {
    const size_t amp = std::min(query.find('&', pos), query.size());
    const std::string_view kv = query.substr(pos, amp - pos);
    const size_t eq = kv.find('=');
    if (kv.substr(0, eq) == key) {
      const auto v = percent_decode(eq == std::string_view::npos ? std::string_view() : kv.substr(eq + 1));
      if (!v) throw Error("malformed percent-encoding in the query parameter '" + std::string(key) + "'", "%XX with two hex digits");
      return v;
    }
    pos = amp + 1;
  }
  return std::nullopt;
}

bool contained(const std::filesystem::path& root, const std::filesystem::path& file) {
  std::error_code ec;
  const auto r = std::filesystem::weakly_canonical(root, ec);
  if (ec) return false;
  const auto f = std::filesystem::weakly_canonical(file, ec);
  if (ec) return false;
  // Compare components; a trailing empty component of the root ("/x/lfd/") matches nothing.
  auto rb = r.begin(), re = r.end();
  std::vector<std::filesystem::path> rc;
  for (auto it = rb; it != re; ++it)
    if (!it->empty()) rc.push_back(*it);
  std::vector<std::filesystem::path> fc;
  for (const auto& c : f)
    if (!c.empty()) fc.push_back(c);
  if (fc.size() < rc.size()) return false;
  return std::equal(rc.begin(), rc.end(), fc.begin());
}

std::string safe_dump(const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

bool valid_utf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    int n = 0;
    uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      n = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      n = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      n = 3;
      cp = c & 0x07;
    } else {
      return false;
    }
    if (i + n >= s.size()) return false;
    for (int k = 1; k <= n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      cp = cp << 6 | (d & 0x3F);
    }
    if ((n == 1 && cp < 0x80) || (n == 2 && cp < 0x800) || (n == 3 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF))
      return false;
    i += n + 1;
  }
  return true;
}

}  // namespace lfd::server
