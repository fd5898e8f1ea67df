// The scene as the file has it, whatever the stages did since: what a before/after comparison
// (the `report` stage) compares against.
#pragma once

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/model/scene.h"

namespace skelpipe::io {

// Decodes the asset's source document again (it keeps the file's bytes: nothing is read from
// disk). An asset built in code has none: its scene as it is now.
Result<Scene> source_scene(const Asset& asset);

}  // namespace skelpipe::io
