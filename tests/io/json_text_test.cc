// The JSON text checks that run before nlohmann (and anything recursive) sees a glTF document:
// the nesting bound, the byte order mark, empty text, syntax errors with their position.
#include "io/json_text.h"

#include <gtest/gtest.h>

#include <string>

namespace skelpipe::io {
namespace {

std::string nested(std::size_t depth, const std::string& inner = "") {
  return std::string(depth, '[') + inner + std::string(depth, ']');
}

TEST(JsonDepth, AcceptsNestingUpToTheLimit) {
  EXPECT_FALSE(find_json_depth_excess(nested(kMaxJsonDepth)).has_value());
  EXPECT_FALSE(find_json_depth_excess("{\"a\": " + nested(kMaxJsonDepth - 1) + "}").has_value());
  EXPECT_FALSE(find_json_depth_excess("").has_value());
}

TEST(JsonDepth, FindsTheFirstBracketPastTheLimitAndTheDeepestLevel) {
  auto excess = find_json_depth_excess(nested(1000));
  ASSERT_TRUE(excess.has_value());
  EXPECT_EQ(excess->depth, 1000u);
  EXPECT_EQ(excess->line, 1u);
  EXPECT_EQ(excess->column, kMaxJsonDepth + 1);
}

TEST(JsonDepth, CountsLinesAndColumnsOfTheText) {
  const std::string text = "{\n  \"extras\":\n    " + nested(200) + "\n}";
  auto excess = find_json_depth_excess(text);
  ASSERT_TRUE(excess.has_value());
  EXPECT_EQ(excess->depth, 201u);
  EXPECT_EQ(excess->line, 3u);
  EXPECT_EQ(excess->column, 4 + kMaxJsonDepth);  // 4 spaces, then 127 brackets at levels 2..128
}

TEST(JsonDepth, CountsObjectsAndArraysAlike) {
  std::string text;
  for (int i = 0; i < 100; ++i) text += "{\"a\":[";
  auto excess = find_json_depth_excess(text);  // unterminated: the scan does not need valid JSON
  ASSERT_TRUE(excess.has_value());
  EXPECT_EQ(excess->depth, 200u);
}

TEST(JsonDepth, IgnoresBracketsInsideStrings) {
  const std::string brackets(10000, '[');
  EXPECT_FALSE(find_json_depth_excess("{\"name\": \"" + brackets + "\"}").has_value());
  // An escaped quote does not end the string; an escaped backslash before the quote does.
  EXPECT_FALSE(find_json_depth_excess("{\"a\": \"x\\\"" + brackets + "\"}").has_value());
  EXPECT_TRUE(find_json_depth_excess("{\"a\": \"x\\\\\"" + brackets + "\"}").has_value());
}

TEST(JsonDepth, LetsStrayClosersThrough) {
  // More closers than openers is a syntax error for the parser to report; it never lowers the
  // count below zero, so it cannot hide a deep run after it.
  EXPECT_FALSE(find_json_depth_excess("]]]]").has_value());
  EXPECT_TRUE(find_json_depth_excess("]]]]" + nested(kMaxJsonDepth + 1)).has_value());
}

TEST(ParseJson, RefusesDeepNestingWithDepthAndPosition) {
  auto doc = parse_json("{\"extras\": " + nested(100000) + "}");
  ASSERT_FALSE(doc);
  EXPECT_EQ(doc.error().code(), "INVALID_JSON");
  EXPECT_EQ(doc.error().message(),
            "invalid JSON: line 1, column 139: arrays and objects nested 100001 deep; skelpipe reads at most 128 "
            "levels");
}

TEST(ParseJson, ReadsADocumentAtTheLimit) {
  auto doc = parse_json("{\"extras\": " + nested(kMaxJsonDepth - 1) + "}");
  ASSERT_TRUE(doc) << doc.error().message();
  EXPECT_TRUE(doc->is_object());
}

TEST(ParseJson, RefusesAByteOrderMark) {
  auto doc = parse_json("\xEF\xBB\xBF{\"asset\": {\"version\": \"2.0\"}}");
  ASSERT_FALSE(doc);
  EXPECT_EQ(doc.error().code(), "INVALID_JSON");
  EXPECT_NE(doc.error().message().find("byte order mark"), std::string::npos) << doc.error().message();
}

TEST(ParseJson, RefusesEmptyTextAndInvalidSyntax) {
  auto empty = parse_json("");
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code(), "INVALID_JSON");
  auto blank = parse_json("   \n");
  ASSERT_FALSE(blank);
  EXPECT_EQ(blank.error().code(), "INVALID_JSON");
  auto bad = parse_json("{\n  \"a\": ]\n}");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code(), "INVALID_JSON");
  EXPECT_EQ(bad.error().message().rfind("invalid JSON: line 2, column 8: ", 0), 0u) << bad.error().message();
}

TEST(ParseJson, RefusesATopLevelThatIsNotAnObject) {
  auto doc = parse_json("[{\"asset\": {\"version\": \"2.0\"}}]");
  ASSERT_FALSE(doc);
  EXPECT_EQ(doc.error().code(), "TYPE_MISMATCH");
}

}  // namespace
}  // namespace skelpipe::io
