// The checks on the glTF JSON that run before tinygltf sees it: the document's shape, the schema
// (as far as tinygltf reads it), buffers, bufferViews and accessors, and what else tinygltf would
// refuse. They exist so that every problem is an Error or DocumentIssue under the Khronos
// validator's code and JSON path, and so that no declared size is allocated before the bytes
// behind it are known to exist; tinygltf's own messages name neither object nor property.
// They take the document parse_json() made (the top level is an object), in the order
// open_document() runs them: integral_floats_to_integers(), check_document_shape(),
// check_schema(), then, when check_schema() found nothing, check_buffers() and
// check_views_and_accessors(), then, when none of those is blocking, check_tinygltf_requirements().
// Each later check assumes what the earlier ones made sure of (the schema's types, say). Private
// to io/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/glb_container.h"
#include "io/source_document.h"
#include "skelpipe/error.h"

namespace skelpipe::io {

// JSON does not tell 1.0 from 1, and glTF readers take an integer written as 1.0 (the Khronos
// validator does); tinygltf does not (it refuses, or silently skips, such an index). Integral
// numbers written with a fraction or exponent become integers here, once, everywhere but in
// `extras` (application data, kept as written). True when some number changed.
bool integral_floats_to_integers(nlohmann::json& doc);

// The asset object and its version, checked before anything reads the file (the rest of the
// schema is check_schema()'s). Each error carries the Khronos validator's code, and its message
// starts with the validator's JSON path: validate files it there.
// (parse_json() has made sure that the top level is an object.)
Status check_document_shape(const nlohmann::json& doc);

// Walks `doc` with the glTF 2.0 JSON schema (as far as tinygltf reads it; the table and what it
// refuses are described in json_prechecks.cc) and appends each member of the wrong type, length
// or index range to `out`, with the validator's code and path. The other checks assume the
// schema's types: run them only when this found nothing.
void check_schema(const nlohmann::json& doc, DocumentIssues& out);

// Buffers are checked here, before tinygltf reads them, so each problem names the buffer and no
// declared size is ever allocated before the bytes behind it are known to exist. Returns each
// buffer's declared byteLength (0 where it has none). `c` is the file's container, `base_dir`
// the folder external buffers resolve against.
std::vector<std::uint64_t> check_buffers(const nlohmann::json& doc, const Container& c,
                                         const std::filesystem::path& base_dir, DocumentIssues& out);

// The bufferViews and accessors, checked on the JSON before tinygltf parses them, every problem
// under the Khronos validator's code and JSON path (buffer_view.dart and accessor.dart of
// glTF-Validator), in its order: the schema first (UNDEFINED_PROPERTY, TYPE_MISMATCH,
// VALUE_NOT_IN_RANGE...), then each object against what it refers to (bounds against the
// declared byteLength, alignment, strides). `buffer_lengths` are the buffers' declared lengths
// (check_buffers() has checked them).
// Accessors whose type or componentType (or sparse indices' componentType) glTF does not define
// are not refused: they go to `unusable`, their issue is not blocking.
void check_views_and_accessors(const nlohmann::json& doc, const std::vector<std::uint64_t>& buffer_lengths,
                               DocumentIssues& out, std::vector<std::size_t>& unusable);

// What else tinygltf refuses a file for, checked here so that the error names the object and
// property (tinygltf's text names neither: "'attributes' property is missing in Primitive.").
// Run after check_schema() and check_views_and_accessors() found nothing.
Status check_tinygltf_requirements(const nlohmann::json& doc);

// True when `v` is a non-negative JSON integer (an index, as the schema has it).
bool is_index(const nlohmann::json& v);

// "nodes[3]": the JSON path of element `i` of the top-level array `array`.
std::string index_path(const char* array, std::size_t i);

}  // namespace skelpipe::io
