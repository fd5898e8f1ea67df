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

// Expands files, folders (every .gltf/.glb below, recursively) and glob patterns (`*` and `?`
// within a path component, `**` for any number of components, `[abc]` classes) into a sorted,
// duplicate-free list. Relative entries resolve against `base`. An entry that matches nothing is
// an error naming it.
Result<std::vector<std::filesystem::path>> expand_inputs(std::span<const std::string> entries,
                                                         const std::filesystem::path& base);

// Fills an output template: {stem} (file name without extension), {name} (file name), {ext}
// (extension without the dot), {dir} (the input's folder). Unknown placeholders are an error.
Result<std::filesystem::path> output_path(std::string_view output_template,
                                          const std::filesystem::path& input);

// The I-th of N deterministic slices (0 <= I < N) of a sorted list: every N-th entry from I.
// Slices are disjoint and together cover the list, whatever N.
std::vector<std::filesystem::path> shard(std::span<const std::filesystem::path> inputs, int index,
                                         int count);

struct ShardSpec {
  int index = 0, count = 1;
};
// Parses "I/N" with 0 <= I < N.
Result<ShardSpec> parse_shard(std::string_view text);

}  // namespace skelpipe
