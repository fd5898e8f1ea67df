// Input lists and output paths of a batch.
#pragma once

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/util/glob.h"  // glob_match, the patterns of expand_inputs

namespace skelpipe {

// One input of a batch and the folder it was found under: the folder given, a glob's fixed
// prefix ("clips/" of "clips/**/*.glb"), or a file's own folder when the file was named.
// `{dir}` in an output template is `path`'s folder relative to `base`.
struct InputFile {
  std::filesystem::path path, base;
};

// Expands files, folders (every .gltf/.glb below, recursively) and glob patterns (`*` and `?`
// within a path component, `**` for any number of components, `[abc]` classes) into a sorted,
// duplicate-free list. Folders and globs take only .gltf/.glb files (not a glTF's .bin, images,
// READMEs); a file named as such is taken whatever its name. Relative entries resolve against
// `base`. An entry that finds no glTF file is an error naming it, even when another entry found
// the same files (overlapping entries are fine: `clips` and `clips/*.glb`). A file reached from
// two entries (the same file by identity, however spelled) is listed once, under the outermost
// base of the two, so that `{dir}` mirrors as much of the tree as either entry would (equally
// deep bases, as through a symlink: the first in sort order), whatever the entries' order.
Result<std::vector<InputFile>> expand_inputs(std::span<const std::string> entries,
                                             const std::filesystem::path& base);

// The paths alone, in order.
std::vector<std::filesystem::path> input_paths(std::span<const InputFile> inputs);

// Fills an output template (util/file_template.h: {stem}, {name}, {ext}, {dir}, nothing else).
Result<std::filesystem::path> output_path(std::string_view output_template,
                                          const std::filesystem::path& input,
                                          const std::filesystem::path& base);

// An output template must make a .gltf or .glb name: it ends in ".gltf", ".glb" or ".{ext}"
// (the input's own format). The error text is about `what` (e.g. "`output`" or "--output").
Status check_output_extension(std::string_view output_template, std::string_view what);

// The I-th of N deterministic slices (0 <= I < N) of a sorted list: every N-th entry from I.
// Slices are disjoint and together cover the list, whatever N.
template <typename T>
std::vector<T> shard(const std::vector<T>& inputs, int index, int count) {
  std::vector<T> out;
  for (std::size_t i = static_cast<std::size_t>(index); i < inputs.size(); i += static_cast<std::size_t>(count))
    out.push_back(inputs[i]);
  return out;
}

struct ShardSpec {
  int index = 0, count = 1;
};
// Parses "I/N" with 0 <= I < N.
Result<ShardSpec> parse_shard(std::string_view text);

}  // namespace skelpipe
