// Writes a Scene as glTF 2.0: .glb or .gltf (+ one .bin and copies of its external images),
// chosen by the output's extension.
//
// What the scene does not change is written as it was read: meshes, materials, textures, images,
// cameras, extras, extensions (unknown ones too) and animation channels skelpipe does not model
// (KHR_animation_pointer). Animations that a stage changed get new accessors in one tightly packed,
// 4-byte aligned bufferView (key times of equal samplers shared, with min/max); accessors and
// bufferViews nobody refers to any more are dropped, and all buffers are merged into one.
// External images are embedded into a .glb and copied beside a .gltf (names and the rule for
// replacing files: io/asset_files.h). Writing is atomic: the files of one output appear together
// or not at all, and a failed write leaves no file behind (a previous output it replaced comes
// back where the file system has hard links; io/atomic_file.h). Nothing is fsynced: after a power
// loss a renamed file may be empty. The writer refuses (error, nothing
// written) an output whose main file, .bin or image copy would replace a file the asset was read
// from; callers check the rest (other inputs, other outputs, sidecars) with check_write().
#pragma once

#include <filesystem>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"

namespace skelpipe::io {

struct WriteReport {
  std::size_t bytes = 0;               // size of the written .glb, or .gltf + .bin + images
  int animations_rewritten = 0;        // animations whose data changed and got new accessors
  int accessors_dropped = 0;           // accessors no longer referenced
  std::vector<std::string> warnings;
};

Result<WriteReport> write_gltf(const Asset& asset, const std::filesystem::path& out);

}  // namespace skelpipe::io
