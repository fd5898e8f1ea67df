#include "skelpipe/io/gltf_reader.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <utility>

#include "io/accessor.h"
#include "io/copied_images.h"
#include "io/file_bytes.h"
#include "io/glb_container.h"
#include "io/json_text.h"
#include "io/source_document.h"
#include "io/uri.h"
#include "skelpipe/math/approx.h"
#include "skelpipe/math/transform.h"
#include "skelpipe/model/hierarchy.h"

namespace skelpipe::io {

std::uint64_t hash_doubles(std::span<const double> values) {
  // XXH64 (Yann Collet's xxHash, 64-bit variant) over the values' bytes: four independent lanes of
  // multiply-rotate rounds, ~10 GB/s here. The per-word splitmix chain it replaced was a quarter of
  // a `resample` run on the stress clip; weaker fast mixes are not an option, since a plain
  // xor-multiply lane cannot see two sign flips cancel (a stage negating quaternion keys).
  constexpr std::uint64_t kP1 = 0x9E3779B185EBCA87ull, kP2 = 0xC2B2AE3D27D4EB4Full,
                          kP3 = 0x165667B19E3779F9ull, kP4 = 0x85EBCA77C2B2AE63ull,
                          kP5 = 0x27D4EB2F165667C5ull;
  auto round = [](std::uint64_t acc, std::uint64_t word) {
    return std::rotl(acc + word * kP2, 31) * kP1;
  };
  auto merge = [&round](std::uint64_t acc, std::uint64_t lane) { return (acc ^ round(0, lane)) * kP1 + kP4; };
  const double* p = values.data();
  const std::size_t n = values.size();
  std::size_t i = 0;
  std::uint64_t h;
  if (n >= 4) {
    std::uint64_t v1 = kP1 + kP2, v2 = kP2, v3 = 0, v4 = 0 - kP1;
    for (; i + 4 <= n; i += 4) {
      v1 = round(v1, std::bit_cast<std::uint64_t>(p[i]));
      v2 = round(v2, std::bit_cast<std::uint64_t>(p[i + 1]));
      v3 = round(v3, std::bit_cast<std::uint64_t>(p[i + 2]));
      v4 = round(v4, std::bit_cast<std::uint64_t>(p[i + 3]));
    }
    h = std::rotl(v1, 1) + std::rotl(v2, 7) + std::rotl(v3, 12) + std::rotl(v4, 18);
    h = merge(merge(merge(merge(h, v1), v2), v3), v4);
  } else {
    h = kP5;
  }
  h += n * sizeof(double);
  for (; i < n; ++i) h = std::rotl(h ^ round(0, std::bit_cast<std::uint64_t>(p[i])), 27) * kP1 + kP4;
  h ^= h >> 33;
  h *= kP2;
  h ^= h >> 29;
  h *= kP3;
  h ^= h >> 32;
  return h;
}

namespace {

// A 64-bit fingerprint of the structure of `animation`: splitmix64-style mixing over its name,
// each sampler's interpolation, components and array sizes, and its channels.
std::uint64_t shape_of(const Animation& animation) {
  std::uint64_t h = 0x9E3779B97F4A7C15ull;
  auto mix = [&h](std::uint64_t v) {
    h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
    h ^= h >> 31;
  };
  for (char c : animation.name) mix(static_cast<unsigned char>(c));
  mix(animation.samplers.size());
  for (const Sampler& s : animation.samplers) {
    mix(static_cast<std::uint64_t>(s.interpolation));
    mix(static_cast<std::uint64_t>(s.components));
    mix(s.times.size());
    mix(s.values.size());
  }
  mix(animation.channels.size());
  for (const Channel& c : animation.channels) {
    mix(static_cast<std::uint64_t>(c.node.value));
    mix(static_cast<std::uint64_t>(c.path));
    mix(static_cast<std::uint64_t>(c.sampler));
  }
  return h;
}

}  // namespace

namespace {

using nlohmann::json;

constexpr double kMinQuatNorm = 1e-9;                 // below this a quaternion has no direction

// JSON does not tell 1.0 from 1, and glTF readers take an integer written as 1.0 (the Khronos
// validator does); tinygltf does not (it refuses, or silently skips, such an index). Integral
// numbers written with a fraction or exponent become integers here, once, everywhere but in
// `extras` (application data, kept as written). True when some number changed.
bool integral_floats_to_integers(json& doc) {
  constexpr double kExact = 9007199254740992.0;  // 2^53: every integer below is a double exactly
  bool changed = false;
  std::vector<json*> pending{&doc};  // a stack, not recursion: nesting depth costs no stack
  while (!pending.empty()) {
    json& j = *pending.back();
    pending.pop_back();
    if (j.is_number_float()) {
      const double v = j.get<double>();
      if (!std::isfinite(v) || std::floor(v) != v || std::abs(v) > kExact) continue;
      j = v < 0 ? json(static_cast<std::int64_t>(v)) : json(static_cast<std::uint64_t>(v));
      changed = true;
    } else if (j.is_array()) {
      for (json& e : j) pending.push_back(&e);
    } else if (j.is_object()) {
      for (auto& [key, value] : j.items())
        if (key != "extras") pending.push_back(&value);
    }
  }
  return changed;
}

// The asset object and its version, checked before anything reads the file (the rest of the
// schema is check_schema()'s). Each error carries the Khronos validator's code, and its message
// starts with the validator's JSON path: validate files it there.
// (parse_json() has made sure that the top level is an object.)
Status check_document_shape(const json& doc) {
  auto asset = doc.find("asset");
  if (asset == doc.end())
    return fail("property 'asset' must be defined (every glTF has one)").with_code("UNDEFINED_PROPERTY");
  if (!asset->is_object())
    return fail("asset: ", asset->type_name(), ", expected an object").with_code("TYPE_MISMATCH");
  auto version = asset->find("version");
  if (version == asset->end())
    return fail("asset: property 'version' must be defined").with_code("UNDEFINED_PROPERTY");
  if (!version->is_string())
    return fail("asset.version: ", version->type_name(), ", expected a string").with_code("TYPE_MISMATCH");
  const std::string& v = version->get_ref<const std::string&>();
  if (v.rfind("2.", 0) != 0)
    return fail("asset.version: \"", v, "\" is not glTF 2.x").with_code("UNKNOWN_ASSET_MAJOR_VERSION");
  return Status::ok();
}

// The glTF 2.0 JSON schema, as far as tinygltf reads it: each object kind's members, their JSON
// type, array lengths, and what an index refers to. Declared once; check_schema() walks the
// document with it before tinygltf parses anything. tinygltf silently drops a member of the wrong
// type ("mesh": "0" reads as no mesh, "inverseBindMatrices": "0" as identity matrices) and reads
// every index through static_cast<int> (2^40 becomes node 0, 2^32 - 1 becomes "absent"); here each
// such member is an error under the Khronos validator's code (TYPE_MISMATCH, ARRAY_TYPE_MISMATCH,
// ARRAY_LENGTH_NOT_IN_LIST, INVALID_INDEX, UNDEFINED_PROPERTY, and UNRESOLVED_REFERENCE for an
// index of 2^31 or more) and path,
// with the value as written. bufferViews' and accessors' numeric members are check_views_and_
// accessors()'s; cameras' parameters and images' uri/bufferView choice check_tinygltf_requirements()'s.
enum class Kind {
  kIndex,         // a non-negative integer below the size of `ref`
  kIndices,       // an array of such
  kIndexMap,      // an object whose values are such (primitive.attributes)
  kIndexMaps,     // an array of such objects (primitive.targets)
  kInteger,       // any integer
  kNumber,
  kNumbers,       // an array of numbers, of one of `lengths` (none: any length)
  kBoolean,
  kString,
  kStrings,
  kObject,        // of schema `ref` (nullptr: any object)
  kObjects,       // an array of objects of schema `ref`
};

struct Member {
  const char* key;
  Kind kind;
  const char* ref = nullptr;  // kIndex...: the top-level array; kObject(s): the schema's name
  bool required = false;
  std::initializer_list<std::size_t> lengths = {};
};

// The sampler array of the enclosing animation, for animation.channels[].sampler.
constexpr const char* kOwnSamplers = "samplers of the animation";

struct Schema {
  const char* name;
  std::initializer_list<Member> members;
};

const Schema kSchemas[] = {
    {"glTF",
     {{"scene", Kind::kIndex, "scenes"}, {"extensionsUsed", Kind::kStrings}, {"extensionsRequired", Kind::kStrings},
      {"accessors", Kind::kObjects, "accessor"}, {"animations", Kind::kObjects, "animation"},
      {"buffers", Kind::kObjects, "buffer"}, {"bufferViews", Kind::kObjects, "bufferView"},
      {"cameras", Kind::kObjects, "camera"}, {"images", Kind::kObjects, "image"},
      {"materials", Kind::kObjects, "material"}, {"meshes", Kind::kObjects, "mesh"},
      {"nodes", Kind::kObjects, "node"}, {"samplers", Kind::kObjects, nullptr},
      {"scenes", Kind::kObjects, "scene"}, {"skins", Kind::kObjects, "skin"},
      {"textures", Kind::kObjects, "texture"}}},
    {"node",
     {{"camera", Kind::kIndex, "cameras"}, {"children", Kind::kIndices, "nodes"}, {"skin", Kind::kIndex, "skins"},
      {"matrix", Kind::kNumbers, nullptr, false, {16}}, {"mesh", Kind::kIndex, "meshes"},
      {"rotation", Kind::kNumbers, nullptr, false, {4}}, {"scale", Kind::kNumbers, nullptr, false, {3}},
      {"translation", Kind::kNumbers, nullptr, false, {3}}, {"weights", Kind::kNumbers}}},
    {"skin",
     {{"inverseBindMatrices", Kind::kIndex, "accessors"}, {"skeleton", Kind::kIndex, "nodes"},
      {"joints", Kind::kIndices, "nodes", true}}},
    {"scene", {{"nodes", Kind::kIndices, "nodes"}}},
    {"mesh", {{"primitives", Kind::kObjects, "primitive", true}, {"weights", Kind::kNumbers}}},
    {"primitive",
     {{"attributes", Kind::kIndexMap, "accessors", true}, {"indices", Kind::kIndex, "accessors"},
      {"material", Kind::kIndex, "materials"}, {"mode", Kind::kInteger}, {"targets", Kind::kIndexMaps, "accessors"}}},
    {"accessor",
     {{"normalized", Kind::kBoolean}, {"max", Kind::kNumbers}, {"min", Kind::kNumbers},
      {"sparse", Kind::kObject, "sparse"}}},
    {"sparse", {{"indices", Kind::kObject, nullptr}, {"values", Kind::kObject, nullptr}}},
    {"bufferView", {{"target", Kind::kInteger}}},
    {"buffer", {{"uri", Kind::kString}}},
    {"animation",
     {{"channels", Kind::kObjects, "channel", true}, {"samplers", Kind::kObjects, "animation sampler", true}}},
    {"channel", {{"sampler", Kind::kIndex, kOwnSamplers, true}, {"target", Kind::kObject, "target", true}}},
    {"target", {{"node", Kind::kIndex, "nodes"}, {"path", Kind::kString, nullptr, true}}},
    {"animation sampler",
     {{"input", Kind::kIndex, "accessors", true}, {"interpolation", Kind::kString},
      {"output", Kind::kIndex, "accessors", true}}},
    {"camera",
     {{"type", Kind::kString}, {"perspective", Kind::kObject, nullptr}, {"orthographic", Kind::kObject, nullptr}}},
    {"image", {{"uri", Kind::kString}, {"mimeType", Kind::kString}, {"bufferView", Kind::kIndex, "bufferViews"}}},
    {"texture", {{"sampler", Kind::kIndex, "samplers"}, {"source", Kind::kIndex, "images"}}},
    {"material",
     {{"pbrMetallicRoughness", Kind::kObject, "pbrMetallicRoughness"}, {"normalTexture", Kind::kObject, "textureInfo"},
      {"occlusionTexture", Kind::kObject, "textureInfo"}, {"emissiveTexture", Kind::kObject, "textureInfo"},
      {"emissiveFactor", Kind::kNumbers, nullptr, false, {3}}, {"alphaMode", Kind::kString},
      {"alphaCutoff", Kind::kNumber}, {"doubleSided", Kind::kBoolean}}},
    {"pbrMetallicRoughness",
     {{"baseColorFactor", Kind::kNumbers, nullptr, false, {4}}, {"baseColorTexture", Kind::kObject, "textureInfo"},
      {"metallicFactor", Kind::kNumber}, {"roughnessFactor", Kind::kNumber},
      {"metallicRoughnessTexture", Kind::kObject, "textureInfo"}}},
    {"textureInfo", {{"index", Kind::kIndex, "textures", true}, {"texCoord", Kind::kInteger}}},
};

const Schema* schema_named(const char* name) {
  if (!name) return nullptr;
  for (const Schema& s : kSchemas)
    if (std::string_view(s.name) == name) return &s;
  return nullptr;
}

// "nodes" -> "node", "meshes" -> "mesh", for "node 7 does not exist (4 nodes)".
std::string singular(std::string_view array) {
  if (array == kOwnSamplers) return "sampler";
  if (array == "meshes") return "mesh";
  return std::string(array.substr(0, array.size() - 1));
}

void check_schema(const json& doc, DocumentIssues& out) {
  auto issue = [&out](const char* code, std::string path, std::string message) {
    out.push_back({code, std::move(path), std::move(message)});
  };
  auto mismatch = [&](const std::string& at, const json& v, const char* type) {
    issue("TYPE_MISMATCH", at, "Type mismatch. Property value " + v.dump() + " is not a '" + type + "'.");
  };
  auto element_mismatch = [&](const std::string& at, const json& v, const char* type) {
    issue("ARRAY_TYPE_MISMATCH", at, "Type mismatch. Array element " + v.dump() + " is not a '" + type + "'.");
  };
  // An index at `at` into an array of `count` `ref`s.
  auto index = [&](const std::string& at, const json& v, const char* ref, std::size_t count) {
    if (!v.is_number_integer()) {
      mismatch(at, v, "integer");
    } else if (!v.is_number_unsigned() && v.get<std::int64_t>() < 0) {
      issue("INVALID_INDEX", at, v.dump() + ": an index must be a non-negative integer");
    } else if (v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) {
      // Below 2^31 the CheckPass reports an index past its array (all of them, with the rest) and
      // the Scene build refuses it; above, tinygltf would wrap it, so it is refused here, under
      // the same code and path.
      issue("UNRESOLVED_REFERENCE", at,
            singular(ref) + " " + v.dump() + " does not exist (" + std::to_string(count) + " " +
                (std::string_view(ref) == kOwnSamplers ? std::string(kOwnSamplers) : std::string(ref)) + ")");
    }
  };
  auto size_of = [&doc](const char* key) {
    auto it = doc.find(key);
    return it != doc.end() && it->is_array() ? it->size() : std::size_t{0};
  };
  struct Pending {
    const json* object;
    const Schema* schema;
    std::string at;
    const json* owner;  // the enclosing animation, for kOwnSamplers
  };
  // A queue, not recursion: depth costs no stack; objects come in document order, outer first.
  std::vector<Pending> pending{{&doc, &kSchemas[0], "", nullptr}};
  for (std::size_t next = 0; next < pending.size(); ++next) {
    const Pending p = pending[next];
    const json& o = *p.object;
    const std::string prefix = p.at.empty() ? "" : p.at + ".";
    const json* owner = std::string_view(p.schema->name) == "animation" ? &o : p.owner;
    for (const char* key : {"extensions", "name"}) {  // every object may have them
      auto it = o.find(key);
      if (it != o.end() && !(key[0] == 'e' ? it->is_object() : it->is_string()))
        mismatch(prefix + key, *it, key[0] == 'e' ? "object" : "string");
    }
    for (const Member& m : p.schema->members) {
      auto it = o.find(m.key);
      if (it == o.end()) {
        if (m.required) issue("UNDEFINED_PROPERTY", p.at, std::string("property '") + m.key + "' must be defined");
        continue;
      }
      const json& v = *it;
      const std::string at = prefix + m.key;
      const std::size_t count =
          m.ref == kOwnSamplers ? (owner && owner->contains("samplers") && (*owner)["samplers"].is_array()
                                       ? (*owner)["samplers"].size() : 0)
                                : m.ref ? size_of(m.ref) : 0;
      // One value of kind `k` (not an array kind) at `vat`; `element`: an element of the array at
      // `at` (where the validator files its ARRAY_TYPE_MISMATCH). False when it is not of its type.
      auto one = [&](Kind k, const std::string& vat, const json& x, bool element) {
        auto wrong = [&](const char* type) {
          element ? element_mismatch(at, x, type) : mismatch(vat, x, type);  // the validator's paths
          return false;
        };
        switch (k) {
          case Kind::kIndex:
            if (!x.is_number_integer()) return wrong("integer");
            index(vat, x, m.ref, count);
            return true;
          case Kind::kInteger: return x.is_number_integer() || wrong("integer");
          case Kind::kNumber: return x.is_number() || wrong("number");
          case Kind::kBoolean: return x.is_boolean() || wrong("boolean");
          case Kind::kString: return x.is_string() || wrong("string");
          case Kind::kIndexMap:
            if (!x.is_object()) return wrong("object");
            for (const auto& [name, value] : x.items()) index(vat + "." + name, value, m.ref, count);
            return true;
          case Kind::kObject:
            if (!x.is_object()) return wrong("object");
            if (const Schema* s = schema_named(m.ref)) pending.push_back({&x, s, vat, owner});
            return true;
          default: return wrong("array");
        }
      };
      const Kind element_kind = m.kind == Kind::kIndices   ? Kind::kIndex
                                : m.kind == Kind::kNumbers ? Kind::kNumber
                                : m.kind == Kind::kStrings ? Kind::kString
                                : m.kind == Kind::kIndexMaps ? Kind::kIndexMap
                                : m.kind == Kind::kObjects ? Kind::kObject
                                                           : m.kind;
      if (element_kind == m.kind) {  // not an array kind
        one(m.kind, at, v, false);
        continue;
      }
      if (!v.is_array()) {
        mismatch(at, v, "array");
        continue;
      }
      if (m.lengths.size() > 0 && std::find(m.lengths.begin(), m.lengths.end(), v.size()) == m.lengths.end()) {
        std::string valid;
        for (std::size_t n : m.lengths) valid += (valid.empty() ? "" : ", ") + std::to_string(n);
        issue("ARRAY_LENGTH_NOT_IN_LIST", at,
              "Invalid array length " + std::to_string(v.size()) + ". Valid lengths are: " + valid + ".");
        continue;
      }
      for (std::size_t i = 0; i < v.size(); ++i)
        if (!one(element_kind, at + "[" + std::to_string(i) + "]", v[i], true) &&
            (element_kind == Kind::kNumber || element_kind == Kind::kString))
          break;  // one mismatch per array of values
    }
  }
}

// Buffers are checked here, before tinygltf reads them, so each problem names the buffer and no
// declared size is ever allocated before the bytes behind it are known to exist. Returns each
// buffer's declared byteLength (0 where it has none).
std::vector<std::uint64_t> check_buffers(const json& doc, const Container& c,
                                         const std::filesystem::path& base_dir, DocumentIssues& out) {
  std::vector<std::uint64_t> lengths;
  auto it = doc.find("buffers");
  if (it == doc.end() || !it->is_array()) return lengths;  // check_schema() says so
  lengths.assign(it->size(), 0);
  auto issue = [&out](const char* code, std::string path, std::string message) {
    out.push_back({code, std::move(path), std::move(message)});
  };
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& b = (*it)[i];
    const std::string at = "buffers[" + std::to_string(i) + "]";
    if (!b.is_object()) continue;  // check_schema() refuses it
    auto length = b.find("byteLength");
    if (length == b.end()) {
      issue("UNDEFINED_PROPERTY", at, "property 'byteLength' must be defined");
      continue;
    }
    if (!length->is_number_unsigned() || length->get<std::uint64_t>() < 1) {
      issue(length->is_number_integer() ? "VALUE_NOT_IN_RANGE" : "TYPE_MISMATCH", at + ".byteLength",
            length->dump() + " is not a positive integer");
      continue;
    }
    const auto declared = length->get<std::uint64_t>();
    lengths[i] = declared;
    auto uri = b.find("uri");
    if (uri == b.end()) {
      if (!c.binary || i != 0) continue;  // unknown data: structure only (is_unknown_buffer())
      if (!c.has_bin)
        issue("BUFFER_MISSING_GLB_DATA", at, "refers to the GLB BIN chunk, which the file does not have");
      else if (declared > c.bin_size)
        issue("BUFFER_BYTE_LENGTH_MISMATCH", at + ".byteLength",
              std::to_string(declared) + " bytes declared, the GLB BIN chunk has " + std::to_string(c.bin_size));
      continue;
    }
    if (!uri->is_string()) {
      issue("TYPE_MISMATCH", at + ".uri", "not a string");
      continue;
    }
    const std::string& u = uri->get_ref<const std::string&>();
    if (is_data_uri(u)) {
      auto size = data_uri_decoded_size(u);
      if (!size) {
        issue("GLTF_INVALID", at + ".uri", "data URI is not base64");
        continue;
      }
      // tinygltf takes a data URI only when it holds exactly byteLength bytes; say so here, where
      // the buffer can be named (its own message quotes the whole URI).
      if (declared != *size)
        issue("BUFFER_BYTE_LENGTH_MISMATCH", at + ".byteLength",
              std::to_string(declared) + " bytes declared, the data URI holds " + std::to_string(*size));
      continue;
    }
    std::filesystem::path file = base_dir / uri_to_path(u);
    std::error_code ec;
    auto status = std::filesystem::status(file, ec);
    if (ec || !std::filesystem::is_regular_file(status)) {
      issue("GLTF_INVALID", at + ".uri", "external buffer \"" + u + "\" not found (" + file.string() + ")");
      continue;
    }
    std::uint64_t size = std::filesystem::file_size(file, ec);
    // Exactly byteLength bytes: tinygltf refuses any other size (with text that names no buffer),
    // and a file of another size is most likely not the buffer this glTF was written with.
    if (ec || declared != size)
      issue("BUFFER_BYTE_LENGTH_MISMATCH", at + ".byteLength",
            std::to_string(declared) + " bytes declared, but \"" + u + "\" (" + file.string() + ") has " +
                std::to_string(size) + " bytes");
  }
  return lengths;
}

bool is_index(const json& v) {
  return v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0);
}

// accessor.type as TINYGLTF_TYPE_*, or -1.
int accessor_type_of(const std::string& type) {
  static const std::pair<const char*, int> kTypes[] = {
      {"SCALAR", TINYGLTF_TYPE_SCALAR}, {"VEC2", TINYGLTF_TYPE_VEC2}, {"VEC3", TINYGLTF_TYPE_VEC3},
      {"VEC4", TINYGLTF_TYPE_VEC4},     {"MAT2", TINYGLTF_TYPE_MAT2}, {"MAT3", TINYGLTF_TYPE_MAT3},
      {"MAT4", TINYGLTF_TYPE_MAT4}};
  for (const auto& [name, value] : kTypes)
    if (type == name) return value;
  return -1;
}

// The bufferViews and accessors, checked on the JSON before tinygltf parses them, every problem
// under the Khronos validator's code and JSON path (buffer_view.dart and accessor.dart of
// glTF-Validator), in its order: the schema first (UNDEFINED_PROPERTY, TYPE_MISMATCH,
// VALUE_NOT_IN_RANGE...), then each object against what it refers to (bounds against the
// declared byteLength, alignment, strides). `buffer_lengths` are the buffers' declared lengths
// (check_buffers() has checked them).
// Accessors whose type or componentType (or sparse indices' componentType) glTF does not define
// are not refused: they go to `unusable`, their issue is not blocking.
void check_views_and_accessors(const json& doc, const std::vector<std::uint64_t>& buffer_lengths,
                               DocumentIssues& out, std::vector<std::size_t>& unusable) {
  auto issue = [&out](const char* code, std::string path, std::string message) {
    out.push_back({code, std::move(path), std::move(message)});
  };
  auto not_in_list = [&](std::size_t accessor, std::string path, std::string message) {
    out.push_back({"VALUE_NOT_IN_LIST", std::move(path), std::move(message) + "; the accessor cannot be read", false});
    if (unusable.empty() || unusable.back() != accessor) unusable.push_back(accessor);
  };
  const json empty = json::array();
  auto array_of = [&](const char* key) -> const json& {
    auto it = doc.find(key);
    return it != doc.end() && it->is_array() ? *it : empty;
  };
  // An optional unsigned integer member; nullopt (and an issue) when present but not one.
  // `std::nullopt` with no issue when absent. UINT64_MAX marks "present but bad".
  constexpr std::uint64_t kBad = ~std::uint64_t{0};
  auto is_reference = [](std::string_view key) { return key == "buffer" || key == "bufferView"; };
  auto uint_member = [&](const json& obj, const char* key, const std::string& at,
                         bool required) -> std::optional<std::uint64_t> {
    auto it = obj.find(key);
    if (it == obj.end()) {
      if (required) issue("UNDEFINED_PROPERTY", at, std::string("property '") + key + "' must be defined");
      return std::nullopt;
    }
    if (!it->is_number_integer()) {
      issue("TYPE_MISMATCH", at + "." + key, it->dump() + " is not an integer");
      return kBad;
    }
    if (!it->is_number_unsigned() && it->get<std::int64_t>() < 0) {
      if (is_reference(key))  // the validator's code for an index
        issue("INVALID_INDEX", at + "." + key, it->dump() + ": an index must be a non-negative integer");
      else
        issue("VALUE_NOT_IN_RANGE", at + "." + key, it->dump() + " is negative");
      return kBad;
    }
    return it->get<std::uint64_t>();
  };

  // bufferViews: their fields, kept for the accessors' checks (kBad: unusable).
  struct View {
    std::uint64_t offset = 0, length = kBad, stride = 0;
  };
  const json& views_json = array_of("bufferViews");
  std::vector<View> views(views_json.size());
  for (std::size_t i = 0; i < views_json.size(); ++i) {
    const json& v = views_json[i];
    const std::string at = "bufferViews[" + std::to_string(i) + "]";
    if (!v.is_object()) continue;  // check_schema() refuses it
    View& view = views[i];
    auto length = uint_member(v, "byteLength", at, true);
    if (length && *length != kBad && *length < 1) {
      issue("VALUE_NOT_IN_RANGE", at + ".byteLength", "0 is out of range (at least 1)");
      length = kBad;
    }
    auto stride = uint_member(v, "byteStride", at, false);
    if (stride && *stride != kBad) {
      if (*stride < 4 || *stride > 252) {
        issue("VALUE_NOT_IN_RANGE", at + ".byteStride", std::to_string(*stride) + " is not in [4, 252]");
        stride = kBad;
      } else {
        if (length && *length != kBad && *stride > *length)
          issue("BUFFER_VIEW_TOO_BIG_BYTE_STRIDE", at + ".byteStride",
                "byteStride " + std::to_string(*stride) + " is greater than byteLength " +
                    std::to_string(*length));
        if (*stride % 4 != 0)
          issue("VALUE_MULTIPLE_OF", at + ".byteStride", std::to_string(*stride) + " is not a multiple of 4");
        if (auto target = v.find("target"); target != v.end() && *target == 34963)
          issue("BUFFER_VIEW_INVALID_BYTE_STRIDE", at + ".byteStride",
                "only buffer views of vertex data can have byteStride (target is ELEMENT_ARRAY_BUFFER)");
      }
    }
    auto buffer = uint_member(v, "buffer", at, true);
    auto offset = uint_member(v, "byteOffset", at, false);
    if (buffer && *buffer != kBad && *buffer >= buffer_lengths.size()) {
      issue("UNRESOLVED_REFERENCE", at + ".buffer",
            "buffer " + std::to_string(*buffer) + " does not exist (" + std::to_string(buffer_lengths.size()) +
                " buffers)");
      buffer = kBad;
    }
    view.offset = offset.value_or(0);
    view.length = length.value_or(kBad);
    view.stride = stride.value_or(0);
    if (!buffer || *buffer == kBad || view.offset == kBad || view.length == kBad) {
      view.length = kBad;
      continue;
    }
    const std::uint64_t size = buffer_lengths[*buffer];
    if (view.offset >= size || view.length > size - view.offset) {
      issue("BUFFER_VIEW_TOO_LONG", at + (view.offset >= size ? ".byteOffset" : ".byteLength"),
            "bytes [" + std::to_string(view.offset) + ", " + std::to_string(view.offset + view.length) +
                ") do not fit buffers[" + std::to_string(*buffer) + "] (" + std::to_string(size) + " bytes)");
      view.length = kBad;
    }
  }

  // A byte range of `length` bytes at `offset` of bufferViews[v] (Accessor._checkByteOffsetAndLength).
  auto check_range = [&](const std::string& at, std::uint64_t offset, std::uint64_t csize,
                         std::uint64_t length, std::size_t v) {
    const View& view = views[v];
    if (view.offset == kBad) return;
    if (offset % csize != 0)
      issue("ACCESSOR_OFFSET_ALIGNMENT", at + ".byteOffset",
            "byteOffset " + std::to_string(offset) + " is not a multiple of the component size " +
                std::to_string(csize));
    if ((view.offset + offset) % csize != 0)
      issue("ACCESSOR_TOTAL_OFFSET_ALIGNMENT", at,
            "total byteOffset " + std::to_string(view.offset + offset) + " (with bufferViews[" +
                std::to_string(v) + "].byteOffset) is not a multiple of the component size " +
                std::to_string(csize));
    if (view.length == kBad) return;
    if (offset > view.length || length > view.length - offset)
      issue("ACCESSOR_TOO_LONG", offset > view.length ? at + ".byteOffset" : at,
            std::to_string(length) + " bytes from byte " + std::to_string(offset) +
                " do not fit bufferViews[" + std::to_string(v) + "] (" + std::to_string(view.length) +
                " bytes)");
  };
  auto view_ref = [&](const json& obj, const std::string& at, bool required) -> std::optional<std::size_t> {
    auto v = uint_member(obj, "bufferView", at, required);
    if (!v || *v == kBad) return std::nullopt;
    if (*v >= views.size()) {
      issue("UNRESOLVED_REFERENCE", at + ".bufferView",
            "bufferView " + std::to_string(*v) + " does not exist (" + std::to_string(views.size()) +
                " bufferViews)");
      return std::nullopt;
    }
    return static_cast<std::size_t>(*v);
  };

  const json& accessors = array_of("accessors");
  for (std::size_t i = 0; i < accessors.size(); ++i) {
    const json& a = accessors[i];
    const std::string at = "accessors[" + std::to_string(i) + "]";
    if (!a.is_object()) continue;  // check_schema() refuses it
    const auto view = view_ref(a, at, false);
    std::optional<std::uint64_t> offset;
    if (a.contains("bufferView")) {
      offset = uint_member(a, "byteOffset", at, false);
    } else if (a.contains("byteOffset")) {
      issue("UNSATISFIED_DEPENDENCY", at + ".byteOffset", "byteOffset needs bufferView to be defined");
    }
    auto ctype = uint_member(a, "componentType", at, true);
    if (ctype && *ctype != kBad && component_size(static_cast<int>(std::min<std::uint64_t>(*ctype, 1u << 30))) == 0) {
      not_in_list(i, at + ".componentType", std::to_string(*ctype) + " is not a glTF component type");
      ctype = kBad;
    }
    auto count = uint_member(a, "count", at, true);
    if (count && *count != kBad && (*count < 1 || *count > 0xFFFFFFFFull)) {
      issue("VALUE_NOT_IN_RANGE", at + ".count",
            std::to_string(*count) + (*count < 1 ? " is out of range (at least 1)"
                                                 : " is larger than any glTF buffer can hold"));
      count = kBad;
    }
    int type = -1;
    if (auto t = a.find("type"); t == a.end()) {
      issue("UNDEFINED_PROPERTY", at, "property 'type' must be defined");
    } else if (!t->is_string() || (type = accessor_type_of(t->get<std::string>())) < 0) {
      not_in_list(i, at + ".type", t->dump() + " is not SCALAR, VEC2, VEC3, VEC4, MAT2, MAT3 or MAT4");
    }
    if (auto n = a.find("normalized"); n != a.end() && *n == true && ctype &&
                                       (*ctype == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                                        *ctype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
      issue("ACCESSOR_NORMALIZED_INVALID", at + ".normalized",
            "only (UNSIGNED_)BYTE and (UNSIGNED_)SHORT accessors can be normalized");
    const bool matrix = columns_of_type(type) > 1;
    if (matrix && offset && *offset != kBad && *offset % 4 != 0)
      issue("ACCESSOR_MATRIX_ALIGNMENT", at + ".byteOffset",
            "byteOffset " + std::to_string(*offset) + ": matrix accessors must be aligned to 4 bytes");
    if (!ctype || *ctype == kBad || !count || *count == kBad || type < 0) continue;
    const int component_type = static_cast<int>(*ctype);
    const auto csize = static_cast<std::uint64_t>(component_size(component_type));
    const std::uint64_t element = element_size(type, component_type);
    if (view && (!offset || *offset != kBad)) {
      const View& v = views[*view];
      if (v.stride != 0 && v.stride != kBad && v.stride < element)
        issue("ACCESSOR_SMALL_BYTESTRIDE", at,
              "bufferViews[" + std::to_string(*view) + "].byteStride " + std::to_string(v.stride) +
                  " is less than one element (" + std::to_string(element) + " bytes)");
      const std::uint64_t stride = v.stride != 0 && v.stride != kBad ? v.stride : packed_stride(type, component_type);
      check_range(at, offset.value_or(0), csize, stride * (*count - 1) + element, *view);
    }
    auto sp = a.find("sparse");
    if (sp == a.end() || !sp->is_object()) continue;
    const std::string sat = at + ".sparse";
    auto scount = uint_member(*sp, "count", sat, true);
    if (scount && *scount != kBad && *scount < 1) {
      issue("VALUE_NOT_IN_RANGE", sat + ".count", "0 is out of range (at least 1)");
      scount = kBad;
    }
    if (scount && *scount != kBad && *scount > *count)
      issue("ACCESSOR_SPARSE_COUNT_OUT_OF_RANGE", sat + ".count",
            "the sparse part overrides " + std::to_string(*scount) + " elements, more than the accessor's " +
                std::to_string(*count));
    for (const char* part : {"indices", "values"}) {
      const std::string pat = sat + "." + part;
      auto p = sp->find(part);
      if (p == sp->end()) {
        issue("UNDEFINED_PROPERTY", sat, std::string("property '") + part + "' must be defined");
        continue;
      }
      const auto pview = view_ref(*p, pat, true);
      auto poffset = uint_member(*p, "byteOffset", pat, false);
      int ptype = component_type;
      if (std::string(part) == "indices") {
        auto itype = uint_member(*p, "componentType", pat, true);
        if (itype && *itype != 5121 && *itype != 5123 && *itype != 5125 && *itype != kBad) {
          not_in_list(i, pat + ".componentType",
                      std::to_string(*itype) + " is not UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
          itype = kBad;
        }
        ptype = itype && *itype != kBad ? static_cast<int>(*itype) : -1;
      }
      if (!pview) continue;
      if (views[*pview].stride != 0)
        issue("BUFFER_VIEW_INVALID_BYTE_STRIDE", pat + ".bufferView",
              "bufferViews[" + std::to_string(*pview) + "] has byteStride; sparse data is tightly packed");
      if (ptype < 0 || !scount || *scount == kBad || (poffset && *poffset == kBad)) continue;
      const int ptype_columns = std::string(part) == "indices" ? TINYGLTF_TYPE_SCALAR : type;
      const std::uint64_t pelement = element_size(ptype_columns, ptype);
      check_range(pat, poffset.value_or(0), static_cast<std::uint64_t>(component_size(ptype)),
                  packed_stride(ptype_columns, ptype) * (*scount - 1) + pelement, *pview);
    }
  }
}

std::string index_path(const char* array, std::size_t i) {
  return std::string(array) + "[" + std::to_string(i) + "]";
}

// What else tinygltf refuses a file for, checked here so that the error names the object and
// property (tinygltf's text names neither: "'attributes' property is missing in Primitive.").
// Run after check_schema() and check_views_and_accessors() found nothing.
Status check_tinygltf_requirements(const json& doc) {
  auto size_of = [&doc](const char* key) {
    auto it = doc.find(key);
    return it != doc.end() && it->is_array() ? it->size() : std::size_t{0};
  };
  auto is_index_below = [](const json* v, std::size_t n) { return v && is_index(*v) && v->get<std::uint64_t>() < n; };
  auto member = [](const json& o, const char* key) -> const json* {
    auto it = o.find(key);
    return it == o.end() ? nullptr : &*it;
  };
  const std::size_t accessors = size_of("accessors"), views = size_of("bufferViews");
  if (auto it = doc.find("meshes"); it != doc.end()) {
    for (std::size_t i = 0; i < it->size(); ++i) {
      const json& prims = (*it)[i]["primitives"];  // check_schema(): an array of objects
      for (std::size_t j = 0; j < prims.size(); ++j) {
        const std::string pat = index_path("meshes", i) + "." + index_path("primitives", j);
        if (const json* indices = member(prims[j], "indices")) {  // check_schema(): an index
          if (!is_index_below(indices, accessors))
            return fail(pat, ".indices: accessor ", indices->dump(), " does not exist (", accessors, " accessors)")
                .with_code("UNRESOLVED_REFERENCE");
          const json& a = doc["accessors"][indices->get<std::size_t>()];
          if (!is_index_below(member(a, "bufferView"), views))
            return fail(pat, ".indices: accessors[", indices->dump(), "] has no bufferView")
                .with_code("GLTF_INVALID");  // tinygltf's rule; the validator reads zeros
        }
      }
    }
  }
  if (auto it = doc.find("cameras"); it != doc.end()) {
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string at = index_path("cameras", i);
      const json* type = member((*it)[i], "type");
      const std::string kind = type && type->is_string() ? type->get<std::string>() : "";
      if (!type) return fail(at, ": property 'type' must be defined").with_code("UNDEFINED_PROPERTY");
      if (kind != "perspective" && kind != "orthographic")
        return fail(at, ".type: ", type->dump(), ", expected \"perspective\" or \"orthographic\"")
            // The validator's VALUE_NOT_IN_LIST is a warning; tinygltf refuses the file.
            .with_code(type->is_string() ? "GLTF_INVALID" : "TYPE_MISMATCH");
      const json* params = member((*it)[i], kind.c_str());
      if (!params) return fail(at, ": property '", kind, "' must be defined").with_code("UNDEFINED_PROPERTY");
      if (!params->is_object())
        return fail(at, ".", kind, ": ", params->type_name(), ", expected an object").with_code("TYPE_MISMATCH");
      const std::vector<const char*> required = kind == "perspective" ? std::vector<const char*>{"yfov", "znear"}
                                                                    : std::vector<const char*>{"xmag", "ymag", "zfar", "znear"};
      for (const char* key : required) {
        const json* v = member(*params, key);
        if (!v)
          return fail(at, ".", kind, ": property '", key, "' must be defined").with_code("UNDEFINED_PROPERTY");
        if (!v->is_number())
          return fail(at, ".", kind, ".", key, ": ", v->dump(), ", expected a number").with_code("TYPE_MISMATCH");
      }
    }
  }
  if (auto it = doc.find("images"); it != doc.end()) {
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string at = index_path("images", i);
      const json* uri = member((*it)[i], "uri");
      const json* view = member((*it)[i], "bufferView");
      if (!uri == !view)
        return fail(at, ": needs exactly one of uri and bufferView").with_code("ONE_OF_MISMATCH");
      if (view && !is_index_below(view, views))
        return fail(at, ".bufferView: bufferView ", view->dump(), " does not exist (", views, " bufferViews)")
            .with_code("UNRESOLVED_REFERENCE");
    }
  }
  if (auto ext = doc.find("extensions"); ext != doc.end() && ext->is_object()) {
    auto lights = ext->find("KHR_lights_punctual");
    const json* list = lights != ext->end() && lights->is_object() ? member(*lights, "lights") : nullptr;
    for (std::size_t i = 0; list && list->is_array() && i < list->size(); ++i) {
      const std::string at = "extensions.KHR_lights_punctual." + index_path("lights", i);
      const json& light = (*list)[i];
      const json* type = light.is_object() ? member(light, "type") : nullptr;
      if (!type || !type->is_string())
        return fail(at, ".type: ", type ? type->dump() : "missing", ", expected \"directional\", \"point\" or \"spot\"")
            .with_code(type ? "TYPE_MISMATCH" : "UNDEFINED_PROPERTY");
      if (type->get<std::string>() == "spot" && !(member(light, "spot") && member(light, "spot")->is_object()))
        return fail(at, ".spot: missing (a spot light needs one)").with_code("UNDEFINED_PROPERTY");
    }
  }
  return Status::ok();
}

// tinygltf would decode every image; skelpipe passes images through by URI or bufferView.
bool keep_image_undecoded(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                          const unsigned char*, int, void*) {
  return true;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& ch : s)
    if (ch == '\n') ch = ';';
  return s;
}

// True when buffers[i] has no data: no uri, and not the GLB BIN chunk (buffers[0] of a GLB).
bool is_unknown_buffer(const json& doc, const Container& c, std::size_t i) {
  auto buffers = doc.find("buffers");
  if (buffers == doc.end() || !buffers->is_array() || i >= buffers->size()) return false;
  const json& b = (*buffers)[i];
  return b.is_object() && !b.contains("uri") && !(c.binary && i == 0);
}

std::vector<std::size_t> unknown_buffers(const json& doc, const Container& c) {
  std::vector<std::size_t> out;
  if (auto buffers = doc.find("buffers"); buffers != doc.end() && buffers->is_array())
    for (std::size_t i = 0; i < buffers->size(); ++i)
      if (is_unknown_buffer(doc, c, i)) out.push_back(i);
  return out;
}

// True when buffers[0] is the GLB-stored buffer (no uri), which is then read in place.
bool bin_chunk_is_buffer0(const json& doc, const Container& c) {
  if (!c.binary || !c.has_bin) return false;
  auto buffers = doc.find("buffers");
  return buffers != doc.end() && buffers->is_array() && !buffers->empty() &&
         (*buffers)[0].is_object() && !(*buffers)[0].contains("uri");
}

void append_u32(std::string& out, std::uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);  // little-endian, as GLB
  out.append(b, 4);
}

// The JSON tinygltf is handed in place of the file's, when it differs: buffers[0] 4 bytes long when
// the GLB BIN chunk is read in place (`bin_in_place`), and each buffer of `unknown` (no data) a
// 4-byte data URI, which tinygltf can load (it refuses a .gltf buffer without uri). `doc` is the
// parsed JSON; it is changed only for the moment of writing the stand-in's text.
std::string stand_in_json(json& doc, bool bin_in_place, const std::vector<std::size_t>& unknown,
                          const std::vector<std::size_t>& unusable, bool drop_images) {
  // An accessor tinygltf would refuse for its type (unknown_type.gltf) is a SCALAR FLOAT to it.
  std::vector<json> kept_accessors;
  kept_accessors.reserve(unusable.size());
  for (std::size_t i : unusable) {
    json& a = doc["accessors"][i];
    kept_accessors.push_back(a);
    a["type"] = "SCALAR";
    a["componentType"] = TINYGLTF_COMPONENT_TYPE_FLOAT;
    if (auto sp = a.find("sparse"); sp != a.end() && sp->is_object() && sp->contains("indices") &&
                                    (*sp)["indices"].is_object())
      (*sp)["indices"]["componentType"] = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    a.erase("min");
    a.erase("max");
  }
  std::optional<json> declared;
  if (bin_in_place) declared = std::exchange(doc["buffers"][0]["byteLength"], 4);
  std::vector<json> kept;
  kept.reserve(unknown.size());
  for (std::size_t i : unknown)
    kept.push_back(std::exchange(doc["buffers"][i],
                                 json{{"byteLength", 4}, {"uri", "data:application/octet-stream;base64,AAAAAA=="}}));
  json images;
  if (auto it = doc.find("images"); drop_images && it != doc.end()) {
    images = std::move(*it);
    doc.erase(it);
  }
  // The parser accepted only valid UTF-8, so `replace` never replaces anything here.
  std::string text = doc.dump(-1, ' ', false, json::error_handler_t::replace);
  if (declared) doc["buffers"][0]["byteLength"] = std::move(*declared);
  for (std::size_t k = 0; k < unknown.size(); ++k) doc["buffers"][unknown[k]] = std::move(kept[k]);
  for (std::size_t k = 0; k < unusable.size(); ++k) doc["accessors"][unusable[k]] = std::move(kept_accessors[k]);
  if (!images.is_null()) doc["images"] = std::move(images);
  return text;
}

// tinygltf copies a GLB's BIN chunk into its own buffer (a zero-fill, then a memcpy: two passes
// over as much fresh memory as the file). It is handed a stand-in instead: the JSON of
// stand_in_json() and a 4-byte BIN chunk; the reader decodes the real chunk in place. The stand-in
// has no images either: tinygltf would hand its image loader a pointer into buffer 0 at each
// image's bufferView, past the stand-in's 4 bytes (skelpipe passes images through from the
// document's own JSON and never reads tinygltf's). `doc` is the parsed JSON (checked: buffers[0]
// fits in the chunk).
std::string stand_in_glb(json& doc, bool bin_in_place, const std::vector<std::size_t>& unknown,
                         const std::vector<std::size_t>& unusable) {
  std::string text = stand_in_json(doc, bin_in_place, unknown, unusable, true);
  text.append((4 - text.size() % 4) % 4, ' ');
  std::string glb;
  glb.reserve(12 + 8 + text.size() + 8 + 4);
  append_u32(glb, kGlbMagic);
  append_u32(glb, 2);
  append_u32(glb, static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + 4));
  append_u32(glb, static_cast<std::uint32_t>(text.size()));
  append_u32(glb, kChunkJson);
  glb += text;
  append_u32(glb, 4);
  append_u32(glb, kChunkBin);
  append_u32(glb, 0);
  return glb;
}

// `stand_in`: tinygltf is handed stand_in_json()'s text rather than the file's (the JSON changed,
// or buffers need standing in for).
Result<tinygltf::Model> load_model(const Container& c, json& doc,
                                   bool bin_in_place, bool stand_in,
                                   const std::vector<std::size_t>& unknown,
                                   const std::vector<std::size_t>& unusable,
                                   const std::filesystem::path& base_dir,
                                   std::vector<std::string>& warnings) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_image_undecoded, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  bool ok = false;
  if (!c.binary && stand_in) {
    const std::string text = stand_in_json(doc, false, unknown, unusable, false);
    ok = loader.LoadASCIIFromString(&model, &err, &warn, text.data(), static_cast<unsigned>(text.size()),
                                    base_dir.string());
  } else if (stand_in) {
    const std::string glb = stand_in_glb(doc, bin_in_place, unknown, unusable);
    ok = loader.LoadBinaryFromMemory(&model, &err, &warn,
                                     reinterpret_cast<const unsigned char*>(glb.data()),
                                     static_cast<unsigned>(glb.size()), base_dir.string());
  } else {
    // A GLB whose buffers all have a uri (no BIN chunk read in place): tinygltf gets its JSON chunk
    // as text, never the container, which glb_container.h has checked already and tinygltf would
    // refuse for a chunk of unknown type, which the spec says to skip.
    ok = loader.LoadASCIIFromString(&model, &err, &warn, c.json_text.data(),
                                    static_cast<unsigned>(c.json_text.size()), base_dir.string());
  }
  if (!warn.empty()) warnings.push_back("tinygltf: " + trim(warn));
  if (!ok) return fail(trim(err.empty() ? std::string("could not be parsed as glTF") : err));
  return model;
}

Vec3 vec3_or(const std::vector<double>& v, Vec3 fallback) {
  return v.size() == 3 ? Vec3(v[0], v[1], v[2]) : fallback;
}

Status read_nodes(const tinygltf::Model& model, Scene& scene, std::vector<std::string>& warnings) {
  const std::size_t n = model.nodes.size();
  scene.nodes.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const tinygltf::Node& src = model.nodes[i];
    Node& node = scene.nodes[i];
    const std::string at = index_path("nodes", i);
    node.name = src.name;
    node.translation = vec3_or(src.translation, Vec3(0.0));
    node.scale = vec3_or(src.scale, Vec3(1.0));
    if (src.rotation.size() == 4)
      node.rotation = Quat::xyzw(src.rotation[0], src.rotation[1], src.rotation[2], src.rotation[3]);
    if (src.matrix.size() == 16) {
      const Mat4 m = node_matrix(src);
      node.matrix = m;
      // A matrix that is not T * R * S is kept as it is (the Scene holds the matrix); validate
      // calls it NODE_MATRIX_NON_TRS, as the validator does, since no TRS channel can animate it.
      if (auto trs = decompose_trs(m)) {
        node.translation = trs->translation;
        node.rotation = trs->rotation;
        node.scale = trs->scale;
      }
    }
    for (double c : {node.translation.x, node.translation.y, node.translation.z, node.scale.x,
                     node.scale.y, node.scale.z, node.rotation.x, node.rotation.y, node.rotation.z,
                     node.rotation.w})
      if (!std::isfinite(c)) return fail(at, ": transform has a non-finite value");
    const double norm = node.rotation.norm();
    if (!(norm > kMinQuatNorm)) return fail(at, ".rotation: quaternion norm ", norm, ", expected 1");
    // Validate is stricter (ROTATION_NON_UNIT, an error, as the Khronos validator has it): a file
    // that says its rotation is unit and is not is broken; but a reader can use its direction, so
    // the other verbs normalise it and say so.
    if (std::abs(norm - 1.0) > kUnitNormTolerance)
      warnings.push_back(at + ".rotation: quaternion norm " + std::to_string(norm) +
                         ", normalised (expected 1 +/- " + std::to_string(kUnitNormTolerance) + ")");
    node.rotation = node.rotation.normalized();
    if (src.mesh >= 0) {
      if (static_cast<std::size_t>(src.mesh) >= model.meshes.size())
        return fail(at, ".mesh: mesh ", src.mesh, " does not exist");
      const tinygltf::Mesh& mesh = model.meshes[static_cast<std::size_t>(src.mesh)];
      node.mesh = src.mesh;
      if (!mesh.primitives.empty())
        node.morph_target_count = static_cast<int>(mesh.primitives[0].targets.size());
      node.weights = !src.weights.empty() ? src.weights : mesh.weights;
    }
    node.skin = src.skin;
    for (std::size_t k = 0; k < src.children.size(); ++k) {
      int child = src.children[k];
      const std::string ck = at + ".children[" + std::to_string(k) + "]";
      if (child < 0 || static_cast<std::size_t>(child) >= n)
        return fail(ck, ": node ", child, " does not exist (", n, " nodes)");
      if (static_cast<std::size_t>(child) == i) return fail(ck, ": node is its own child");
      Node& c = scene.nodes[static_cast<std::size_t>(child)];
      if (c.parent.valid())
        return fail(ck, ": node ", child, " already has parent ", c.parent.value,
                    " (a node has at most one parent)");
      c.parent = NodeId(static_cast<std::int32_t>(i));
      node.children.push_back(NodeId(child));
    }
  }
  // With one parent per node, the hierarchy is a forest unless some nodes form a cycle; those are
  // exactly the nodes no root reaches.
  std::vector<NodeId> order = topological_order(scene);
  if (order.size() != n) {
    std::vector<bool> reached(n, false);
    for (NodeId id : order) reached[static_cast<std::size_t>(id.value)] = true;
    std::size_t first = 0;
    while (reached[first]) ++first;
    std::string cycle = std::to_string(first);
    NodeId at = scene.nodes[first].parent;
    for (std::size_t steps = 0; at.valid() && at.value != static_cast<int>(first) && steps < 8;
         ++steps, at = scene.node(at).parent)
      cycle = std::to_string(at.value) + " -> " + cycle;
    return fail(index_path("nodes", first), ".children: node cycle (", cycle, " -> ...)");
  }
  for (std::size_t s = 0; s < model.scenes.size(); ++s) {
    std::vector<NodeId> roots;
    for (int root : model.scenes[s].nodes) {
      if (root < 0 || static_cast<std::size_t>(root) >= n)
        return fail(index_path("scenes", s), ".nodes: node ", root, " does not exist");
      roots.push_back(NodeId(root));
    }
    scene.scenes.push_back(std::move(roots));
  }
  scene.default_scene = model.defaultScene;
  return Status::ok();
}

Status read_skins(const SourceDocument& source, Scene& scene) {
  const tinygltf::Model& model = source.model;
  for (std::size_t i = 0; i < model.skins.size(); ++i) {
    const tinygltf::Skin& src = model.skins[i];
    const std::string at = index_path("skins", i);
    Skin skin;
    skin.name = src.name;
    for (std::size_t j = 0; j < src.joints.size(); ++j) {
      int node = src.joints[j];
      if (node < 0 || static_cast<std::size_t>(node) >= scene.nodes.size())
        return fail(at, ".joints[", j, "]: node ", node, " does not exist");
      skin.joints.push_back(NodeId(node));
    }
    if (src.skeleton >= 0) {
      if (static_cast<std::size_t>(src.skeleton) >= scene.nodes.size())
        return fail(at, ".skeleton: node ", src.skeleton, " does not exist");
      skin.skeleton = NodeId(src.skeleton);
    }
    skin.inverse_bind_matrices.assign(skin.joints.size(), Mat4(1.0));
    if (src.inverseBindMatrices >= 0) {
      auto ibm = read_accessor(source, src.inverseBindMatrices, at + ".inverseBindMatrices");
      if (!ibm) return ibm.error();
      if (ibm->components != 16 || ibm->component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
        return fail(at, ".inverseBindMatrices: expected MAT4 FLOAT");
      if (ibm->count < skin.joints.size())
        return fail(at, ".inverseBindMatrices: ", ibm->count, " matrices for ",
                    skin.joints.size(), " joints");
      for (std::size_t j = 0; j < skin.joints.size(); ++j)
        for (int k = 0; k < 16; ++k)
          skin.inverse_bind_matrices[j][k / 4][k % 4] = ibm->values[j * 16 + static_cast<std::size_t>(k)];
    }
    scene.skins.push_back(std::move(skin));
  }
  for (std::size_t i = 0; i < scene.nodes.size(); ++i) {
    int s = scene.nodes[i].skin;
    if (s >= 0 && static_cast<std::size_t>(s) >= scene.skins.size())
      return fail(index_path("nodes", i), ".skin: skin ", s, " does not exist");
  }
  return Status::ok();
}

std::optional<Path> path_from_string(const std::string& s) {
  if (s == "translation") return Path::translation;
  if (s == "rotation") return Path::rotation;
  if (s == "scale") return Path::scale;
  if (s == "weights") return Path::weights;
  return std::nullopt;
}

Result<Interpolation> interpolation_of(const json& sampler, const std::string& at) {
  auto it = sampler.find("interpolation");
  if (it == sampler.end()) return Interpolation::linear;  // glTF default
  if (!it->is_string()) return fail(at, ".interpolation: not a string");
  const auto& s = it->get_ref<const std::string&>();
  if (s == "LINEAR") return Interpolation::linear;
  if (s == "STEP") return Interpolation::step;
  if (s == "CUBICSPLINE") return Interpolation::cubic_spline;
  return fail(at, ".interpolation: \"", s, "\" is not STEP, LINEAR or CUBICSPLINE");
}

Result<int> index_field(const json& obj, const char* key, const std::string& at) {
  auto it = obj.find(key);
  if (it == obj.end()) return fail(at, ".", key, ": missing");
  if (!it->is_number_integer() || it->get<std::int64_t>() < 0 ||
      it->get<std::int64_t>() > std::numeric_limits<int>::max())
    return fail(at, ".", key, ": not a valid index");
  return static_cast<int>(it->get<std::int64_t>());
}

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
void count_inputs(const json& anim, TimesCache& cache) {
  if (!anim.is_object()) return;
  auto samplers = anim.find("samplers");
  if (samplers == anim.end() || !samplers->is_array()) return;
  for (const json& sampler : *samplers) {
    if (!sampler.is_object()) continue;
    auto input = sampler.find("input");
    if (input != sampler.end() && is_index(*input) && input->get<std::uint64_t>() < cache.size())
      ++cache[input->get<std::size_t>()].uses_left;
  }
}

// Reads samplers[index] as the sampler of a `path` channel on `target`.
Result<Sampler> read_sampler(const SourceDocument& source, const json& sampler, Path path,
                             const Node& target, const std::string& at, TimesCache& times_cache,
                             std::vector<std::string>& warnings) {
  Sampler s;
  auto interpolation = interpolation_of(sampler, at);
  if (!interpolation) return interpolation.error();
  s.interpolation = *interpolation;
  s.components = components_of(path, target);
  if (s.components == 0)
    return fail(at, ": weights channel on a node whose mesh has no morph targets");
  auto input_index = index_field(sampler, "input", at);
  if (!input_index) return input_index.error();
  auto output_index = index_field(sampler, "output", at);
  if (!output_index) return output_index.error();

  const auto input_slot = static_cast<std::size_t>(*input_index);
  if (input_slot >= times_cache.size() || !times_cache[input_slot].decoded) {
    auto input = read_accessor(source, *input_index, at + ".input");
    if (!input) return input.error();
    if (input->components != 1 || input->component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
      return fail(at, ".input (accessors[", *input_index, "]): key times must be SCALAR FLOAT");
    if (input->count == 0) return fail(at, ".input (accessors[", *input_index, "]): no keys");
    const std::vector<double>& times = input->values;
    if (std::size_t k = first_non_finite(times); k < times.size())
      return fail(at, ".input (accessors[", *input_index, "]): key ", k, " time is not finite");
    for (std::size_t k = 1; k < times.size(); ++k)
      if (!(times[k] > times[k - 1]))
        return fail(at, ".input (accessors[", *input_index, "]): key ", k, " (t=", times[k],
                    ") is not after key ", k - 1, " (t=", times[k - 1],
                    "); key times must strictly increase");
    DecodedTimes& decoded = times_cache[input_slot];  // read_accessor checked input_slot
    decoded.times = std::move(input->values);
    decoded.decoded = true;
  }
  DecodedTimes& cached = times_cache[input_slot];
  s.times = cached.times;
  if (cached.uses_left > 0) --cached.uses_left;
  if (cached.uses_left == 0) {  // a later user (an overcount) decodes the times again
    cached.times = KeyTimes();
    cached.decoded = false;
  }

  const std::string out_at = at + ".output (accessors[" + std::to_string(*output_index) + "])";
  auto output = read_accessor(source, *output_index, at + ".output");
  if (!output) return output.error();
  const int expected_type_components = path == Path::weights ? 1 : s.components;
  if (output->components != expected_type_components)
    return fail(out_at, ": ", to_string(path), " needs ",
                path == Path::rotation ? "VEC4" : path == Path::weights ? "SCALAR" : "VEC3",
                " values, got ", output->components, " components");
  const bool float_or_normalized =
      output->component_type == TINYGLTF_COMPONENT_TYPE_FLOAT || output->normalized;
  if (path == Path::rotation && !float_or_normalized)
    return fail(out_at, ": rotations must be FLOAT or normalized BYTE/SHORT");
  const std::size_t expected = s.times.size() * s.stride();
  if (output->values.size() != expected)
    return fail(out_at, ": ", output->values.size() / static_cast<std::size_t>(s.components),
                " values for ", s.times.size(), " keys, expected ",
                expected / static_cast<std::size_t>(s.components),
                s.interpolation == Interpolation::cubic_spline ? " (3 per key for CUBICSPLINE)" : "");
  if (std::size_t v = first_non_finite(output->values); v < output->values.size())
    return fail(out_at, ": key ", v / s.stride(), " has a non-finite value");
  s.values = std::move(output->values);
  if (path == Path::rotation && s.interpolation != Interpolation::cubic_spline) {
    // Keys are rotations: make them unit once here so that sampling never has to. Quantised
    // (normalized integer) keys are off unit length by design; float keys that are off by more
    // than the tolerance are worth a word.
    for (std::size_t k = 0; k < s.key_count(); ++k) {
      double* q = s.values.data() + 4 * k;
      const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (!(norm > kMinQuatNorm))
        return fail(out_at, ": key ", k, " (t=", s.times[k], ") is a zero quaternion");
      if (!output->normalized && std::abs(norm - 1.0) > kUnitNormTolerance)
        warnings.push_back(out_at + ": key " + std::to_string(k) + " quaternion norm " +
                           std::to_string(norm) + ", normalised");
      // One division and four products instead of four divisions (within an ulp of them): the
      // divisions were half the reading of a 720k-rotation-key clip.
      const double inv = 1.0 / norm;
      for (int c = 0; c < 4; ++c) q[c] *= inv;
    }
  }
  return s;
}

// animations[ai] of the document, its channels on `nodes` (the scene's nodes as read); `origin`
// receives how its samplers and channels map onto the file's.
Result<Animation> read_animation(const json& src, std::size_t ai, const SourceDocument& source,
                                 const std::vector<Node>& nodes, TimesCache& times_cache,
                                 AnimationOrigin& origin, std::vector<std::string>& warnings) {
  const std::string at = index_path("animations", ai);
  if (!src.is_object()) return fail(at, ": not an object");
  Animation anim;
  anim.source_index = static_cast<int>(ai);
  if (auto name = src.find("name"); name != src.end() && name->is_string())
    anim.name = name->get<std::string>();
  const json empty = json::array();
  auto samplers_it = src.find("samplers");
  auto channels_it = src.find("channels");
  const json& samplers = samplers_it != src.end() && samplers_it->is_array() ? *samplers_it : empty;
  const json& channels = channels_it != src.end() && channels_it->is_array() ? *channels_it : empty;
  std::vector<int> model_sampler(samplers.size(), -1);  // source sampler -> model sampler
  for (std::size_t ci = 0; ci < channels.size(); ++ci) {
    const json& ch = channels[ci];
    const std::string cat = at + ".channels[" + std::to_string(ci) + "]";
    if (!ch.is_object()) return fail(cat, ": not an object");
    auto target = ch.find("target");
    if (target == ch.end() || !target->is_object()) return fail(cat, ".target: missing");
    auto path_it = target->find("path");
    if (path_it == target->end() || !path_it->is_string()) return fail(cat, ".target.path: missing");
    auto path = path_from_string(path_it->get<std::string>());
    if (!path || target->find("node") == target->end()) {
      origin.passthrough.push_back(static_cast<int>(ci));  // e.g. KHR_animation_pointer
      continue;
    }
    auto node = index_field(*target, "node", cat + ".target");
    if (!node) return node.error();
    if (static_cast<std::size_t>(*node) >= nodes.size())
      return fail(cat, ".target.node: node ", *node, " does not exist (", nodes.size(), " nodes)");
    auto sampler = index_field(ch, "sampler", cat);
    if (!sampler) return sampler.error();
    if (static_cast<std::size_t>(*sampler) >= samplers.size())
      return fail(cat, ".sampler: sampler ", *sampler, " does not exist (", samplers.size(),
                  " samplers)");
    int& ms = model_sampler[static_cast<std::size_t>(*sampler)];
    const Node& target_node = nodes[static_cast<std::size_t>(*node)];
    const std::string sat = at + ".samplers[" + std::to_string(*sampler) + "]";
    if (ms < 0) {
      auto s = read_sampler(source, samplers[static_cast<std::size_t>(*sampler)], *path,
                            target_node, sat, times_cache, warnings);
      if (!s) return s.error();
      ms = static_cast<int>(anim.samplers.size());
      anim.samplers.push_back(std::move(*s));
      origin.sampler_source.push_back(*sampler);
    } else if (anim.samplers[static_cast<std::size_t>(ms)].components !=
               components_of(*path, target_node)) {
      return fail(cat, ": shares ", sat, " with a channel of another value size");
    }
    anim.channels.push_back(Channel{NodeId(*node), *path, ms});
    origin.channel_source.push_back(static_cast<int>(ci));
  }
  origin.shape = shape_of(anim);
  return anim;
}

Status read_animations(const json& doc, const SourceDocument& source, Scene& scene,
                       std::vector<AnimationOrigin>& origins, std::vector<std::string>& warnings) {
  auto it = doc.find("animations");
  if (it == doc.end()) return Status::ok();
  if (!it->is_array()) return fail("animations: not an array");
  TimesCache times_cache(source.model.accessors.size());  // across animations too
  for (const json& anim : *it) count_inputs(anim, times_cache);
  for (std::size_t ai = 0; ai < it->size(); ++ai) {
    AnimationOrigin origin;
    auto anim = read_animation((*it)[ai], ai, source, scene.nodes, times_cache, origin, warnings);
    if (!anim) return anim.error();
    scene.animations.push_back(std::move(*anim));
    origins.push_back(std::move(origin));
  }
  return Status::ok();
}

}  // namespace

std::uint64_t shape_fingerprint(const Animation& animation) { return shape_of(animation); }

Mat4 node_matrix(const tinygltf::Node& node) {
  Mat4 m(1.0);
  if (node.matrix.size() != 16) return m;
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row)
      m[col][row] = node.matrix[static_cast<std::size_t>(col * 4 + row)];  // column-major
  return m;
}

bool is_as_read(const SourceDocument& source, const Animation& animation) {
  const int ai = animation.source_index;
  if (ai < 0 || static_cast<std::size_t>(ai) >= source.animations.size()) return false;
  if (shape_of(animation) != source.animations[static_cast<std::size_t>(ai)].shape) return false;
  const json& src = source.json["animations"][static_cast<std::size_t>(ai)];
  TimesCache times_cache(source.model.accessors.size());
  count_inputs(src, times_cache);
  AnimationOrigin origin;
  std::vector<std::string> warnings;  // said when it was read
  auto again = read_animation(src, static_cast<std::size_t>(ai), source, source.nodes,
                              times_cache, origin, warnings);
  return again && *again == animation;
}

Result<std::shared_ptr<SourceDocument>> open_document(const std::filesystem::path& path,
                                                      std::vector<std::string>& warnings,
                                                      DocumentIssues* issues) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error().with_code("FILE_UNREADABLE");
  auto container = parse_container((*bytes)->bytes(), is_glb_path(path));
  if (!container) return container.error();
  if (container->extra_bytes > 0)
    warnings.push_back("GLB: " + std::to_string(container->extra_bytes) +
                       (container->extra_bytes == 1 ? " byte" : " bytes") +
                       " after the length the header declares, ignored");
  auto doc = parse_json(container->json_text);
  if (!doc) return doc.error();
  const std::filesystem::path base_dir = path.parent_path();
  const bool renumbered = integral_floats_to_integers(*doc);
  if (Status s = check_document_shape(*doc); !s) return s.error();  // its own codes
  DocumentIssues found;
  std::vector<std::size_t> unusable;
  check_schema(*doc, found);  // the other checks assume the schema's types
  if (found.empty())
    check_views_and_accessors(*doc, check_buffers(*doc, *container, base_dir, found), found, unusable);
  if (issues) issues->insert(issues->end(), found.begin(), found.end());
  auto blocking = std::find_if(found.begin(), found.end(), [](const DocumentIssue& i) { return i.blocking; });
  if (blocking != found.end())
    return fail(blocking->path, ": ", blocking->message).with_code(blocking->code);
  for (const DocumentIssue& i : found) warnings.push_back(i.path + ": " + i.message);
  if (Status s = check_tinygltf_requirements(*doc); !s) return s.error();  // its own codes

  auto source = std::make_shared<SourceDocument>();
  source->path = path;
  source->binary = container->binary;
  const bool bin_in_place = bin_chunk_is_buffer0(*doc, *container);
  const std::vector<std::size_t> unknown = unknown_buffers(*doc, *container);
  auto model = load_model(*container, *doc, bin_in_place,
                          bin_in_place || renumbered || !unknown.empty() || !unusable.empty(), unknown,
                          unusable, base_dir, warnings);
  if (!model) return model.error().with_code("GLTF_INVALID");
  source->model = std::move(*model);
  source->json = std::move(*doc);
  source->buffers.reserve(source->model.buffers.size());
  for (const tinygltf::Buffer& b : source->model.buffers)
    source->buffers.emplace_back(b.data.data(), b.data.size());
  if (bin_in_place && !source->buffers.empty()) {
    // check_buffers() made sure that the declared length fits in the chunk.
    const auto declared = source->json["buffers"][0]["byteLength"].get<std::uint64_t>();
    source->buffers[0] = std::span<const unsigned char>(container->bin, declared);
    source->model.buffers[0].data.clear();  // the stand-in's 4 bytes: nothing to read there
    source->file = std::move(*bytes);
  }
  source->accessor_unusable.assign(source->model.accessors.size(), 0);
  for (std::size_t i : unusable) source->accessor_unusable[i] = 1;
  source->buffer_known.assign(source->buffers.size(), 1);
  source->buffer_lengths.resize(source->buffers.size());
  for (std::size_t i = 0; i < source->buffers.size(); ++i)
    source->buffer_lengths[i] = source->buffers[i].size();
  for (std::size_t i : unknown) {  // the stand-in's 4 bytes are not the buffer's
    source->buffers[i] = {};
    source->model.buffers[i].data.clear();
    source->buffer_known[i] = 0;
    source->buffer_lengths[i] = source->json["buffers"][i]["byteLength"].get<std::uint64_t>();
  }
  for (std::size_t i = 0; i < source->model.accessors.size(); ++i)
    if (Status s = check_accessor_bounds(*source, static_cast<int>(i)); !s)
      return s.error().with_code("GLTF_INVALID");
  return source;
}

Result<Asset> build_asset(std::shared_ptr<SourceDocument> source, std::vector<std::string> warnings) {
  Asset asset;
  asset.path = source->path;
  asset.warnings = std::move(warnings);
  if (Status s = read_nodes(source->model, asset.scene, asset.warnings); !s) return s.error();
  if (Status s = read_skins(*source, asset.scene); !s) return s.error();
  if (Status s = read_animations(source->json, *source, asset.scene, source->animations,
                                 asset.warnings); !s)
    return s.error();
  source->nodes = asset.scene.nodes;
  source->skins = asset.scene.skins;
  asset.source = std::move(source);
  return asset;
}

Result<Asset> read_gltf(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::vector<std::string> warnings;
  auto source = open_document(path, warnings);
  if (!source) return source.error().at(file);
  auto asset = build_asset(std::move(*source), std::move(warnings));
  if (!asset) return asset.error().at(file);
  return asset;
}

std::vector<AccessorInfo> describe_accessors(const Asset& asset) {
  std::vector<AccessorInfo> out;
  if (!asset.source) return out;
  static const char* kTypes[] = {"?", "SCALAR", "VEC2", "VEC3", "VEC4"};
  const auto& accessors = asset.source->model.accessors;
  for (std::size_t i = 0; i < accessors.size(); ++i) {
    const tinygltf::Accessor& a = accessors[i];
    AccessorInfo info;
    info.index = static_cast<int>(i);
    info.component_type = component_type_name(a.componentType);
    switch (a.type) {
      case TINYGLTF_TYPE_MAT2: info.type = "MAT2"; break;
      case TINYGLTF_TYPE_MAT3: info.type = "MAT3"; break;
      case TINYGLTF_TYPE_MAT4: info.type = "MAT4"; break;
      default: {
        int c = components_of_type(a.type);
        info.type = c >= 1 && c <= 4 ? kTypes[c] : "?";
      }
    }
    info.normalized = a.normalized;
    info.sparse = a.sparse.isSparse;
    info.count = a.count;
    out.push_back(std::move(info));
  }
  return out;
}

int passthrough_channel_count(const Asset& asset, int source_index) {
  if (!asset.source || source_index < 0 ||
      static_cast<std::size_t>(source_index) >= asset.source->animations.size())
    return 0;
  return static_cast<int>(asset.source->animations[static_cast<std::size_t>(source_index)].passthrough.size());
}

namespace {

// animations[source_index] of the document, or null when there is no such object.
const json* source_animation(const Asset& asset, int source_index) {
  if (!asset.source || source_index < 0) return nullptr;
  auto it = asset.source->json.find("animations");
  if (it == asset.source->json.end() || !it->is_array() ||
      static_cast<std::size_t>(source_index) >= it->size() ||
      static_cast<std::size_t>(source_index) >= asset.source->animations.size())
    return nullptr;
  const json& a = (*it)[static_cast<std::size_t>(source_index)];
  return a.is_object() ? &a : nullptr;
}

// The integer member `key` of `j`, or -1 when absent or not a non-negative integer.
int index_member(const json& j, const char* key) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned() ||
      it->get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    return -1;
  return static_cast<int>(it->get<std::uint64_t>());
}

// The key times of channels[channel] of source animation `anim`, or nullopt when its sampler or
// input is missing, cannot be decoded, or holds non-finite times.
std::optional<std::vector<double>> channel_times(const Asset& asset, const json& anim,
                                                 std::size_t channel, ChannelInfo* info = nullptr) {
  const json& ch = anim["channels"][channel];
  if (!ch.is_object()) return std::nullopt;
  const int sampler = index_member(ch, "sampler");
  auto samplers = anim.find("samplers");
  if (sampler < 0 || samplers == anim.end() || !samplers->is_array() ||
      static_cast<std::size_t>(sampler) >= samplers->size())
    return std::nullopt;
  const json& smp = (*samplers)[static_cast<std::size_t>(sampler)];
  if (!smp.is_object()) return std::nullopt;
  if (info) {
    info->interpolation = "LINEAR";
    if (auto i = smp.find("interpolation"); i != smp.end() && i->is_string())
      info->interpolation = i->get<std::string>();
    info->input = index_member(smp, "input");
    info->output = index_member(smp, "output");
  }
  auto t = read_accessor(*asset.source, index_member(smp, "input"), "time");
  if (!t || t->values.empty() || first_non_finite(t->values) != t->values.size()) return std::nullopt;
  return std::move(t->values);
}

// What channels[channel] of source animation `anim` says; of the data only its key times are
// decoded.
ChannelInfo channel_info(const Asset& asset, const json& anim, std::size_t channel) {
  ChannelInfo info;
  info.channel = static_cast<int>(channel);
  const json& ch = anim["channels"][channel];
  if (!ch.is_object()) return info;
  if (auto t = ch.find("target"); t != ch.end() && t->is_object()) {
    info.node = index_member(*t, "node");
    if (auto p = t->find("path"); p != t->end() && p->is_string()) info.path = p->get<std::string>();
    if (auto e = t->find("extensions"); e != t->end() && e->is_object())
      if (auto k = e->find("KHR_animation_pointer"); k != e->end() && k->is_object())
        if (auto p = k->find("pointer"); p != k->end() && p->is_string())
          info.pointer = p->get<std::string>();
  }
  const auto times = channel_times(asset, anim, channel, &info);
  if (times) {
    info.keys = times->size();
    auto [lo, hi] = std::minmax_element(times->begin(), times->end());
    info.start = *lo;
    info.end = *hi;
  }
  info.bytes = accessor_bytes(asset, info.input) + accessor_bytes(asset, info.output);
  return info;
}

// Calls `f` with the key times of each channel of `animation`'s source animation that skelpipe
// passes through (those that can be decoded).
template <typename F>
void for_each_passthrough_times(const Asset& asset, const Animation& animation, F f) {
  const json* anim = source_animation(asset, animation.source_index);
  if (!anim) return;
  for (int c : asset.source->animations[static_cast<std::size_t>(animation.source_index)].passthrough)
    if (auto times = channel_times(asset, *anim, static_cast<std::size_t>(c))) f(*times);
}

}  // namespace

ClipTimes clip_times(const Asset& asset, const Animation& animation) {
  ClipTimes out;
  for (const Sampler& s : animation.samplers) out.has_keys = out.has_keys || !s.times.empty();
  if (out.has_keys) {
    out.start = animation.start_time();
    out.end = animation.end_time();
  }
  for_each_passthrough_times(asset, animation, [&out](const std::vector<double>& times) {
    auto [lo, hi] = std::minmax_element(times.begin(), times.end());
    out.start = out.has_keys ? std::min(out.start, *lo) : *lo;
    out.end = out.has_keys ? std::max(out.end, *hi) : *hi;
    out.has_keys = true;
  });
  return out;
}

std::vector<double> clip_key_times(const Asset& asset, const Animation& animation) {
  std::vector<double> out = animation.key_times();
  const std::size_t modeled = out.size();
  for_each_passthrough_times(asset, animation, [&out](const std::vector<double>& times) {
    out.insert(out.end(), times.begin(), times.end());
  });
  if (out.size() == modeled) return out;
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<ChannelInfo> describe_channels(const Asset& asset, int source_index) {
  std::vector<ChannelInfo> out;
  const json* anim = source_animation(asset, source_index);
  if (!anim) return out;
  auto channels = anim->find("channels");
  if (channels == anim->end() || !channels->is_array()) return out;
  const AnimationOrigin& origin = asset.source->animations[static_cast<std::size_t>(source_index)];
  for (std::size_t c = 0; c < channels->size(); ++c) {
    out.push_back(channel_info(asset, *anim, c));
    out.back().modeled = std::find(origin.passthrough.begin(), origin.passthrough.end(),
                                   static_cast<int>(c)) == origin.passthrough.end();
  }
  return out;
}

std::size_t accessor_bytes(const Asset& asset, int index) {
  if (!asset.source || index < 0 ||
      static_cast<std::size_t>(index) >= asset.source->model.accessors.size())
    return 0;
  const tinygltf::Accessor& a = asset.source->model.accessors[static_cast<std::size_t>(index)];
  const std::size_t element = static_cast<std::size_t>(components_of_type(a.type)) *
                              static_cast<std::size_t>(component_size(a.componentType));
  std::size_t bytes = a.bufferView >= 0 ? a.count * element : 0;
  if (a.sparse.isSparse)
    bytes += static_cast<std::size_t>(a.sparse.count) *
             (element + static_cast<std::size_t>(component_size(a.sparse.indices.componentType)));
  return bytes;
}

int source_channel_index(const Asset& asset, int animation, int channel) {
  if (!asset.source || animation < 0 ||
      static_cast<std::size_t>(animation) >= asset.scene.animations.size())
    return channel;
  const int source = asset.scene.animations[static_cast<std::size_t>(animation)].source_index;
  if (source < 0 || static_cast<std::size_t>(source) >= asset.source->animations.size()) return channel;
  const auto& map = asset.source->animations[static_cast<std::size_t>(source)].channel_source;
  if (channel < 0 || static_cast<std::size_t>(channel) >= map.size()) return channel;
  return map[static_cast<std::size_t>(channel)];
}

}  // namespace skelpipe::io
