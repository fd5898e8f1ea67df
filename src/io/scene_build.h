// Scene building: the nodes, skins and animations of a Scene, made from a SourceDocument that
// open_document() returned (its checks passed, tinygltf parsed it, buffers and accessor bounds are
// set and checked; read_accessor() works on it). Strict: the first problem is an Error naming the
// glTF path, with no code and no file name (build_asset() and read_gltf() add those); what can be
// used but is worth saying (a non-unit rotation, normalised) is appended to `warnings`.
// Nodes and skins are read from the tinygltf model; animations from the document's JSON, because
// their channels need their source indices (pass-through channels, AnimationOrigin) and the key
// times of shared inputs are decoded once (TimesCache). Private to io/.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "io/source_document.h"
#include "skelpipe/error.h"
#include "skelpipe/model/scene.h"

namespace skelpipe::io {

// scene.nodes (transforms, mesh with its morph target count and weights, skin index (read_skins()
// checks it), children: at most one parent, no cycle), scene.scenes and scene.default_scene.
Status read_nodes(const tinygltf::Model& model, Scene& scene, std::vector<std::string>& warnings);

// scene.skins, after read_nodes(): joints, skeleton, inverse bind matrices (identity when absent).
Status read_skins(const SourceDocument& source, Scene& scene);

// scene.animations, one per animations[] of `doc` (the document's JSON), after read_nodes();
// `origins` receives one AnimationOrigin each.
Status read_animations(const nlohmann::json& doc, const SourceDocument& source, Scene& scene,
                       std::vector<AnimationOrigin>& origins, std::vector<std::string>& warnings);

// Key times decoded and checked once per input accessor: samplers commonly share one (all 200 of
// the stress clip's do), and decoding it again for each was most of their reading. The samplers
// that name one input share its KeyTimes; the cache lets go of them when the last of those
// samplers is read.
struct DecodedTimes {
  KeyTimes times;
  bool decoded = false;
  std::size_t uses_left = 0;  // samplers in the JSON that name this input and are not read yet
};
using TimesCache = std::vector<DecodedTimes>;  // by accessor index

// Counts, in `cache`, the samplers of one animation that name each input (samplers that are never
// read, say those of pass-through channels only, keep their input's times in the cache until the
// end, which is all an overcount costs).
void count_inputs(const nlohmann::json& anim, TimesCache& cache);

// animations[ai] of the document, its channels on `nodes` (the scene's nodes as read); `origin`
// receives how its samplers and channels map onto the file's. `times_cache` has one entry per
// accessor, counted by count_inputs() for every animation that will be read with it.
Result<Animation> read_animation(const nlohmann::json& src, std::size_t ai, const SourceDocument& source,
                                 const std::vector<Node>& nodes, TimesCache& times_cache,
                                 AnimationOrigin& origin, std::vector<std::string>& warnings);

}  // namespace skelpipe::io
