// The tinygltf hand-off: the only place tinygltf parses a glTF document, into the typed
// tinygltf::Model that SourceDocument keeps beside the JSON. tinygltf is handed what it can take
// without copying or refusing: the JSON text (a GLB's JSON chunk as text, never the container),
// or a stand-in of it when the JSON differs from the file's (integral floats renumbered, buffers
// that cannot be read as they stand, accessors of types glTF does not define), and never the
// GLB's BIN chunk, which the reader decodes in place. Images are not decoded.
// Assumes a document that the checks of io/json_prechecks.h accepted (no blocking issue, and
// check_tinygltf_requirements() found nothing): it is what makes tinygltf's own refusals rare
// and its messages (which name no object) a last resort. Private to io/.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "io/glb_container.h"
#include "skelpipe/error.h"

namespace skelpipe::io {

// The buffers of `doc` whose data is unknown: no uri, and not the GLB BIN chunk (buffers[0] of a
// GLB). tinygltf is handed a 4-byte stand-in for each; the reader marks them unknown.
std::vector<std::size_t> unknown_buffers(const nlohmann::json& doc, const Container& c);

// True when buffers[0] is the GLB-stored buffer (no uri), which is then read in place.
bool bin_chunk_is_buffer0(const nlohmann::json& doc, const Container& c);

// Parses the document with tinygltf. `bin_in_place`: bin_chunk_is_buffer0(); `unknown`:
// unknown_buffers(); `unusable`: the accessors check_views_and_accessors() could not type.
// `stand_in`: tinygltf is handed stand_in_json()'s text rather than the file's (the JSON changed,
// or buffers need standing in for). `doc` is changed only while the stand-in's text is written.
// tinygltf's warnings are appended to `warnings` ("tinygltf: ..."); its error is the Error (no
// code, no file name).
Result<tinygltf::Model> load_model(const Container& c, nlohmann::json& doc,
                                   bool bin_in_place, bool stand_in,
                                   const std::vector<std::size_t>& unknown,
                                   const std::vector<std::size_t>& unusable,
                                   const std::filesystem::path& base_dir,
                                   std::vector<std::string>& warnings);

}  // namespace skelpipe::io
