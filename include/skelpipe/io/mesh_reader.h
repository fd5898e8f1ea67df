// The skinned meshes of an asset, decoded on demand (a batch that resamples clips never pays for
// them): the plain data of model/mesh.h, read through the one accessor decoder (strides, sparse,
// normalized and quantized attributes included).
#pragma once

#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/model/mesh.h"

namespace skelpipe::io {

// One SkinnedMesh per node that has both `mesh` and `skin`, in node order; empty for an asset
// built in code. Of each primitive: POSITION (required: a primitive without it is left out, as
// glTF lets it draw nothing), NORMAL, every JOINTS_n / WEIGHTS_n pair from n = 0 up (each JOINTS_n
// needs its WEIGHTS_n), indices (absent: 0 .. count-1) and mode. Morph targets are counted, not
// applied: positions are the base mesh's. Errors name the file, the glTF path and the value:
//   "fox.glb: meshes[0].primitives[0].attributes.JOINTS_0 (accessors[3]): vertex 17 names joint 30,
//    skins[0] has 24 joints (node 2 "fox" draws it with that skin)"
// Memory stays bounded by the file's size: every accessor is bounds-checked before decoding.
Result<std::vector<SkinnedMesh>> read_skinned_meshes(const Asset& asset);

}  // namespace skelpipe::io
