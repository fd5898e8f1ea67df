// The file as it was read, kept beside the Scene so the writer can reproduce everything skelpipe
// does not model (meshes, materials, extensions, KHR_animation_pointer channels...) exactly.
// Private to io/: the only place that sees tinygltf.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/model/scene.h"

namespace skelpipe::io {

// How one source animation maps onto its modeled Animation.
struct AnimationOrigin {
  std::uint64_t shape = 0;            // shape_fingerprint() (io/as_read.h) of the Animation as read
  std::vector<int> sampler_source;    // model sampler k came from samplers[sampler_source[k]]
  std::vector<int> channel_source;    // model channel k came from channels[channel_source[k]]
  std::vector<int> passthrough;       // channels[] indices skelpipe does not model
};

class SourceDocument {
 public:
  SourceDocument() = default;
  // `buffers` may point into `model`: a copy would point into the original's.
  SourceDocument(const SourceDocument&) = delete;
  SourceDocument& operator=(const SourceDocument&) = delete;

  std::filesystem::path path;
  bool binary = false;   // read from .glb
  nlohmann::json json;   // the glTF JSON exactly as in the file
  tinygltf::Model model; // typed view of the same JSON; owns the bytes of buffers given by a URI
  // The bytes of buffers[i], wherever they live: a GLB's BIN chunk is read in place from `file`
  // (tinygltf is not handed it to copy), a data: or external buffer from model.buffers[i].
  std::vector<std::span<const unsigned char>> buffers;
  // The declared byteLength of buffers[i], and whether its bytes exist. A buffer with no uri that
  // is not the GLB BIN chunk (a .gltf's, say) has unknown data: its span is empty, and the file can
  // be checked for structure only (bounds against byteLength), as the Khronos validator does.
  std::vector<std::uint64_t> buffer_lengths;
  std::vector<char> buffer_known;
  // accessors[i] has a type or componentType glTF does not define: tinygltf saw a SCALAR FLOAT
  // stand-in, and read_accessor() refuses it.
  std::vector<char> accessor_unusable;
  std::shared_ptr<const void> file;  // keeps the file's bytes that `buffers` may point into
  std::vector<AnimationOrigin> animations;  // one per source animation
  std::vector<Node> nodes;                  // the nodes as read: a scene node that differs is patched
  std::vector<Skin> skins;                  // the skins as read, likewise
};

// A problem of buffers, bufferViews or accessors that open_document() found, under the Khronos
// validator's code (BUFFER_VIEW_TOO_LONG, ACCESSOR_TOO_LONG, UNDEFINED_PROPERTY...) and path.
struct DocumentIssue {
  std::string code;
  std::string path;     // "bufferViews[0].byteLength"
  std::string message;  // without the path
  // False for an accessor whose type or componentType glTF does not define (VALUE_NOT_IN_LIST, a
  // warning for Khronos): the file is read, and the accessor refused where it is read.
  bool blocking = true;
};
using DocumentIssues = std::vector<DocumentIssue>;

// Reading happens in two phases, so that `validate` can check a document the Scene cannot be
// built from. Phase 1: the file's bytes, GLB container, JSON, buffers, bufferViews and accessors
// (every byte range bounds-checked against the declared lengths), parsed by tinygltf. Errors
// carry a code (FILE_UNREADABLE, the GLB_* codes of io/glb_container.h, INVALID_JSON of
// io/json_text.h, GLTF_INVALID, or the Khronos validator's code of a schema rule or a buffer,
// bufferView or accessor problem) and no file name. Buffers, bufferViews and accessors are
// checked whole before the file is refused: when `issues` is given, every problem found there is
// appended to it (the Error is then the first blocking one). Only non-blocking problems
// (DocumentIssue::blocking) let the file be read; they are appended too.
Result<std::shared_ptr<SourceDocument>> open_document(const std::filesystem::path& path,
                                                      std::vector<std::string>& warnings,
                                                      DocumentIssues* issues = nullptr);
// Phase 2: the Scene (nodes, skins, animations), strict: the first problem is an error (no file
// name). read_gltf() is both phases.
Result<Asset> build_asset(std::shared_ptr<SourceDocument> source, std::vector<std::string> warnings);

// A node's `matrix` (16 numbers, column-major, as tinygltf holds it) as a Mat4; identity when the
// node has none.
Mat4 node_matrix(const tinygltf::Node& node);

}  // namespace skelpipe::io
