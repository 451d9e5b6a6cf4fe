#pragma once
// JSON text from outside (request bodies, stream messages, files in the data directory, ROS topics,
// config and study files) parsed with a bound on its nesting. nlohmann::json parses and destroys a value
// of any depth without recursion, but copying, comparing and writing one recurse once per level of
// arrays and objects: a 1 MiB request body of "[" (a million levels) overflowed a server thread's stack
// when the handler copied the value (2026-12-25). Every document this project reads nests fewer than 10
// levels.
#include <cstddef>
#include <istream>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

namespace lfd {

/// The deepest nesting of arrays and objects that parse_json accepts.
inline constexpr std::size_t kMaxJsonDepth = 64;

/// The offset of the first '[' or '{' of `text` that opens a level deeper than `max_depth` (brackets in
/// strings do not count), or nullopt. Malformed text is left to the parser: this only counts.
[[nodiscard]] std::optional<std::size_t> json_too_deep(std::string_view text, std::size_t max_depth = kMaxJsonDepth);

/// nlohmann::json::parse(text), but text nested deeper than kMaxJsonDepth throws lfd::Error (saying
/// where and what is accepted) before it is parsed. Malformed text throws nlohmann's parse_error, as
/// json::parse does, numbers out of range its out_of_range.
[[nodiscard]] nlohmann::json parse_json(std::string_view text);

/// The same for a whole stream (a file).
[[nodiscard]] nlohmann::json parse_json(std::istream& in);

/// json::parse(text, nullptr, false): malformed or too deeply nested text gives a discarded value.
[[nodiscard]] nlohmann::json parse_json_or_discarded(std::string_view text);
[[nodiscard]] nlohmann::json parse_json_or_discarded(std::istream& in);

}  // namespace lfd
