#include "skelpipe/model/finding.h"

#include <algorithm>
#include <cassert>

namespace skelpipe {
namespace {

using enum Severity;
using enum CheckGroup;

// The catalogue. Codes shared with the Khronos glTF-Validator keep its meaning and its severity.
constexpr CheckInfo kChecks[] = {
    // The file cannot be read at all; nothing else is checked.
    {"FILE_UNREADABLE", error, file, "the file is missing, a folder, unreadable or too large"},
    // The GLB container (glTF 2.0 section 4.4), the Khronos validator's codes; io/glb_container.h.
    {"GLB_UNEXPECTED_END_OF_HEADER", error, file, "the file ends inside the 12-byte GLB header"},
    {"GLB_INVALID_MAGIC", error, file, "a .glb does not start with the GLB magic \"glTF\""},
    {"GLB_INVALID_VERSION", error, file, "the GLB header's version is not 2"},
    {"GLB_LENGTH_TOO_SMALL", error, file, "the GLB header declares a length that leaves no room for a chunk"},
    {"GLB_LENGTH_MISMATCH", error, file, "the file ends before the length the GLB header declares"},
    {"GLB_UNEXPECTED_END_OF_CHUNK_HEADER", error, file, "the file ends inside a GLB chunk header"},
    {"GLB_UNEXPECTED_END_OF_CHUNK_DATA", error, file, "the file ends inside a GLB chunk's data"},
    {"GLB_CHUNK_LENGTH_UNALIGNED", error, file, "a GLB chunk's length is not a multiple of 4"},
    {"GLB_CHUNK_TOO_BIG", error, file, "a GLB chunk runs past the length the header declares"},
    {"GLB_EMPTY_CHUNK", error, file, "the GLB JSON chunk is empty"},
    {"GLB_UNEXPECTED_FIRST_CHUNK", error, file, "the first GLB chunk is not the JSON chunk"},
    {"GLB_DUPLICATE_CHUNK", error, file, "a GLB has a second JSON or BIN chunk"},
    {"GLB_UNEXPECTED_BIN_CHUNK", error, file, "the GLB BIN chunk is not the second chunk"},
    {"INVALID_JSON", error, file,
     "the glTF JSON does not parse, is empty, starts with a byte order mark, or nests arrays and "
     "objects more than 128 deep"},
    {"GLTF_INVALID", error, file,
     "the file breaks a rule of the reader (tinygltf) that no Khronos code names: an unknown "
     "camera type, primitive indices without a bufferView, a data: URI that is not base64, "
     "or another tinygltf refusal; the message says which"},
    {"LOAD_FAILED", error, file, "the file breaks a rule no other check names; the message says which"},
    // Buffers, bufferViews and accessors, as the Khronos validator checks them (the file is not
    // read further: the reader refuses it). Their schema codes (UNDEFINED_PROPERTY, TYPE_MISMATCH,
    // VALUE_NOT_IN_RANGE, UNSATISFIED_DEPENDENCY) are those of the schema group below.
    {"VALUE_NOT_IN_LIST", warning, file,
     "an accessor's type or componentType is not one glTF defines: it cannot be read (an error "
     "where the Scene reads it)"},
    {"VALUE_MULTIPLE_OF", error, file, "a bufferView's byteStride is not a multiple of 4"},
    {"BUFFER_MISSING_GLB_DATA", error, file, "buffers[0] of a GLB has no uri and the GLB no BIN chunk"},
    {"BUFFER_BYTE_LENGTH_MISMATCH", error, file,
     "a buffer's byteLength is not its data's length (data URI, file, GLB BIN chunk)"},
    {"BUFFER_VIEW_TOO_LONG", error, file, "a bufferView does not fit its buffer"},
    {"BUFFER_VIEW_TOO_BIG_BYTE_STRIDE", error, file, "a bufferView's byteStride exceeds its byteLength"},
    {"BUFFER_VIEW_INVALID_BYTE_STRIDE", error, file,
     "a bufferView of indices or sparse data has byteStride"},
    {"ACCESSOR_TOO_LONG", error, file, "an accessor does not fit its bufferView"},
    {"ACCESSOR_OFFSET_ALIGNMENT", error, file,
     "an accessor's byteOffset is not a multiple of its component size"},
    {"ACCESSOR_TOTAL_OFFSET_ALIGNMENT", error, file,
     "an accessor's offset in its buffer is not a multiple of its component size"},
    {"ACCESSOR_MATRIX_ALIGNMENT", error, file, "a matrix accessor's byteOffset is not a multiple of 4"},
    {"ACCESSOR_SMALL_BYTESTRIDE", error, file, "a bufferView's byteStride is less than an element"},
    {"ACCESSOR_NORMALIZED_INVALID", error, file, "a FLOAT or UNSIGNED_INT accessor is normalized"},
    {"ACCESSOR_SPARSE_COUNT_OUT_OF_RANGE", error, file,
     "a sparse accessor overrides more elements than it has"},
    {"DATA_NOT_STORED", info, file,
     "skins or animations use accessors the file holds no data for (no bufferView, or a buffer "
     "without uri): structure checked only, animation quality not"},

    // The glTF schema, as the Khronos validator checks it (codes of its own).
    {"UNDEFINED_PROPERTY", error, schema, "a property the schema requires is missing"},
    {"TYPE_MISMATCH", error, schema, "the top level or a property is not of the type the schema gives it"},
    {"ARRAY_TYPE_MISMATCH", error, schema, "an array element is not of the type the schema gives it"},
    {"ARRAY_LENGTH_NOT_IN_LIST", error, schema, "an array has a length the schema does not allow"},
    {"INVALID_INDEX", error, schema, "an index is not a non-negative integer"},
    {"ONE_OF_MISMATCH", error, schema, "not exactly one of two exclusive properties is given (image uri, bufferView)"},
    {"EMPTY_ENTITY", error, schema, "an array the schema requires to have items is empty"},
    {"DUPLICATE_ELEMENTS", error, schema,
     "an array that must hold distinct values (joints, children, scene nodes, extensions) repeats one"},
    {"PATTERN_MISMATCH", error, schema, "a string does not match the pattern the schema gives it"},
    {"VALUE_NOT_IN_RANGE", error, schema, "a number is outside the range the schema allows"},
    {"UNSATISFIED_DEPENDENCY", error, schema,
     "a property is given without the property it depends on (a node's skin or weights without "
     "mesh, an accessor's byteOffset without bufferView)"},
    {"UNKNOWN_ASSET_MAJOR_VERSION", error, schema, "asset.version is not glTF 2.x"},

    // Extensions.
    {"UNDECLARED_EXTENSION", error, extension, "an extension object's extension is not in extensionsUsed"},
    {"UNUSED_EXTENSION_REQUIRED", error, extension,
     "extensionsRequired names an extension that extensionsUsed does not"},
    {"NON_REQUIRED_EXTENSION", error, extension,
     "an extension that cannot be optional (KHR_mesh_quantization) is not in extensionsRequired"},
    {"UNEXPECTED_EXTENSION_OBJECT", error, extension,
     "an extension object where its extension defines none (KHR_animation_pointer outside a channel "
     "target, KHR_mesh_quantization anywhere)"},
    {"KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_NODE", error, extension,
     "a KHR_animation_pointer channel target also defines `node`"},
    {"KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_PATH", error, extension,
     "a KHR_animation_pointer channel target's path is not \"pointer\""},

    // Structure of the nodes, meshes and skins that skins and animations use.
    {"UNRESOLVED_REFERENCE", error, structure, "an index refers to an object that does not exist"},
    {"NODE_LOOP", error, structure, "nodes form a cycle through `children`"},
    {"NODE_PARENT_OVERRIDE", error, structure, "a node is the child of two nodes"},
    {"SCENE_NON_ROOT_NODE", error, structure, "a scene lists a node that has a parent"},
    {"NODE_MATRIX_TRS", error, structure, "a node has both `matrix` and translation, rotation or scale"},
    {"NODE_MATRIX_NON_TRS", error, structure, "a node's matrix cannot be decomposed into T * R * S"},
    {"ROTATION_NON_UNIT", error, structure, "a node's rotation is not a unit quaternion"},
    {"NODE_WEIGHTS_INVALID", error, structure,
     "a node's weights do not match its mesh's number of morph targets"},
    {"NODE_SKIN_WITH_NON_SKINNED_MESH", error, structure,
     "a node has a skin but no primitive of its mesh has JOINTS_n"},
    {"NODE_SKIN_NO_SCENE", error, structure,
     "a skinned node is in a scene that does not hold its skin's joints"},
    {"MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH", error, structure,
     "a primitive has a different number of JOINTS_n and WEIGHTS_n attributes"},
    {"MESH_PRIMITIVE_UNEQUAL_ACCESSOR_COUNT", error, structure,
     "a primitive's attributes have different element counts"},
    {"ACCESSOR_INDEX_OOB", error, structure, "a primitive's index is not one of its vertices"},
    {"ACCESSOR_INDEX_PRIMITIVE_RESTART", error, structure,
     "a primitive's index is the primitive restart value (the index type's largest)"},
    {"ACCESSOR_VECTOR3_NON_UNIT", error, structure, "a NORMAL or TANGENT is not of unit length"},
    {"ACCESSOR_INVALID_SIGN", error, structure, "a TANGENT's w is not 1 or -1"},
    {"ACCESSOR_NON_CLAMPED", error, structure, "a COLOR_0 component is outside [0, 1]"},
    {"ACCESSOR_JOINTS_INDEX_DUPLICATE", error, structure,
     "a vertex lists a joint twice with non-zero weights"},
    {"ACCESSOR_JOINTS_USED_ZERO_WEIGHT", warning, structure,
     "a vertex gives a joint other than 0 a zero weight"},
    {"ACCESSOR_SPARSE_INDEX_OOB", error, structure, "a sparse index is not below the accessor's count"},
    {"ACCESSOR_SPARSE_INDICES_NON_INCREASING", error, structure, "sparse indices do not strictly increase"},
    {"ACCESSOR_MIN_MISMATCH", error, structure, "an accessor's declared min is not its data's minimum"},
    {"ACCESSOR_MAX_MISMATCH", error, structure, "an accessor's declared max is not its data's maximum"},
    {"ACCESSOR_ELEMENT_OUT_OF_MIN_BOUND", error, structure,
     "an accessor holds values below its declared min"},
    {"ACCESSOR_ELEMENT_OUT_OF_MAX_BOUND", error, structure,
     "an accessor holds values above its declared max"},
    {"ACCESSOR_JOINTS_INDEX_OOB", error, structure,
     "a JOINTS_n value is not a joint index of the node's skin"},
    {"ACCESSOR_WEIGHTS_NEGATIVE", error, structure, "a WEIGHTS_n value is negative"},
    {"ACCESSOR_WEIGHTS_NON_NORMALIZED", error, structure,
     "a vertex's WEIGHTS_n do not sum to 1"},

    // Skins.
    {"SKIN_NO_COMMON_ROOT", error, skin, "a skin's joints do not have a common root"},
    {"SKIN_SKELETON_INVALID", error, skin, "a skin's `skeleton` is not a common root of its joints"},
    {"SKIN_IBM_INVALID_FORMAT", error, skin, "inverseBindMatrices is not a MAT4 FLOAT accessor"},
    {"SKIN_IBM_ACCESSOR_WITH_BYTESTRIDE", error, skin,
     "inverseBindMatrices lies in a bufferView that defines byteStride"},
    {"INVALID_IBM_ACCESSOR_COUNT", error, skin,
     "inverseBindMatrices has fewer matrices than the skin has joints"},
    {"ACCESSOR_INVALID_IBM", error, skin,
     "an inverse bind matrix is not affine (last row not 0 0 0 1) or not finite"},

    // Animation data, as the Khronos validator checks it.
    {"ANIMATION_SAMPLER_INPUT_ACCESSOR_INVALID_FORMAT", error, animation,
     "a sampler's input is not a SCALAR FLOAT accessor"},
    {"ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", error, animation,
     "a sampler's input accessor has no min or no max"},
    {"ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT", error, animation,
     "a sampler's output type or component type does not fit the channel's path"},
    {"ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", error, animation,
     "a sampler's accessor lies in a bufferView that defines byteStride"},
    {"ACCESSOR_ANIMATION_INPUT_NEGATIVE", error, animation, "a key time is negative"},
    {"ACCESSOR_ANIMATION_INPUT_NON_INCREASING", error, animation,
     "key times do not strictly increase"},
    {"ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT", error, animation,
     "a sampler's output count does not match its keys (x3 for CUBICSPLINE)"},
    {"ANIMATION_SAMPLER_INPUT_ACCESSOR_TOO_FEW_ELEMENTS", error, animation,
     "a CUBICSPLINE sampler has fewer than 2 keys"},
    {"ACCESSOR_INVALID_FLOAT", error, animation,
     "a FLOAT accessor value (key time, key value, vertex weight...) is NaN or infinite"},
    {"ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION", error, animation,
     "a rotation key is not a unit quaternion"},
    {"ANIMATION_CHANNEL_TARGET_NODE_MATRIX", error, animation,
     "a channel animates translation, rotation or scale of a node given by `matrix`"},
    {"ANIMATION_DUPLICATE_TARGETS", error, animation,
     "two channels of one animation target the same node and path"},
    {"ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS", error, animation,
     "a weights channel targets a node whose mesh has no morph targets"},

    // Animation quality: what the format allows but a rig should not have.
    {"QUATERNION_HEMISPHERE_FLIP", warning, quality,
     "neighbouring rotation keys lie in opposite hemispheres (dot < 0): engines that interpolate "
     "components take the long way round"},
    {"ROTATION_STEP_TOO_LARGE", warning, quality,
     "a rotation turns more than max_step_deg between two neighbouring keys"},
    {"REDUNDANT_KEYS", info, quality,
     "a run of at least redundant_run identical keys: the keys inside it change nothing"},
    {"KEYS_OFF_RATE", warning, quality, "key times are not on the expect_fps grid"},
    {"JOINT_SCALE_ANIMATED", warning, quality, "a skin joint's scale is animated"},
    {"BONE_LENGTH_ANIMATED", warning, quality,
     "a non-root joint's translation is animated away from its rest length (bone stretch)"},
    {"SKIN_IBM_REST_MISMATCH", warning, quality,
     "inverse bind matrices do not match the joints' rest pose"},
    {"ANIMATION_TARGET_NOT_JOINT", warning, quality,
     "a channel moves a node inside a skinned hierarchy that is not a joint of any skin"},
    {"RIG_SIZE_IMPLAUSIBLE", warning, quality,
     "the rig's rest-pose height is outside min_rig_height_m..max_rig_height_m: not in metres "
     "(a rig in centimetres stands 100 times too tall) and every tolerance in metres is off"},

    // Project policy, from the rules file.
    {"ANIMATION_TOO_SHORT", error, policy, "a clip is shorter than min_duration_s"},
    {"ANIMATION_TOO_LONG", error, policy, "a clip is longer than max_duration_s"},
    {"ANIMATION_MISSING", error, policy, "an animation named in required_animations is missing"},
    {"SKIN_TOO_MANY_JOINTS", error, policy, "a skin has more joints than max_joints"},
    {"JOINT_NAME_MISMATCH", warning, policy, "a joint's name does not match joint_name_pattern"},
    {"ANIMATION_NAME_MISMATCH", warning, policy,
     "an animation's name does not match animation_name_pattern"},
};

}  // namespace

std::string_view to_string(Severity severity) {
  switch (severity) {
    case info: return "info";
    case warning: return "warning";
    case error: return "error";
  }
  return "?";
}

std::string_view to_string(CheckGroup group) {
  switch (group) {
    case file: return "file";
    case schema: return "schema";
    case extension: return "extension";
    case structure: return "structure";
    case skin: return "skin";
    case animation: return "animation";
    case quality: return "quality";
    case policy: return "policy";
  }
  return "?";
}

std::span<const CheckInfo> checks() { return kChecks; }

const CheckInfo* find_check(std::string_view code) {
  for (const CheckInfo& c : kChecks)
    if (c.code == code) return &c;
  return nullptr;
}

void Findings::add(std::string_view code, std::string path, std::string message) {
  const CheckInfo* info = find_check(code);
  assert(info && "Findings::add: code not in the catalogue");
  auto tally = std::find_if(tallies_.begin(), tallies_.end(),
                            [&](const Tally& t) { return t.code == code; });
  if (tally == tallies_.end()) tally = tallies_.insert(tallies_.end(), Tally{std::string(code), 0});
  if (++tally->total > limit_per_code_) return;
  findings_.push_back(Finding{std::string(code), info ? info->severity : error, std::move(path),
                              std::move(message)});
}

std::size_t Findings::count(std::string_view code) const {
  for (const Tally& t : tallies_)
    if (t.code == code) return t.total;
  return 0;
}

std::size_t Findings::suppressed(std::string_view code) const {
  const std::size_t total = count(code);
  return total > limit_per_code_ ? total - limit_per_code_ : 0;
}

std::size_t Findings::suppressed_total() const {
  std::size_t n = 0;
  for (const Tally& t : tallies_) n += t.total > limit_per_code_ ? t.total - limit_per_code_ : 0;
  return n;
}

bool Findings::has_errors() const {
  return std::any_of(findings_.begin(), findings_.end(),
                     [](const Finding& f) { return f.severity == error; });
}

}  // namespace skelpipe
