// The structural checks of `validate`: what the glTF document says about the skins and
// animations and the nodes and meshes they use, checked on the file's own data (the Khronos
// glTF-Validator's checks of the same meaning share its codes; model/finding.h has the list).
// Animation quality is checked on the Scene instead (stages/validate.h).
#pragma once

#include <filesystem>
#include <optional>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/model/finding.h"

namespace skelpipe::io {

struct StructureCheckOptions {
  // |sum of a vertex's weights - 1| allowed, per non-zero weight in the sum: the Khronos validator
  // sums in float32 and allows 2e-7 for each weight it adds (8e-7 for a vertex with four).
  double weights_sum_tolerance = 2e-7;
  // | |q| - 1 | allowed for a rotation key, float or normalized integer (the Khronos validator's
  // unit-length tolerance, also used for node.rotation).
  double unit_length_tolerance = 0.00769;
};

// Reads `path` and reports every structural problem it finds; a file that cannot be read at all
// gives one finding: FILE_UNREADABLE, a GLB_* container code, INVALID_JSON, GLTF_INVALID, or the
// Khronos validator's schema code where the reader's refusal has one (TYPE_MISMATCH,
// UNDEFINED_PROPERTY, ...), at the glTF path the reader's message starts with (not repeated in the
// message). Returns the Asset when the Scene could be built (no structural error, and the reader
// accepted the file; when the reader refuses a file no check named, that is one LOAD_FAILED
// finding), else nullopt.
// Never throws, never allocates beyond the file's real size.
std::optional<Asset> read_and_check(const std::filesystem::path& path, Findings& findings,
                                    const StructureCheckOptions& options = {});

// The same structural checks on an asset read by read_gltf() (the validate stage). An asset
// without a source document (built in code) has nothing to check here.
void check_structure(const Asset& asset, Findings& findings,
                     const StructureCheckOptions& options = {});

}  // namespace skelpipe::io
