// The files a glTF asset is made of, and the files a write of it creates, so that callers can
// check a write against everything a run reads before anything is written (util/file_identity.h).
//
// Copied images. A .gltf output does not point into the source tree: each distinct external image
// file of the source is copied beside the output as `STEM.imageN.EXT`, where STEM is the output's
// stem, N the index of the first image that uses the file, and EXT the source file's extension
// (`walk_30fps.gltf` -> `walk_30fps.image0.png`). They are written with the .bin and the .gltf as
// one atomic unit. A .glb embeds them instead.
//
// Replacing files. The main output may replace an existing file (a previous output) unless the
// run reads it. A sidecar (`STEM.bin`, `STEM.imageN.EXT`) may replace an existing file only when
// that file is a part of the existing main output (a previous output of this name), or when the
// caller allows it (pipeline `overwrite: true`); never when the run reads it.
#pragma once

#include <filesystem>
#include <span>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/util/file_identity.h"

namespace skelpipe::io {

// The main file, then every external buffer and image (URIs resolved against the main file's
// folder; data: URIs and a GLB's own chunk are no files), in document order. Roles read
// "input IN", "buffers[i] of input IN", "images[i] of input IN". Nothing for an asset built in code.
std::vector<NamedFile> asset_files(const Asset& asset);

// The same for the file at `path`, reading only its JSON (a .glb's JSON chunk), no buffer: for
// `check`, which knows the inputs' parts without loading them. Error when the JSON is unreadable.
Result<std::vector<NamedFile>> referenced_files(const std::filesystem::path& path);

// Every file that reading `inputs` reads: referenced_files() of each (the file alone when its
// JSON cannot be read; reading it will then fail and write nothing).
std::vector<NamedFile> files_read(std::span<const std::filesystem::path> inputs);

// The files write_gltf(asset, out) creates, the main file first: `out`, and for a .gltf its .bin
// and the copied images. Roles read "output OUT", "the .bin of output OUT", "copy of images[i]
// for output OUT".
std::vector<NamedFile> output_files(const Asset& asset, const std::filesystem::path& out);

// The same, from the JSON of the input at `input` (for planning a run without reading buffers).
// An input whose JSON cannot be read yields the main file and .bin only.
std::vector<NamedFile> planned_output_files(const std::filesystem::path& input,
                                            const std::filesystem::path& out);

// Refuses a sidecar of `writes` (as made by output_files(), main file first) that would replace an
// existing file which is not a part of the existing main output, unless `replace_unclaimed`.
Status check_sidecars(std::span<const NamedFile> writes, bool replace_unclaimed);

// Everything a write of `asset` to `out` must respect, checked before anything is written: no
// file of output_files() is a file of asset_files() or `other_reads`, no two coincide, and the
// sidecars pass check_sidecars(). The error names both files.
Status check_write(const Asset& asset, const std::filesystem::path& out,
                   std::span<const NamedFile> other_reads = {});

}  // namespace skelpipe::io
