#include "lfd/json.hpp"

#include <iterator>
#include <string>

#include "lfd/error.hpp"

namespace lfd {

std::optional<std::size_t> json_too_deep(std::string_view text, std::size_t max_depth) {
  std::size_t depth = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) return i;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return std::nullopt;
}

nlohmann::json parse_json(std::string_view text) {
  if (const auto at = json_too_deep(text))
    throw Error("JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " arrays and objects (at byte " + std::to_string(*at) + ")",
                "JSON of at most " + std::to_string(kMaxJsonDepth) + " levels");
  return nlohmann::json::parse(text);
}

namespace {
std::string read_all(std::istream& in) { return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()}; }
}  // namespace

nlohmann::json parse_json(std::istream& in) { return parse_json(read_all(in)); }

nlohmann::json parse_json_or_discarded(std::string_view text) {
  if (json_too_deep(text)) return nlohmann::json(nlohmann::json::value_t::discarded);
  return nlohmann::json::parse(text, nullptr, false);
}

nlohmann::json parse_json_or_discarded(std::istream& in) { return parse_json_or_discarded(read_all(in)); }

}  // namespace lfd
