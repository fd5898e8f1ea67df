#include "io/json_text.h"

#include <algorithm>

namespace skelpipe::io {

using nlohmann::json;

std::optional<JsonDepthExcess> find_json_depth_excess(std::string_view text, std::size_t max_depth) {
  std::optional<JsonDepthExcess> excess;
  std::size_t depth = 0, line = 1, line_start = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '\n') {
      ++line;
      line_start = i + 1;
    }
    if (in_string) {
      if (ch == '\\') ++i;  // the escaped character, whatever it is, cannot end the string
      else if (ch == '"') in_string = false;
      continue;
    }
    if (ch == '"') {
      in_string = true;
    } else if (ch == '[' || ch == '{') {
      if (++depth > max_depth && !excess) excess = JsonDepthExcess{0, line, i - line_start + 1};
      if (excess) excess->depth = std::max(excess->depth, depth);
    } else if ((ch == ']' || ch == '}') && depth > 0) {
      --depth;  // a stray closer is the parser's to report
    }
  }
  return excess;
}

std::string json_error_text(std::string_view text, std::size_t byte, std::string_view what) {
  if (what.rfind("[json.exception.", 0) == 0) what.remove_prefix(std::min(what.size(), what.find(']') + 1));
  while (!what.empty() && what.front() == ' ') what.remove_prefix(1);
  if (what.rfind("parse error", 0) == 0) {
    const std::size_t colon = what.find(": ");
    what.remove_prefix(colon == std::string_view::npos ? what.size() : colon + 2);
  }
  if (byte == 0) return std::string(what);
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column) + ": " + std::string(what);
}

Result<json> parse_json(std::string_view text) {
  if (text.empty()) return fail("empty file (expected glTF JSON or GLB)").with_code("INVALID_JSON");
  if (text.rfind("\xEF\xBB\xBF", 0) == 0)
    return fail("invalid JSON: line 1, column 1: a UTF-8 byte order mark; glTF JSON is UTF-8 without one")
        .with_code("INVALID_JSON");
  if (auto deep = find_json_depth_excess(text))
    return fail("invalid JSON: line ", deep->line, ", column ", deep->column, ": arrays and objects nested ",
                deep->depth, " deep; skelpipe reads at most ", kMaxJsonDepth, " levels")
        .with_code("INVALID_JSON");
  try {
    json doc = json::parse(text.begin(), text.end());
    if (!doc.is_object())
      return fail("the JSON top level is of type ", doc.type_name(), ", expected an object").with_code("TYPE_MISMATCH");
    return doc;
  } catch (const json::parse_error& e) {
    return fail("invalid JSON: ", json_error_text(text, e.byte, e.what())).with_code("INVALID_JSON");
  } catch (const json::exception& e) {
    // Only parse errors carry a position; a number too large names its literal ("number overflow
    // parsing '1e400'"), found in the text for the position.
    std::string_view what = e.what();
    std::size_t byte = 0;
    if (auto open = what.find(" '"); open != std::string_view::npos && what.back() == '\'') {
      const std::size_t at = text.find(what.substr(open + 2, what.size() - open - 3));
      if (at != std::string_view::npos) byte = at + 1;
    }
    return fail("invalid JSON: ", json_error_text(text, byte, what)).with_code("INVALID_JSON");
  }
}

}  // namespace skelpipe::io
