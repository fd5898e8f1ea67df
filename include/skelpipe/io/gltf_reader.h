// Reads glTF 2.0 (.gltf with external or data: buffers, and .glb) into a Scene. The file's own
// JSON and buffers ride along in an opaque SourceDocument so the writer can reproduce everything
// skelpipe does not model.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/model/scene.h"

namespace skelpipe::io {

class SourceDocument;  // private to io/

struct Asset {
  std::filesystem::path path;
  Scene scene;
  std::shared_ptr<const SourceDocument> source;  // null for a scene built in code
  std::vector<std::string> warnings;             // things read but worth saying ("...: ...")
};

// Reads `path`. Every error names the file and the glTF path at fault:
//   "walk.glb: animations[0].samplers[3].input (accessors[12]): key 5 (t=0.2) is not after key 4"
// Memory use is bounded by the file's real size: declared sizes and counts are checked against the
// bytes that exist before anything is allocated for them.
Result<Asset> read_gltf(const std::filesystem::path& path);

// What `inspect` shows about the encoding of the data.
struct AccessorInfo {
  int index = -1;
  std::string component_type;  // "FLOAT", "SHORT", ...
  std::string type;            // "SCALAR", "VEC3", ...
  bool normalized = false;
  bool sparse = false;
  std::size_t count = 0;
};
std::vector<AccessorInfo> describe_accessors(const Asset& asset);

// Channels of source animation `source_index` that skelpipe does not model and passes through
// unchanged (KHR_animation_pointer and other extension targets).
int passthrough_channel_count(const Asset& asset, int source_index);

// The index in the source file of channel `channel` of scene animation `animation` (they differ
// when the file has channels skelpipe does not model); `channel` itself for an asset built in code
// or an animation added since reading.
int source_channel_index(const Asset& asset, int animation, int channel);

}  // namespace skelpipe::io
