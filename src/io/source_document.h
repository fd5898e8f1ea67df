// The file as it was read, kept beside the Scene so the writer can reproduce everything skelpipe
// does not model (meshes, materials, extensions, KHR_animation_pointer channels...) exactly.
// Private to io/: the only place that sees tinygltf.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "skelpipe/model/scene.h"

namespace skelpipe::io {

// How one source animation maps onto its modeled Animation.
struct AnimationOrigin {
  std::uint64_t fingerprint = 0;      // of the Animation as read; unchanged => write the original
  std::vector<int> sampler_source;    // model sampler k came from samplers[sampler_source[k]]
  std::vector<int> channel_source;    // model channel k came from channels[channel_source[k]]
  std::vector<int> passthrough;       // channels[] indices skelpipe does not model
};

class SourceDocument {
 public:
  std::filesystem::path path;
  bool binary = false;   // read from .glb
  nlohmann::json json;   // the glTF JSON exactly as in the file
  tinygltf::Model model; // typed view of the same JSON; owns the resolved buffer bytes
  std::vector<AnimationOrigin> animations;  // one per source animation
  std::vector<Node> nodes;                  // the nodes as read: a scene node that differs is patched
  std::vector<Skin> skins;                  // the skins as read, likewise
};

// A 64-bit fingerprint of everything the writer would put in the file for `animation`.
std::uint64_t fingerprint(const Animation& animation);

}  // namespace skelpipe::io
