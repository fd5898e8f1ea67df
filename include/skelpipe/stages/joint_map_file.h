// Reading a joint map file (YAML) into kin/smpl.h's JointMap.
#pragma once

#include <filesystem>

#include "skelpipe/error.h"
#include "skelpipe/kin/smpl.h"

namespace skelpipe {

// Reads a joint map file. Errors name file:line:col: unreadable or invalid YAML, not a mapping, a
// key or value that is neither a name nor a non-negative integer, a file joint listed twice
// (also as two spellings of one name), two file joints mapped onto one rig joint.
Result<JointMap> read_joint_map(const std::filesystem::path& file);

}  // namespace skelpipe
