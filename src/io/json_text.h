// The glTF JSON text, checked before any recursive code sees it. Private to io/, like
// source_document.h: every place skelpipe parses glTF JSON (the reader, asset_files) calls
// parse_json().
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "skelpipe/error.h"

namespace skelpipe::io {

// The deepest nesting of arrays and objects skelpipe reads: the top-level object is level 1.
// nlohmann's DOM is copied, compared and written by recursion (and tinygltf walks it the same
// way), one stack frame or more per level, so a text nested ~100,000 deep ([[[[...) overflowed the
// stack of every verb. glTF itself needs about 8 levels (root, meshes, primitive, targets,
// extensions, extension object, a few levels inside it); what goes deeper is application data in
// `extras`. 128 leaves that 120 levels, and is the limit serde_json (and so the Rust gltf crate)
// applies by default. The files of ../shared/corpus (sample models of many exporters, extensions
// included) and the Khronos validator's test files nest at most 8 deep. A frame per level costs
// under 1 KB even in a sanitizer build, so 128 levels are far from any stack's end.
constexpr std::size_t kMaxJsonDepth = 128;

// Where the nesting of `text` first goes past `max_depth`, or none.
struct JsonDepthExcess {
  std::size_t depth = 0;             // the deepest nesting in the whole text
  std::size_t line = 0, column = 0;  // 1-based (column in bytes) of the bracket past `max_depth`
};
// One linear pass, no recursion and no allocation: counts `[` and `{` outside strings (escapes
// inside strings respected), so it holds for any text, valid JSON or not. nullopt when the text
// never goes deeper than `max_depth`.
std::optional<JsonDepthExcess> find_json_depth_excess(std::string_view text,
                                                      std::size_t max_depth = kMaxJsonDepth);

// nlohmann's message without its own prefixes: "[json.exception.parse_error.101] parse error at
// line 3, column 7: syntax error ..." becomes "line 3, column 7: syntax error ...". The position
// is counted here from `byte` (1-based, the last byte read; 0 when there is none), so it is the
// same whatever nlohmann's version says.
std::string json_error_text(std::string_view text, std::size_t byte, std::string_view what);

// Parses glTF JSON text. Errors (code INVALID_JSON, the Khronos validator's): an empty text, a
// UTF-8 byte order mark (the glTF 2.0 specification requires UTF-8 without BOM; nlohmann would
// skip it), nesting deeper than kMaxJsonDepth ("invalid JSON: line L, column C: arrays and
// objects nested D deep, ..."), invalid syntax ("invalid JSON: line L, column C: ..."). A top
// level that is not an object is TYPE_MISMATCH. Never throws.
Result<nlohmann::json> parse_json(std::string_view text);

}  // namespace skelpipe::io
