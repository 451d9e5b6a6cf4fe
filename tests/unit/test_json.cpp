// The nesting bound of JSON read from outside (lfd/json.hpp): exact offsets, brackets inside strings,
// and what a document one level too deep gets.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "lfd/error.hpp"
#include "lfd/json.hpp"

using namespace lfd;

TEST(Json, TheFirstBracketTooDeepIsFound) {
  EXPECT_FALSE(json_too_deep("", 0));
  EXPECT_FALSE(json_too_deep("1", 0));
  EXPECT_EQ(json_too_deep("[1]", 0), 0u);
  EXPECT_FALSE(json_too_deep("[1]", 1));
  EXPECT_EQ(json_too_deep("[[1], {\"a\": [2]}]", 2), 12u);  // the '[' of [2], the third level
  EXPECT_FALSE(json_too_deep("[[1], {\"a\": [2]}]", 3));
  // Siblings do not add up: depth, not count.
  EXPECT_FALSE(json_too_deep("[[],[],[],[],[]]", 2));
  // Brackets in strings, escaped quotes and backslashes do not count.
  EXPECT_FALSE(json_too_deep(R"({"a": "[[[[{{{{", "b": "\"[[[[", "c": "\\", "d": []})", 2));
  EXPECT_EQ(json_too_deep(R"({"c": "\\", "d": [[]]})", 2), 18u);
  // Unbalanced closers (malformed: the parser's to refuse) do not make room for more.
  EXPECT_EQ(json_too_deep("]]]][[", 1), 5u);
}

TEST(Json, DeeperThanTheBoundIsRefusedBeforeParsing) {
  const auto nested = [](std::size_t n) { return std::string(n, '[') + std::string(n, ']'); };
  EXPECT_EQ(parse_json(nested(kMaxJsonDepth)).size(), 1u);
  try {
    (void)parse_json(nested(kMaxJsonDepth + 1));
    FAIL() << "parsed";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "JSON nested deeper than 64 arrays and objects (at byte 64)");
    EXPECT_EQ(e.accepted(), "JSON of at most 64 levels");
  }
  // A million levels, the body that overflowed a server thread's stack, and unterminated.
  EXPECT_THROW((void)parse_json(std::string(1000000, '[')), Error);
  EXPECT_TRUE(parse_json_or_discarded(nested(kMaxJsonDepth + 1)).is_discarded());
  EXPECT_EQ(parse_json_or_discarded(nested(kMaxJsonDepth)), parse_json(nested(kMaxJsonDepth)));
  // Malformed text is still json::parse's error; or a discarded value.
  EXPECT_THROW((void)parse_json("{ not json"), nlohmann::json::parse_error);
  EXPECT_TRUE(parse_json_or_discarded("{ not json").is_discarded());
  std::istringstream file("{\"a\": [1, 2]}"), deep(nested(100));
  EXPECT_EQ(parse_json(file)["a"][1], 2);
  EXPECT_THROW((void)parse_json(deep), Error);
}
