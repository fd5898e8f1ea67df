// The checks on the glTF JSON that run before tinygltf sees it (contract: io/json_prechecks.h).
#include "io/json_prechecks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>
#include <utility>

#include "io/accessor.h"
#include "io/uri.h"

namespace skelpipe::io {

using nlohmann::json;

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

namespace {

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

}  // namespace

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
      if (!c.binary || i != 0) continue;  // unknown data: structure only (unknown_buffers())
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

namespace {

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

}  // namespace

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

}  // namespace skelpipe::io
