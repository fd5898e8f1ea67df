// Reads glTF 2.0 (.gltf with external or data: buffers, and .glb) into a Scene. The file's own
// JSON and buffers ride along in an opaque SourceDocument so the writer can reproduce everything
// skelpipe does not model.
#pragma once

#include <cstddef>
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

// Where an animation's keys lie on the glTF timeline, over all its channels: the modeled ones
// (Animation::start_time/end_time) and the ones of source animation `animation.source_index`
// that skelpipe passes through (KHR_animation_pointer), whose input accessors are read from the
// file (one that cannot be decoded is left out). The clip plays from t = 0 and lasts `end`
// seconds, as Animation::duration() says; `inspect`, `sample` and `validate` all take it from here.
struct ClipTimes {
  bool has_keys = false;  // false: no channel with keys; start and end are then 0
  double start = 0;       // first key time
  double end = 0;         // last key time
  double duration() const { return end; }
};
ClipTimes clip_times(const Asset& asset, const Animation& animation);
// Every key time of every channel of `animation`, pass-through ones included as above: sorted,
// duplicates removed (Animation::key_times() plus those of the pass-through channels).
std::vector<double> clip_key_times(const Asset& asset, const Animation& animation);

// One channel of source animation `source_index` as the file has it (`inspect --channels`), in
// the file's channel order. Empty for an asset built in code or an index out of range.
struct ChannelInfo {
  int channel = -1;           // index in animations[A].channels
  bool modeled = false;       // false: passed through unchanged (KHR_animation_pointer...)
  int node = -1;              // target.node, -1 when absent
  std::string path;           // target.path as written: "rotation", "pointer", ...
  std::string pointer;        // KHR_animation_pointer's JSON pointer, else empty
  std::string interpolation;  // sampler's, "LINEAR" when absent
  int input = -1;             // accessor indices, -1 when the sampler does not exist
  int output = -1;
  std::size_t keys = 0;       // the input accessor's count
  double start = 0, end = 0;  // first and last key time (0 when the input cannot be decoded)
  std::size_t bytes = 0;      // accessor_bytes(input) + accessor_bytes(output)
};
std::vector<ChannelInfo> describe_channels(const Asset& asset, int source_index);

// The bytes of buffer data accessor `index` stands for: count x element size, plus its sparse
// indices and values; 0 for an index out of range. Gaps of a byteStride are not counted.
std::size_t accessor_bytes(const Asset& asset, int index);

// The index in the source file of channel `channel` of scene animation `animation` (they differ
// when the file has channels skelpipe does not model); `channel` itself for an asset built in code
// or an animation added since reading.
int source_channel_index(const Asset& asset, int animation, int channel);

}  // namespace skelpipe::io
