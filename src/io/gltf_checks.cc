#include "skelpipe/io/gltf_checks.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/accessor.h"
#include "io/source_document.h"

// The checks follow the Khronos glTF-Validator (2.0.0-dev.3.10, tests/tools/node_modules/
// gltf-validator) wherever a code is shared, so that a file gets the same codes from both tools:
// the same references, the same formats, the same tolerances, the same order of tests inside a
// vertex. Where skelpipe reports differently (one finding per vertex or matrix, where the validator
// reports one per component), the comment says so.

namespace skelpipe::io {
namespace {

using nlohmann::json;

constexpr int kNoIndex = -1;  // tinygltf's value for an absent index

// ---------------------------------------------------------------------------------------------
// Message text

// Key times and most values are float32 in the file: the shortest text that reads back as the
// same float shows exactly what the file holds ("0.2083333", not "0.208333328"). Values that are
// not floats (decoded normalized integers, sums) get 7 significant digits.
std::string num(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[48];
  const auto f = static_cast<float>(v);
  if (static_cast<double>(f) == v) {
    auto r = std::to_chars(buf, buf + sizeof buf, f);
    return std::string(buf, r.ptr);
  }
  const int n = std::snprintf(buf, sizeof buf, "%.7g", v);
  return std::string(buf, static_cast<std::size_t>(std::max(n, 0)));
}

// "nodes[4]"; brackets(1) is "[1]".
std::string indexed(std::string_view array, std::size_t i) {
  std::string s(array);
  s += '[';
  s += std::to_string(i);
  s += ']';
  return s;
}
std::string brackets(std::size_t i) { return indexed("", i); }

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown type";
  }
}

// "accessors[5] (VEC4 SHORT normalized)"; "accessors[5] (of a type glTF does not define)".
std::string describe(const SourceDocument& doc, int index) {
  const tinygltf::Accessor& a = doc.model.accessors[static_cast<std::size_t>(index)];
  if (static_cast<std::size_t>(index) < doc.accessor_unusable.size() &&
      doc.accessor_unusable[static_cast<std::size_t>(index)])
    return indexed("accessors", static_cast<std::size_t>(index)) + " (of a type glTF does not define)";
  std::string s = indexed("accessors", static_cast<std::size_t>(index)) + " (" + type_name(a.type) +
                  " " + component_type_name(a.componentType);
  if (a.normalized) s += " normalized";
  return s + ")";
}

const char* path_name(int path) {
  static constexpr const char* kNames[] = {"translation", "rotation", "scale", "weights"};
  return kNames[path];
}

// translation, rotation, scale, weights: the order of the bits in SamplerUse::paths.
int path_index(const std::string& s) {
  if (s == "translation") return 0;
  if (s == "rotation") return 1;
  if (s == "scale") return 2;
  if (s == "weights") return 3;
  return -1;  // "pointer" (KHR_animation_pointer) or another extension's path
}
constexpr int kRotation = 1;
constexpr int kWeights = 3;

bool is_index(const json& v) { return v.is_number_integer() && v.get<std::int64_t>() >= 0; }

// A glTF path at the start of a reader message ("accessors[3]: ...", "buffers[0].byteLength: ...",
// "animations[0].samplers[1].input (accessors[2]): ..."), or empty when the message does not
// start with one ("GLB header: ...", "invalid JSON: ...").
std::string leading_gltf_path(const std::string& message) {
  static constexpr std::string_view kTopLevel[] = {
      "accessors", "animations", "asset",  "buffers", "bufferViews", "cameras", "extensions",
      "images",    "materials",  "meshes", "nodes",   "samplers",    "scene",   "scenes",
      "skins",     "textures"};
  const std::size_t end = message.find_first_of(": ");
  const std::string_view head = std::string_view(message).substr(0, end);
  std::size_t name_end = 0;
  while (name_end < head.size() && std::isalpha(static_cast<unsigned char>(head[name_end])))
    ++name_end;
  if (std::find(std::begin(kTopLevel), std::end(kTopLevel), head.substr(0, name_end)) ==
      std::end(kTopLevel))
    return {};
  for (char c : head.substr(name_end))
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '.' && c != '[' && c != ']')
      return {};
  return std::string(head);
}

// A reader message as a finding: its leading glTF path becomes the finding's path, and the message
// keeps the rest, so that `error: PATH: TEXT [CODE]` does not say the path twice.
Finding as_finding(std::string code, const std::string& message) {
  Finding f;
  f.code = std::move(code);
  f.path = leading_gltf_path(message);
  std::string_view rest = std::string_view(message).substr(f.path.size());
  if (!f.path.empty()) {
    if (rest.rfind(": ", 0) == 0)
      rest.remove_prefix(2);
    else if (rest.rfind(' ', 0) == 0)
      rest.remove_prefix(1);
  }
  f.message = rest.empty() ? message : std::string(rest);
  return f;
}

// The n of an attribute name "JOINTS_n" / "WEIGHTS_n", or -1.
int set_index(const std::string& name, std::string_view prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  int n = 0;
  for (std::size_t i = prefix.size(); i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9' || n > 1000) return -1;
    n = n * 10 + (name[i] - '0');
  }
  return n;
}

// ---------------------------------------------------------------------------------------------
// The check pass

// What the channels of one animation ask of one of its samplers.
struct SamplerUse {
  unsigned paths = 0;                                // bit per path index
  std::array<int, 4> channel{{-1, -1, -1, -1}};      // first channel per path
  std::array<int, 4> node{{-1, -1, -1, -1}};         // its target node
  int morph_targets = 0;                             // of the first weights channel's node
};

// The data checks one accessor gets, gathered from every sampler that refers to it, so that it is
// decoded once however many samplers share it (exporters often give every sampler of a clip the
// same key times). Paths are those of the first sampler that asks for the check.
struct AccessorJob {
  int accessor = -1;
  // As key times: finite, not negative, strictly increasing. Kept once checked, for the messages
  // of the later jobs whose keys they time.
  bool times = false;
  std::string times_at;
  std::vector<double> kept_times;
  // As output values: finite (FLOAT only).
  bool values = false;
  std::string values_at;
  int values_input = -1;       // the key times of that sampler, for messages
  int values_per_key = 0;      // elements per key (x3 CUBICSPLINE, x morph targets), 0: unknown
  // As rotation keys: unit length. [0] STEP/LINEAR keys, [1] CUBICSPLINE values (not tangents).
  std::array<bool, 2> rotations{};
  std::array<std::string, 2> rotations_at;
  std::array<int, 2> rotations_input{{-1, -1}};
};

// What one accessor's data is checked for beside what every accessor's gets (finite floats,
// declared min/max): its uses as mesh data (the Khronos validator's usage rules), gathered from
// every primitive before any data is decoded, so that each accessor is decoded once.
struct AccessorUse {
  std::string normal_at, tangent_at, color_at;  // unit NORMAL, unit signed TANGENT, COLOR_0 in [0, 1]
  std::string indices_at;                        // primitive indices: below the vertex count
  std::uint64_t vertices = 0;                    // the smallest vertex count of those primitives
  bool checked = false;                          // its data has been checked (or cannot be)
  bool failed = false;                           // it could not be decoded (reported once)
};

class CheckPass {
 public:
  CheckPass(const SourceDocument& doc, Findings& findings, const StructureCheckOptions& options)
      : doc_(doc), model_(doc.model), findings_(findings), options_(options) {}

  // Runs every check; true when one of them found an error.
  bool run() {
    accessor_use_.assign(model_.accessors.size(), AccessorUse{});
    gather_mesh_uses();  // before anything decodes an accessor
    check_schema();
    check_extensions();
    check_nodes();
    check_scenes();
    check_skins();
    check_skinned_node_scenes();
    check_meshes();
    check_animations();
    // Every other accessor with data: decoded once, for the checks every accessor gets.
    for (std::size_t i = 0; i < model_.accessors.size(); ++i)
      if (!accessor_use_[i].checked && decode(static_cast<int>(i), indexed("accessors", i), scratch_))
        check_values(static_cast<int>(i), scratch_, false);
    return errors_;
  }

 private:
  void report(std::string_view code, std::string path, std::string message) {
    const CheckInfo* info = find_check(code);
    if (info == nullptr || info->severity == Severity::error) errors_ = true;
    findings_.add(code, std::move(path), std::move(message));
  }
  // For checks that run per key or per vertex: `text()` gives the path and message, and is not
  // called once Findings drops this code for the cap (it is still counted). A mesh whose 300,000
  // vertices all fail then costs a count each, not a message each.
  template <typename Text>
  void report_each(std::string_view code, Text&& text) {
    if (findings_.suppressed(code) > 0) return report(code, {}, {});
    auto [path, message] = text();
    report(code, std::move(path), std::move(message));
  }

  template <typename T>
  static bool in_range(int index, const std::vector<T>& array) {
    return index >= 0 && static_cast<std::size_t>(index) < array.size();
  }

  // "node 4 "hip"", or "node 4" for a node without a name.
  std::string node_label(int index) const {
    std::string s = "node " + std::to_string(index);
    if (in_range(index, model_.nodes) && !model_.nodes[static_cast<std::size_t>(index)].name.empty())
      s += " \"" + model_.nodes[static_cast<std::size_t>(index)].name + "\"";
    return s;
  }
  std::string skin_label(int index) const {
    std::string s = "skin " + std::to_string(index);
    if (!model_.skins[static_cast<std::size_t>(index)].name.empty())
      s += " \"" + model_.skins[static_cast<std::size_t>(index)].name + "\"";
    return s;
  }

  void unresolved(std::string at, const char* what, std::int64_t index, std::size_t count,
                  const char* where = "the file") {
    report("UNRESOLVED_REFERENCE", std::move(at),
           std::string(what) + " " + std::to_string(index) + " does not exist (" +
               std::to_string(count) + " in " + where + ")");
  }
  // An optional index (-1: absent, as tinygltf stores it): UNRESOLVED_REFERENCE unless it is absent
  // or an element of `array`.
  template <typename T>
  bool resolve(int index, const std::vector<T>& array, const char* what, std::string at) {
    if (index == kNoIndex || in_range(index, array)) return true;
    unresolved(std::move(at), what, index, array.size());
    return false;
  }

  // The one decoder, into `out`, whose buffer is reused from one accessor to the next: decoding a
  // 20 MB clip then allocates (and first-touches) its memory once, not once per accessor. A failure
  // is an accessor the schema checks let through (a normalized FLOAT, say), reported as such
  // rather than left for the reader.
  // An accessor without stored data (all zeros, or in a buffer without data) is not decoded: false,
  // and nothing reported (the Khronos validator checks such files for structure only).
  bool decode(int index, const std::string& where, DecodedAccessor& out) {
    AccessorUse& use = accessor_use_[static_cast<std::size_t>(index)];
    if (use.failed || !has_stored_data(doc_, index)) return false;
    if (Status s = read_accessor(doc_, index, where, out); !s) {
      const std::string& code = s.error().code();
      report(code.empty() ? "GLTF_INVALID" : code, where, s.error().message());
      use.checked = use.failed = true;  // reported once
      return false;
    }
    return true;
  }

  int morph_targets(int node) const {
    const int mesh = model_.nodes[static_cast<std::size_t>(node)].mesh;
    if (!in_range(mesh, model_.meshes)) return 0;
    const auto& primitives = model_.meshes[static_cast<std::size_t>(mesh)].primitives;
    // glTF 2.0 3.7.2.2: all primitives of a mesh have the same number of morph targets.
    return primitives.empty() ? 0 : static_cast<int>(primitives[0].targets.size());
  }

  void check_schema();
  void check_distinct(const json& array, const std::string& at, const char* what);
  void check_extensions();
  void check_extension_objects(const std::vector<std::string>& used);
  void check_values(int index, const DecodedAccessor& data, bool finiteness_checked);
  void check_scenes();
  void check_nodes();
  void check_node_properties(std::size_t i);
  void check_skins();
  void check_skinned_node_scenes();
  void check_skin_roots(std::size_t s);
  void check_inverse_bind_matrices(std::size_t s);
  void gather_mesh_uses();
  void check_meshes();
  void check_vertex_weights(std::size_t m, std::size_t p, int sets, int max_joint, int skin);
  void check_animations();
  void check_channels(std::size_t a, const json& channels, std::size_t sampler_count,
                      std::vector<SamplerUse>& uses);
  void check_pointer_target(const std::string& at, const json& target);
  void check_sampler(std::size_t a, std::size_t s, const json& sampler, const SamplerUse& use);
  AccessorJob& job(int accessor);
  void run_job(AccessorJob& job);
  std::string key_time(int input, std::size_t key) const;

  const SourceDocument& doc_;
  const tinygltf::Model& model_;
  Findings& findings_;
  const StructureCheckOptions& options_;
  bool errors_ = false;

  // The node forest, as far as it is one: each node's first parent (-1 for a root), and whether
  // following parents from the node ends at a root (false on and below a loop).
  std::vector<int> parent_;
  std::vector<char> reaches_root_;
  // Scratch marks for check_skin_roots, stamped with the skin index + 1 so they never need clearing.
  std::vector<std::size_t> on_chain_, visited_;
  std::vector<int> chain_depth_;
  std::vector<int> skin_root_;  // per skin: the root of its joints' tree, -1 without a common root

  std::vector<AccessorUse> accessor_use_;  // per accessor
  DecodedAccessor scratch_;
  std::vector<DecodedAccessor> joints_scratch_, weights_scratch_;
  std::vector<char> ibm_checked_;
  // ANIMATION_DUPLICATE_TARGETS: per (node, path), the animation index + 1 and the channel that
  // first targeted it there.
  std::vector<std::pair<std::size_t, int>> first_target_;
  std::vector<int> job_of_accessor_;  // index into jobs_, -1 for none
  std::vector<AccessorJob> jobs_;     // in the order of the first sampler asking for each
};

// ---------------------------------------------------------------------------------------------
// The schema's rules on arrays, and extensions. Read from the JSON: tinygltf does not say whether
// an array was empty or absent.

// glTF 2.0 schema: every top-level array, and these arrays of its objects, have minItems 1.
constexpr const char* kTopLevelArrays[] = {
    "accessors", "animations", "buffers", "bufferViews", "cameras",  "extensionsUsed",
    "extensionsRequired", "images", "materials", "meshes", "nodes", "samplers",
    "scenes", "skins", "textures"};
struct NestedArray {
  const char* array;  // top-level array
  const char* key;    // array property of its objects
};
constexpr NestedArray kNestedArrays[] = {
    {"nodes", "children"},     {"nodes", "weights"},        {"scenes", "nodes"},
    {"skins", "joints"},       {"meshes", "primitives"},    {"meshes", "weights"},
    {"animations", "channels"}, {"animations", "samplers"}};

void CheckPass::check_schema() {
  const json& d = doc_.json;
  auto empty = [this](const json& obj, const char* key, const std::string& at) {
    auto it = obj.find(key);
    if (it != obj.end() && it->is_array() && it->empty())
      report("EMPTY_ENTITY", at,
             std::string("`") + key + "` is empty; the schema asks for one item at least");
  };
  for (const char* key : kTopLevelArrays) empty(d, key, key);
  auto each = [&d](const char* array, auto&& f) {
    auto it = d.find(array);
    if (it == d.end() || !it->is_array()) return;
    for (std::size_t i = 0; i < it->size(); ++i)
      if ((*it)[i].is_object()) f((*it)[i], indexed(array, i));
  };
  for (const NestedArray& n : kNestedArrays)
    each(n.array, [&](const json& obj, const std::string& at) { empty(obj, n.key, at + "." + n.key); });
  each("meshes", [&](const json& mesh, const std::string& at) {
    auto primitives = mesh.find("primitives");
    if (primitives == mesh.end() || !primitives->is_array()) return;
    for (std::size_t p = 0; p < primitives->size(); ++p)
      if ((*primitives)[p].is_object())
        empty((*primitives)[p], "targets", at + ".primitives" + brackets(p) + ".targets");
  });

  // Required properties that tinygltf lets go missing (the others, the reader's pre-checks refuse
  // under the same code; a channel's target is check_channels()' business).
  each("meshes", [&](const json& mesh, const std::string& at) {
    if (!mesh.contains("primitives"))
      report("UNDEFINED_PROPERTY", at, "property 'primitives' must be defined");
  });

  // uniqueItems: node indices of children, scene roots and joints; extension names.
  each("nodes", [&](const json& node, const std::string& at) {
    if (auto c = node.find("children"); c != node.end()) check_distinct(*c, at + ".children", "node");
  });
  each("scenes", [&](const json& scene, const std::string& at) {
    if (auto r = scene.find("nodes"); r != scene.end()) check_distinct(*r, at + ".nodes", "node");
  });
  each("skins", [&](const json& skin, const std::string& at) {
    if (auto j = skin.find("joints"); j != skin.end()) check_distinct(*j, at + ".joints", "node");
  });
  for (const char* key : {"extensionsUsed", "extensionsRequired"})
    if (auto it = d.find(key); it != d.end()) check_distinct(*it, key, "extension");
}

// DUPLICATE_ELEMENTS at each repeat, as the validator reports it ("skins[0].joints[2]").
void CheckPass::check_distinct(const json& array, const std::string& at, const char* what) {
  if (!array.is_array() || array.size() < 2) return;
  std::map<json, std::size_t> first;  // value -> its first index
  for (std::size_t k = 0; k < array.size(); ++k) {
    auto [it, inserted] = first.emplace(array[k], k);
    if (!inserted)
      report("DUPLICATE_ELEMENTS", at + brackets(k),
             std::string(what) + " " + array[k].dump() + " is listed twice (as [" +
                 std::to_string(it->second) + "] too)");
  }
}

// Where each extension that skelpipe knows puts its objects (by the glTF path of the object, its
// indices left out). An extension of this list found elsewhere is UNEXPECTED_EXTENSION_OBJECT;
// one not in the list is not checked. The list holds only extensions the Khronos validator
// supports (it skips the others too), except KHR_texture_transform, whose objects go in every
// kind of texture reference.
struct ExtensionPlaces {
  std::string_view name;
  std::vector<std::string_view> places;
  bool must_be_required = false;  // NON_REQUIRED_EXTENSION when only in extensionsUsed
};
const std::vector<ExtensionPlaces>& known_extensions() {
  static const std::vector<ExtensionPlaces> kKnown = {
      {"KHR_animation_pointer", {"animations[].channels[].target"}},
      // Only declares that accessors may use more component types; it has no objects.
      {"KHR_mesh_quantization", {}, true},
      {"KHR_lights_punctual", {"", "nodes[]"}},
      {"KHR_materials_variants", {"", "meshes[].primitives[]"}},
      {"EXT_texture_webp", {"textures[]"}},
      {"KHR_materials_unlit", {"materials[]"}},
      {"KHR_materials_emissive_strength", {"materials[]"}},
      {"KHR_materials_clearcoat", {"materials[]"}},
      {"KHR_materials_ior", {"materials[]"}},
      {"KHR_materials_sheen", {"materials[]"}},
      {"KHR_materials_specular", {"materials[]"}},
      {"KHR_materials_transmission", {"materials[]"}},
      {"KHR_materials_volume", {"materials[]"}},
      {"KHR_materials_iridescence", {"materials[]"}},
      {"KHR_materials_anisotropy", {"materials[]"}},
      {"KHR_materials_dispersion", {"materials[]"}},
  };
  return kKnown;
}
const ExtensionPlaces* find_extension(std::string_view name) {
  for (const ExtensionPlaces& e : known_extensions())
    if (e.name == name) return &e;
  return nullptr;
}

std::vector<std::string> extension_names(const json& doc, const char* key) {
  std::vector<std::string> names;
  if (auto it = doc.find(key); it != doc.end() && it->is_array())
    for (const json& name : *it)
      if (name.is_string()) names.push_back(name.get<std::string>());
  return names;
}

bool contains_name(const std::vector<std::string>& names, std::string_view name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

void CheckPass::check_extensions() {
  const std::vector<std::string> used = extension_names(doc_.json, "extensionsUsed");
  const std::vector<std::string> required = extension_names(doc_.json, "extensionsRequired");
  for (std::size_t n = 0; n < required.size(); ++n)
    if (!contains_name(used, required[n]))
      report("UNUSED_EXTENSION_REQUIRED", indexed("extensionsRequired", n),
             "unused extension '" + required[n] + "' cannot be required: it is not in extensionsUsed");
  for (std::size_t n = 0; n < used.size(); ++n) {
    const ExtensionPlaces* known = find_extension(used[n]);
    if (known && known->must_be_required && !contains_name(required, used[n]))
      report("NON_REQUIRED_EXTENSION", indexed("extensionsUsed", n),
             "extension '" + used[n] + "' cannot be optional: it must be in extensionsRequired too");
  }
  check_extension_objects(used);
}

// Every `extensions` object of the document's objects (not inside `extras`, nor inside another
// extension's object, which the validator reads only for the extensions it supports). An explicit
// stack, not recursion: the document's depth is the file's to choose.
void CheckPass::check_extension_objects(const std::vector<std::string>& used) {
  struct Item {
    const json* value;
    std::string path;   // "animations[0].channels[1].target"
    std::string place;  // "animations[].channels[].target"
  };
  std::vector<Item> stack;
  stack.push_back({&doc_.json, "", ""});
  auto join = [](const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  };
  while (!stack.empty()) {
    Item item = std::move(stack.back());
    stack.pop_back();
    if (!item.value->is_object()) continue;
    for (const auto& [key, value] : item.value->items()) {
      if (key == "extras") continue;
      if (key == "extensions") {
        if (!value.is_object()) continue;
        for (const auto& [name, object] : value.items()) {
          const std::string at = join(item.path, "extensions." + name);
          if (!contains_name(used, name)) {
            report("UNDECLARED_EXTENSION", at, "extension '" + name + "' is not declared in extensionsUsed");
            continue;
          }
          const ExtensionPlaces* known = find_extension(name);
          if (!known || std::find(known->places.begin(), known->places.end(), item.place) !=
                            known->places.end())
            continue;
          std::string where = " has no extension objects";
          for (std::size_t k = 0; k < known->places.size(); ++k)
            where = (k == 0 ? " belongs in " : where + ", or ") +
                    (known->places[k].empty() ? std::string("the top level") : std::string(known->places[k]));
          report("UNEXPECTED_EXTENSION_OBJECT", at,
                 "unexpected location for this extension: " + name + where);
        }
        continue;
      }
      if (value.is_object()) {
        stack.push_back({&value, join(item.path, key), join(item.place, key)});
      } else if (value.is_array()) {
        for (std::size_t i = 0; i < value.size(); ++i)
          if (value[i].is_object())
            stack.push_back({&value[i], join(item.path, key) + brackets(i), join(item.place, key) + "[]"});
      }
    }
  }
}

// The data checks of the Khronos validator that follow from the accessor itself and from its uses
// as mesh data, on values decoded once by whichever check decoded them (`finiteness_checked`: that
// check reported non-finite values in its own words already). Marks the accessor checked.
void CheckPass::check_values(int index, const DecodedAccessor& data, bool finiteness_checked) {
  AccessorUse& use = accessor_use_[static_cast<std::size_t>(index)];
  if (std::exchange(use.checked, true)) return;
  const tinygltf::Accessor& a = model_.accessors[static_cast<std::size_t>(index)];
  const std::string at = indexed("accessors", static_cast<std::size_t>(index));
  const std::vector<double>& v = data.values;
  const auto n = static_cast<std::size_t>(data.components);
  const bool is_float = data.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT;
  if (n == 0 || v.size() != data.count * n) return;
  if (is_float && !finiteness_checked) {
    for (std::size_t i = first_non_finite(v); i < v.size(); ++i) {
      if (std::isfinite(v[i])) continue;
      report_each("ACCESSOR_INVALID_FLOAT", [&] {
        return std::pair(at, "element " + std::to_string(i / n) + ", component " +
                                 std::to_string(i % n) + " is " + num(v[i]));
      });
      i = (i / n + 1) * n - 1;  // one finding per element
    }
  }
  // accessor.min / max (glTF 2.0 3.6.2.5) must be the data's own, compared as the validator does:
  // as float32 for FLOAT, exactly for integers. Values are compared as decoded (normalized integers
  // as normalized, the declared bounds mapped the same way).
  auto bound = [&](double declared) {
    if (is_float) return static_cast<double>(static_cast<float>(declared));
    if (!data.normalized) return declared;
    const int size = component_size(data.component_type);
    const bool is_signed = data.component_type == TINYGLTF_COMPONENT_TYPE_BYTE ||
                           data.component_type == TINYGLTF_COMPONENT_TYPE_SHORT;
    const double max = is_signed ? std::ldexp(1.0, 8 * size - 1) - 1 : std::ldexp(1.0, 8 * size) - 1;
    return is_signed ? std::max(declared / max, -1.0) : declared / max;
  };
  for (const bool is_min : {true, false}) {
    const std::vector<double>& declared = is_min ? a.minValues : a.maxValues;
    if (declared.size() != n || data.count == 0) continue;
    for (std::size_t c = 0; c < n; ++c) {
      const double limit = bound(declared[c]);
      double actual = v[c];
      std::size_t outside = 0;
      for (std::size_t i = c; i < v.size(); i += n) {
        const double x = v[i];
        if (is_min ? x < actual : x > actual) actual = x;
        if (is_min ? x < limit : x > limit) ++outside;
      }
      if (actual == limit || std::isnan(actual)) continue;
      const std::string where = at + (is_min ? ".min" : ".max") + brackets(c);
      report(is_min ? "ACCESSOR_MIN_MISMATCH" : "ACCESSOR_MAX_MISMATCH", where,
             std::string("declared ") + (is_min ? "minimum " : "maximum ") + num(limit) +
                 " of component " + std::to_string(c) + " is not the data's (" + num(actual) + ")");
      if (outside > 0)
        report(is_min ? "ACCESSOR_ELEMENT_OUT_OF_MIN_BOUND" : "ACCESSOR_ELEMENT_OUT_OF_MAX_BOUND", where,
               std::to_string(outside) + (outside == 1 ? " element is " : " elements are ") +
                   (is_min ? "below" : "above") + " the declared " + (is_min ? "minimum " : "maximum ") +
                   num(limit));
    }
  }
  // glTF 2.0 3.7.2.1: NORMAL and TANGENT xyz unit length, TANGENT w exactly 1 or -1, COLOR_0 in
  // [0, 1]; the validator's tolerance for unit length.
  constexpr double kUnitLengthVec3 = 0.00674;
  auto unit_vectors = [&](const std::string& where, bool signed_w) {
    if (n != (signed_w ? 4u : 3u)) return;
    for (std::size_t e = 0; e < data.count; ++e) {
      const double* x = v.data() + e * n;
      if (signed_w && x[3] != 1.0 && x[3] != -1.0)
        report_each("ACCESSOR_INVALID_SIGN", [&] {
          return std::pair(where, "element " + std::to_string(e) + ": w is " + num(x[3]) +
                                      ", expected 1 or -1");
        });
      const double length = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
      if (std::abs(length - 1.0) > kUnitLengthVec3)
        report_each("ACCESSOR_VECTOR3_NON_UNIT", [&] {
          return std::pair(where, "element " + std::to_string(e) + ": (" + num(x[0]) + ", " +
                                      num(x[1]) + ", " + num(x[2]) + ") has length " + num(length) +
                                      ", expected 1 +/- " + num(kUnitLengthVec3));
        });
    }
  };
  if (!use.normal_at.empty()) unit_vectors(use.normal_at, false);
  if (!use.tangent_at.empty()) unit_vectors(use.tangent_at, true);
  if (!use.color_at.empty())
    for (std::size_t i = 0; i < v.size(); ++i)
      if (v[i] < 0.0 || v[i] > 1.0)
        report_each("ACCESSOR_NON_CLAMPED", [&] {
          return std::pair(use.color_at, "element " + std::to_string(i / n) + ", component " +
                                             std::to_string(i % n) + " is " + num(v[i]) +
                                             ", outside [0, 1]");
        });
  if (!use.indices_at.empty() && n == 1) {
    // The largest value of the index type is primitive restart, which glTF does not allow.
    const double restart = std::ldexp(1.0, 8 * component_size(data.component_type)) - 1;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] >= static_cast<double>(use.vertices))
        report_each("ACCESSOR_INDEX_OOB", [&] {
          return std::pair(use.indices_at, "index " + std::to_string(i) + " is vertex " +
                                               std::to_string(static_cast<std::uint64_t>(v[i])) +
                                               ", but the primitive has " +
                                               std::to_string(use.vertices) + " vertices");
        });
      if (v[i] == restart)
        report_each("ACCESSOR_INDEX_PRIMITIVE_RESTART", [&] {
          return std::pair(use.indices_at, "index " + std::to_string(i) + " is " +
                                               std::to_string(static_cast<std::uint64_t>(v[i])) +
                                               ", the primitive restart value");
        });
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Nodes and scenes

// The validator's test of a node matrix (its isTrsDecomposable, in float32 as its Float32Arrays
// hold the numbers): the last row is exactly (0, 0, 0, 1), the determinant is not 0, and T * R * S
// rebuilt from the matrix's columns (scale = column lengths, rotation from the trace) has the same
// largest column sum of absolute values as the matrix, within 5e-5. That last comparison is weak:
// a sheared matrix passes it. skelpipe's own decompose_trs() is stricter, but the code means what
// the validator decides, so a file both tools read gets the same verdict.
bool validator_decomposable(const std::vector<double>& values) {
  std::array<float, 16> m{};
  for (std::size_t i = 0; i < 16; ++i) m[i] = static_cast<float>(values[i]);
  if (m[3] != 0 || m[7] != 0 || m[11] != 0 || m[15] != 1) return false;
  // The determinant by 2x2 minors of the first two columns, in the validator's order.
  const double a0 = m[0], a1 = m[1], a2 = m[2], a3 = m[3], b0 = m[4], b1 = m[5], b2 = m[6], b3 = m[7];
  const double d01 = a0 * b1 - a1 * b0, d02 = a0 * b2 - a2 * b0, d03 = a0 * b3 - a3 * b0;
  const double d12 = a1 * b2 - a2 * b1, d13 = a1 * b3 - a3 * b1, d23 = a2 * b3 - a3 * b2;
  const double c0 = m[8], c1 = m[9], c2 = m[10], c3 = m[11];
  const double det = -(c1 * d23 - c2 * d13 + c3 * d12) * m[12] + (c0 * d23 - c2 * d03 + c3 * d02) * m[13] -
                     (c0 * d13 - c1 * d03 + c3 * d01) * m[14] + (c0 * d12 - c1 * d02 + c2 * d01) * m[15];
  if (det == 0) return false;
  auto length = [&](std::size_t c) {
    const double x = m[4 * c], y = m[4 * c + 1], z = m[4 * c + 2];
    return std::sqrt(x * x + y * y + z * z);
  };
  double sx = length(0), sy = length(1), sz = length(2);
  if (det < 0) sx = -sx;
  std::array<float, 9> f{};  // the rotation part, columns divided by the scales
  const double inv[3] = {1 / sx, 1 / sy, 1 / sz};
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t k = 0; k < 3; ++k)
      f[3 * c + k] = static_cast<float>(static_cast<float>(m[4 * c + k] * inv[c]));
  std::array<float, 4> q{};  // x, y, z, w, from the rotation matrix's trace (Shepperd)
  const double trace = 0.0 + f[0] + f[4] + f[8];
  if (trace > 0) {
    double root = std::sqrt(trace + 1);
    q[3] = static_cast<float>(root * 0.5);
    root = 0.5 / root;
    q[0] = static_cast<float>((f[5] - static_cast<double>(f[7])) * root);
    q[1] = static_cast<float>((f[6] - static_cast<double>(f[2])) * root);
    q[2] = static_cast<float>((f[1] - static_cast<double>(f[3])) * root);
  } else {
    const std::size_t i = f[0] < f[4] ? (f[4] < f[8] ? 2 : 1) : (f[0] < f[8] ? 2 : 0);
    const std::size_t j = (i + 1) % 3, k = (i + 2) % 3;
    double root = std::sqrt(f[3 * i + i] - static_cast<double>(f[3 * j + j]) - f[3 * k + k] + 1);
    q[i] = static_cast<float>(root * 0.5);
    root = 0.5 / root;
    q[3] = static_cast<float>((f[3 * j + k] - static_cast<double>(f[3 * k + j])) * root);
    q[j] = static_cast<float>((f[3 * i + j] + static_cast<double>(f[3 * j + i])) * root);
    q[k] = static_cast<float>((f[3 * i + k] + static_cast<double>(f[3 * k + i])) * root);
  }
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double x2 = x + x, y2 = y + y, z2 = z + z;
  const double xx = x * x2, xy = x * y2, xz = x * z2, yy = y * y2, yz = y * z2, zz = z * z2;
  const double wx = w * x2, wy = w * y2, wz = w * z2;
  std::array<float, 16> r = {static_cast<float>(1 - (yy + zz)), static_cast<float>(xy + wz),
                             static_cast<float>(xz - wy),       0,
                             static_cast<float>(xy - wz),       static_cast<float>(1 - (xx + zz)),
                             static_cast<float>(yz + wx),       0,
                             static_cast<float>(xz + wy),       static_cast<float>(yz - wx),
                             static_cast<float>(1 - (xx + yy)), 0,
                             m[12], m[13], m[14], 1};
  const double scale[3] = {sx, sy, sz};
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t k = 0; k < 4; ++k) r[4 * c + k] = static_cast<float>(r[4 * c + k] * scale[c]);
  auto largest_column_sum = [](const std::array<float, 16>& a) {
    double best = 0;
    for (std::size_t c = 0; c < 4; ++c)
      best = std::max(best, 0.0 + std::abs(a[4 * c]) + std::abs(a[4 * c + 1]) + std::abs(a[4 * c + 2]) +
                                std::abs(a[4 * c + 3]));
    return best;
  };
  return std::abs(largest_column_sum(r) - largest_column_sum(m)) < 0.00005;
}

// After check_nodes(): a scene's nodes must be roots (glTF 2.0 3.5.2).
void CheckPass::check_scenes() {
  resolve(model_.defaultScene, model_.scenes, "scene", "scene");
  for (std::size_t s = 0; s < model_.scenes.size(); ++s) {
    const auto& roots = model_.scenes[s].nodes;
    for (std::size_t k = 0; k < roots.size(); ++k) {
      const std::string at = indexed("scenes", s) + ".nodes" + brackets(k);
      if (!in_range(roots[k], model_.nodes))
        unresolved(at, "node", roots[k], model_.nodes.size());
      else if (const int parent = parent_[static_cast<std::size_t>(roots[k])]; parent >= 0)
        report("SCENE_NON_ROOT_NODE", at,
               node_label(roots[k]) + " is not a root node: it is a child of " + node_label(parent));
    }
  }
}

// What the validator checks on one node by itself: its references, which properties need which,
// its matrix and rotation, its weights against its mesh, its skin against its mesh.
void CheckPass::check_node_properties(std::size_t i) {
  const tinygltf::Node& node = model_.nodes[i];
  const json& source = doc_.json["nodes"][i];
  const std::string at = indexed("nodes", i);
  const bool has_mesh = resolve(node.mesh, model_.meshes, "mesh", at + ".mesh") && node.mesh != kNoIndex;
  const bool has_skin = resolve(node.skin, model_.skins, "skin", at + ".skin") && node.skin != kNoIndex;
  resolve(node.camera, model_.cameras, "camera", at + ".camera");
  // glTF 2.0 schema, node.json "dependencies": skin and weights apply to a mesh.
  if (node.mesh == kNoIndex) {
    if (node.skin != kNoIndex)
      report("UNSATISFIED_DEPENDENCY", at + ".skin", "'mesh' must be defined: a skin deforms a mesh");
    if (source.contains("weights"))
      report("UNSATISFIED_DEPENDENCY", at + ".weights",
             "'mesh' must be defined: weights are a mesh's morph target weights");
  }
  if (node.matrix.size() == 16) {
    // glTF 2.0 3.5.3: matrix or TRS, not both; and a matrix must be decomposable to TRS.
    if (source.contains("translation") || source.contains("rotation") || source.contains("scale"))
      report("NODE_MATRIX_TRS", at + ".matrix",
             "a node can have either a matrix or any combination of translation/rotation/scale, "
             "not both");
    if (node_matrix(node) != Mat4(1.0) && !validator_decomposable(node.matrix))
      report("NODE_MATRIX_NON_TRS", at + ".matrix", "the matrix must be decomposable to TRS");
  }
  if (node.rotation.size() == 4) {
    const auto& q = node.rotation;
    bool components_in_range = true;
    for (std::size_t c = 0; c < 4; ++c)
      if (!(std::abs(q[c]) <= 1)) {
        report("VALUE_NOT_IN_RANGE", at + ".rotation" + brackets(c),
               "value " + num(q[c]) + " is out of range [-1, 1]");
        components_in_range = false;
      }
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (components_in_range && std::abs(norm - 1.0) > options_.unit_length_tolerance)
      report("ROTATION_NON_UNIT", at + ".rotation",
             "quaternion (" + num(q[0]) + ", " + num(q[1]) + ", " + num(q[2]) + ", " + num(q[3]) +
                 ") has norm " + num(norm) + ", expected 1 +/- " + num(options_.unit_length_tolerance));
  }
  if (!has_mesh) return;
  const auto& primitives = model_.meshes[static_cast<std::size_t>(node.mesh)].primitives;
  if (primitives.empty()) return;  // EMPTY_ENTITY, or the schema's UNDEFINED_PROPERTY
  if (auto w = source.find("weights"); w != source.end() && w->is_array() && !w->empty() &&
                                       w->size() != primitives[0].targets.size())
    report("NODE_WEIGHTS_INVALID", at + ".weights",
           "the length of weights array (" + std::to_string(w->size()) +
               ") does not match the number of morph targets (" +
               std::to_string(primitives[0].targets.size()) + ") of mesh " +
               std::to_string(node.mesh));
  // A primitive is skinned when it has JOINTS_n, each with its WEIGHTS_n (the validator counts a
  // primitive whose sets do not pair, MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH, as not skinned).
  const bool skinned = std::any_of(primitives.begin(), primitives.end(), [](const auto& p) {
    int joints = 0, weights = 0;
    for (const auto& [name, accessor] : p.attributes) {
      joints += set_index(name, "JOINTS_") >= 0;
      weights += set_index(name, "WEIGHTS_") >= 0;
    }
    return joints > 0 && joints == weights;
  });
  if (has_skin && !skinned)
    report("NODE_SKIN_WITH_NON_SKINNED_MESH", at,
           node_label(static_cast<int>(i)) + " has " + skin_label(node.skin) + ", but no primitive of mesh " +
               std::to_string(node.mesh) + " has JOINTS_n data");
}

void CheckPass::check_nodes() {
  const std::size_t n = model_.nodes.size();
  parent_.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const tinygltf::Node& node = model_.nodes[i];
    const std::string at = indexed("nodes", i);
    check_node_properties(i);
    for (std::size_t k = 0; k < node.children.size(); ++k) {
      const int child = node.children[k];
      const std::string ck = at + ".children" + brackets(k);
      if (!in_range(child, model_.nodes)) {
        unresolved(ck, "node", child, n);
        continue;
      }
      int& parent = parent_[static_cast<std::size_t>(child)];
      if (parent >= 0) {
        report("NODE_PARENT_OVERRIDE", ck,
               node_label(child) + " is already a child of " + node_label(parent) +
                   "; a node has at most one parent");
        // The later parent overrides the earlier one, as in the Khronos validator, whose loop
        // test then follows it (nodes 3 -> 4 -> 5 -> 4: 4 and 5 form a loop).
        parent = static_cast<int>(i);
        continue;
      }
      parent = static_cast<int>(i);
    }
  }

  // With at most one parent per node, following parents from any node either ends at a root or
  // enters a loop. One walk per node, each node walked once: a node already known ends the walk.
  enum : char { kUnknown, kOnWalk, kRoot, kLoop };
  std::vector<char> state(n, kUnknown);
  std::vector<int> walk;
  std::vector<std::pair<int, std::string>> loops;  // reported in node order
  for (std::size_t start = 0; start < n; ++start) {
    if (state[start] != kUnknown) continue;
    walk.clear();
    int u = static_cast<int>(start);
    while (u >= 0 && state[static_cast<std::size_t>(u)] == kUnknown) {
      state[static_cast<std::size_t>(u)] = kOnWalk;
      walk.push_back(u);
      u = parent_[static_cast<std::size_t>(u)];
    }
    const bool ends_at_root = u < 0 || state[static_cast<std::size_t>(u)] == kRoot;
    if (!ends_at_root && state[static_cast<std::size_t>(u)] == kOnWalk) {
      // u is on this walk: the walk from u on is the loop (child -> parent order).
      const auto first = std::find(walk.begin(), walk.end(), u);
      std::string cycle;
      const auto length = walk.end() - first;
      for (auto it = first; it != walk.end() && it - first < 8; ++it)
        cycle += std::to_string(*it) + " -> ";
      cycle += length > 8 ? "..." : std::to_string(u);
      for (auto it = first; it != walk.end(); ++it)
        loops.emplace_back(*it, node_label(*it) + " is its own ancestor (parents: " + cycle + ")");
    }
    for (int w : walk) state[static_cast<std::size_t>(w)] = ends_at_root ? kRoot : kLoop;
  }
  std::sort(loops.begin(), loops.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [node, message] : loops)
    report("NODE_LOOP", indexed("nodes", static_cast<std::size_t>(node)), std::move(message));
  reaches_root_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) reaches_root_[i] = state[i] == kRoot;
}

void CheckPass::check_skins() {
  on_chain_.assign(model_.nodes.size(), 0);
  visited_.assign(model_.nodes.size(), 0);
  chain_depth_.assign(model_.nodes.size(), 0);
  skin_root_.assign(model_.skins.size(), -1);
  for (std::size_t s = 0; s < model_.skins.size(); ++s) {
    check_skin_roots(s);
    check_inverse_bind_matrices(s);
  }
}

// glTF 2.0 3.7.3: a skin's joints have a common root, and `skeleton`, when given, is one.
// The common roots of a set of nodes of one tree are the ancestors-or-self of their lowest common
// ancestor. Found with one chain (joint 0 up to its root) and one walk up from every other joint
// that stops at the first node already seen, so each node is visited once per skin.
void CheckPass::check_skin_roots(std::size_t s) {
  const tinygltf::Skin& skin = model_.skins[s];
  const std::string at = indexed("skins", s);
  bool usable = true;
  std::size_t resolved = 0;
  for (std::size_t j = 0; j < skin.joints.size(); ++j) {
    const int joint = skin.joints[j];
    if (!in_range(joint, model_.nodes)) {
      unresolved(at + ".joints" + brackets(j), "node", joint, model_.nodes.size());
      usable = false;
    } else {
      ++resolved;
      if (!reaches_root_[static_cast<std::size_t>(joint)])
        usable = false;  // inside or below a node loop, reported as NODE_LOOP
    }
  }
  const bool skeleton_resolves = resolve(skin.skeleton, model_.nodes, "node", at + ".skeleton");
  const bool has_skeleton = skin.skeleton != kNoIndex && skeleton_resolves;
  if (skin.joints.empty() || resolved == 0) {
    // Empty joints are EMPTY_ENTITY; joints none of which exists have no common root either (the
    // validator's reading: the common roots are those of the joints it can resolve).
    if (!skin.joints.empty())
      report("SKIN_NO_COMMON_ROOT", at + ".joints",
             "joints do not have a common root: none of the joints of " +
                 skin_label(static_cast<int>(s)) + " exists");
    if (has_skeleton)
      report("SKIN_SKELETON_INVALID", at + ".skeleton",
             node_label(skin.skeleton) + " is not a common root: the skin has no joints");
    return;
  }
  if (!usable) return;

  const std::size_t stamp = s + 1;
  std::vector<int> chain;  // joint 0 up to its root
  for (int u = skin.joints[0]; u >= 0; u = parent_[static_cast<std::size_t>(u)]) chain.push_back(u);
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const auto u = static_cast<std::size_t>(chain[k]);
    on_chain_[u] = visited_[u] = stamp;
    chain_depth_[u] = static_cast<int>(chain.size() - 1 - k);  // 0 at the root
  }
  int lca_depth = chain_depth_[static_cast<std::size_t>(skin.joints[0])];
  std::size_t lca_joint = 0;  // a joint whose chain meets joint 0's at lca_depth
  for (std::size_t j = 1; j < skin.joints.size(); ++j) {
    int u = skin.joints[j];
    while (u >= 0 && visited_[static_cast<std::size_t>(u)] != stamp) {
      visited_[static_cast<std::size_t>(u)] = stamp;
      u = parent_[static_cast<std::size_t>(u)];
    }
    if (u < 0) {
      // A root other than joint 0's: a node seen before lies below joint 0's chain, by induction.
      int root = skin.joints[j];
      while (parent_[static_cast<std::size_t>(root)] >= 0) root = parent_[static_cast<std::size_t>(root)];
      report("SKIN_NO_COMMON_ROOT", at + ".joints",
             "joints[0] (" + node_label(skin.joints[0]) + ") is under root " +
                 node_label(chain.back()) + ", joints[" + std::to_string(j) + "] (" +
                 node_label(skin.joints[j]) + ") under root " + node_label(root));
      if (has_skeleton)
        report("SKIN_SKELETON_INVALID", at + ".skeleton",
               node_label(skin.skeleton) + " is not a common root: the joints have none");
      return;
    }
    if (on_chain_[static_cast<std::size_t>(u)] == stamp &&
        chain_depth_[static_cast<std::size_t>(u)] < lca_depth) {
      lca_depth = chain_depth_[static_cast<std::size_t>(u)];
      lca_joint = j;
    }
  }
  skin_root_[s] = chain.back();
  if (!has_skeleton) return;
  const auto skeleton = static_cast<std::size_t>(skin.skeleton);
  if (on_chain_[skeleton] == stamp && chain_depth_[skeleton] <= lca_depth) return;
  const std::size_t witness = on_chain_[skeleton] == stamp ? lca_joint : 0;
  report("SKIN_SKELETON_INVALID", at + ".skeleton",
         node_label(skin.skeleton) + " is not an ancestor of joints[" + std::to_string(witness) +
             "] (" + node_label(skin.joints[witness]) + ")");
}

void CheckPass::check_inverse_bind_matrices(std::size_t s) {
  const tinygltf::Skin& skin = model_.skins[s];
  const std::string at = indexed("skins", s) + ".inverseBindMatrices";
  const int index = skin.inverseBindMatrices;
  if (index == kNoIndex || !resolve(index, model_.accessors, "accessor", at)) return;
  const tinygltf::Accessor& a = model_.accessors[static_cast<std::size_t>(index)];
  // glTF 2.0 3.7.3.1: matrices are tightly packed. The reader reads a strided view all the same.
  if (in_range(a.bufferView, model_.bufferViews) &&
      model_.bufferViews[static_cast<std::size_t>(a.bufferView)].byteStride != 0)
    report("SKIN_IBM_ACCESSOR_WITH_BYTESTRIDE", at,
           indexed("accessors", static_cast<std::size_t>(index)) + " lies in " +
               indexed("bufferViews", static_cast<std::size_t>(a.bufferView)) +
               ", which has byteStride " +
               std::to_string(model_.bufferViews[static_cast<std::size_t>(a.bufferView)].byteStride) +
               "; inverse bind matrices must be tightly packed");
  if (a.type != TINYGLTF_TYPE_MAT4 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT ||
      a.normalized) {
    report("SKIN_IBM_INVALID_FORMAT", at,
           describe(doc_, index) + ": inverse bind matrices must be MAT4 FLOAT");
    return;
  }
  if (a.count < skin.joints.size())
    report("INVALID_IBM_ACCESSOR_COUNT", at,
           describe(doc_, index) + " has " + std::to_string(a.count) +
               (a.count == 1 ? " matrix" : " matrices") + " for " +
               std::to_string(skin.joints.size()) + " joints");
  // Skins that share the accessor share its findings: check its data once.
  if (ibm_checked_.empty()) ibm_checked_.assign(model_.accessors.size(), 0);
  if (std::exchange(ibm_checked_[static_cast<std::size_t>(index)], 1)) return;
  if (!decode(index, at, scratch_)) return;
  check_values(index, scratch_, true);  // non-finite elements are ACCESSOR_INVALID_IBM below
  const DecodedAccessor& ibm = scratch_;
  // Column-major: the last row is elements 3, 7, 11, 15, and must be exactly (0, 0, 0, 1) for an
  // affine matrix (the validator compares exactly, too). One finding per matrix; the validator
  // gives one per component.
  auto matrix_label = [&](std::size_t m) {
    return "matrix " + std::to_string(m) +
           (m < skin.joints.size()
                ? " (joints[" + std::to_string(m) + "], " + node_label(skin.joints[m]) + ")"
                : std::string(" (no joint uses it)"));
  };
  for (std::size_t m = 0; m < ibm.count; ++m) {
    const double* e = ibm.values.data() + 16 * m;
    const double* bad = std::find_if(e, e + 16, [](double v) { return !std::isfinite(v); });
    if (bad != e + 16) {
      report_each("ACCESSOR_INVALID_IBM", [&] {
        return std::pair(at, matrix_label(m) + ": element " + std::to_string(bad - e) + " is " +
                                 num(*bad));
      });
    } else if (e[3] != 0 || e[7] != 0 || e[11] != 0 || e[15] != 1) {
      report_each("ACCESSOR_INVALID_IBM", [&] {
        return std::pair(at, matrix_label(m) + ": last row is (" + num(e[3]) + ", " + num(e[7]) +
                                 ", " + num(e[11]) + ", " + num(e[15]) +
                                 "), expected (0, 0, 0, 1)");
      });
    }
  }
}

// A skinned node in a scene must find its skin's joints in that scene too: the validator asks,
// for each scene the node is in, that the scene holds the root of the joints' tree.
void CheckPass::check_skinned_node_scenes() {
  const std::size_t n = model_.nodes.size();
  std::vector<std::size_t> skinned;  // nodes whose skin has a common root
  for (std::size_t i = 0; i < n; ++i) {
    const int skin = model_.nodes[i].skin;
    if (in_range(skin, model_.skins) && in_range(model_.nodes[i].mesh, model_.meshes) &&
        skin_root_[static_cast<std::size_t>(skin)] >= 0)
      skinned.push_back(i);
  }
  if (skinned.empty()) return;
  std::vector<std::size_t> in_scene(n, 0);  // stamped with the scene index + 1
  std::vector<char> reported(n, 0);
  std::vector<int> stack;
  for (std::size_t s = 0; s < model_.scenes.size(); ++s) {
    const std::size_t stamp = s + 1;
    for (int root : model_.scenes[s].nodes)
      if (in_range(root, model_.nodes)) stack.push_back(root);
    while (!stack.empty()) {  // each node once per scene, loops or not
      const auto u = static_cast<std::size_t>(stack.back());
      stack.pop_back();
      if (in_scene[u] == stamp) continue;
      in_scene[u] = stamp;
      for (int child : model_.nodes[u].children)
        if (in_range(child, model_.nodes)) stack.push_back(child);
    }
    for (std::size_t i : skinned) {
      const int skin = model_.nodes[i].skin;
      const auto root = static_cast<std::size_t>(skin_root_[static_cast<std::size_t>(skin)]);
      if (in_scene[i] != stamp || in_scene[root] == stamp || std::exchange(reported[i], 1)) continue;
      report("NODE_SKIN_NO_SCENE", indexed("nodes", i),
             node_label(static_cast<int>(i)) + " (" + skin_label(skin) + ") is in " +
                 indexed("scenes", s) + ", which does not hold its joints (their root is " +
                 node_label(static_cast<int>(root)) + ")");
    }
  }
}

// What primitives ask of their accessors' data (AccessorUse), and their attribute counts, which
// must agree (the vertex count).
void CheckPass::gather_mesh_uses() {
  auto is_normalized_int = [](const tinygltf::Accessor& a) {
    return a.normalized && (a.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
                            a.componentType == TINYGLTF_COMPONENT_TYPE_SHORT);
  };
  for (std::size_t m = 0; m < model_.meshes.size(); ++m) {
    const auto& primitives = model_.meshes[m].primitives;
    for (std::size_t p = 0; p < primitives.size(); ++p) {
      const std::string at = indexed("meshes", m) + ".primitives" + brackets(p);
      std::optional<std::uint64_t> vertices;
      for (const auto& [name, index] : primitives[p].attributes) {
        if (!in_range(index, model_.accessors)) continue;  // UNRESOLVED_REFERENCE, see check_meshes
        const tinygltf::Accessor& a = model_.accessors[static_cast<std::size_t>(index)];
        AccessorUse& use = accessor_use_[static_cast<std::size_t>(index)];
        const std::string where = at + ".attributes." + name;
        if (!vertices) {
          vertices = a.count;
        } else if (*vertices != a.count) {
          report("MESH_PRIMITIVE_UNEQUAL_ACCESSOR_COUNT", where,
                 describe(doc_, index) + " has " + std::to_string(a.count) +
                     " elements, the primitive's other attributes " + std::to_string(*vertices));
        }
        // The formats these checks apply to (glTF 2.0 3.7.2.1, and KHR_mesh_quantization's).
        const bool float_or_quantized = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT || is_normalized_int(a);
        if (name == "NORMAL" && a.type == TINYGLTF_TYPE_VEC3 && float_or_quantized && use.normal_at.empty())
          use.normal_at = where;
        if (name == "TANGENT" && a.type == TINYGLTF_TYPE_VEC4 && float_or_quantized && use.tangent_at.empty())
          use.tangent_at = where;
        if (name == "COLOR_0" && a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT &&
            (a.type == TINYGLTF_TYPE_VEC3 || a.type == TINYGLTF_TYPE_VEC4) && use.color_at.empty())
          use.color_at = where;
      }
      const int indices = primitives[p].indices;
      if (!vertices || !in_range(indices, model_.accessors)) continue;
      const tinygltf::Accessor& a = model_.accessors[static_cast<std::size_t>(indices)];
      if (a.type != TINYGLTF_TYPE_SCALAR || a.normalized ||
          (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
           a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
           a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
        continue;
      AccessorUse& use = accessor_use_[static_cast<std::size_t>(indices)];
      if (use.indices_at.empty() || *vertices < use.vertices) {
        use.indices_at = at + ".indices";
        use.vertices = *vertices;
      }
    }
  }
}

void CheckPass::check_meshes() {
  // The validator checks a mesh's JOINTS_n against the smallest skin among the nodes that use the
  // mesh with a skin: an index valid for that skin is valid for all of them. Meshes no skinned
  // node uses get the attribute checks but no data checks.
  std::vector<int> min_joints(model_.meshes.size(), -1), min_skin(model_.meshes.size(), -1);
  for (const tinygltf::Node& node : model_.nodes) {
    if (!in_range(node.mesh, model_.meshes) || !in_range(node.skin, model_.skins)) continue;
    const int joints = static_cast<int>(model_.skins[static_cast<std::size_t>(node.skin)].joints.size());
    int& current = min_joints[static_cast<std::size_t>(node.mesh)];
    if (current < 0 || joints < current) {
      current = joints;
      min_skin[static_cast<std::size_t>(node.mesh)] = node.skin;
    }
  }
  std::set<std::vector<int>> checked;  // accessors and skin size already checked together
  for (std::size_t m = 0; m < model_.meshes.size(); ++m) {
    const auto& primitives = model_.meshes[m].primitives;
    for (std::size_t p = 0; p < primitives.size(); ++p) {
      const std::string at = indexed("meshes", m) + ".primitives" + brackets(p) + ".attributes";
      int joint_sets = 0, weight_sets = 0;
      int max_joint_set = -1, max_weight_set = -1;
      bool resolved = true;
      for (const auto& [name, accessor] : primitives[p].attributes) {
        const int j = set_index(name, "JOINTS_"), w = set_index(name, "WEIGHTS_");
        if (j < 0 && w < 0) continue;
        if (j >= 0) ++joint_sets, max_joint_set = std::max(max_joint_set, j);
        if (w >= 0) ++weight_sets, max_weight_set = std::max(max_weight_set, w);
        if (!in_range(accessor, model_.accessors)) {
          unresolved(at + "." + name, "accessor", accessor, model_.accessors.size());
          resolved = false;
        }
      }
      if (joint_sets != weight_sets) {
        report("MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH", at,
               std::to_string(joint_sets) + " JOINTS_n attributes but " +
                   std::to_string(weight_sets) + " WEIGHTS_n; each JOINTS_n needs its WEIGHTS_n");
        continue;
      }
      // Sets must be JOINTS_0..n-1 (another code's business when not): only those are checked.
      if (joint_sets == 0 || !resolved || max_joint_set != joint_sets - 1 ||
          max_weight_set != weight_sets - 1 || min_joints[m] < 1)
        continue;
      std::vector<int> key{min_joints[m]};
      for (int k = 0; k < joint_sets; ++k) {
        key.push_back(primitives[p].attributes.at("JOINTS_" + std::to_string(k)));
        key.push_back(primitives[p].attributes.at("WEIGHTS_" + std::to_string(k)));
      }
      if (!checked.insert(std::move(key)).second) continue;  // primitives sharing vertex data
      check_vertex_weights(m, p, joint_sets, min_joints[m] - 1, min_skin[m]);
    }
  }
}

// The validator's per-vertex test, in its order: for each component slot, for each set: a joint
// index past the skin is reported and its weight ignored; a zero weight is ignored; a joint listed
// twice is reported and counts once; a zero weight on a joint other than 0 is a warning; a
// negative weight is reported and not summed; the rest is summed in float32,
// and the vertex fails when |sum - 1| exceeds the tolerance times the number of weights summed.
void CheckPass::check_vertex_weights(std::size_t m, std::size_t p, int sets, int max_joint,
                                     int skin) {
  const auto& primitive = model_.meshes[m].primitives[p];
  const std::string at = indexed("meshes", m) + ".primitives" + brackets(p) + ".attributes.";
  std::vector<DecodedAccessor>& joints = joints_scratch_;
  std::vector<DecodedAccessor>& weights = weights_scratch_;
  if (joints.size() < static_cast<std::size_t>(sets)) {
    joints.resize(static_cast<std::size_t>(sets));
    weights.resize(static_cast<std::size_t>(sets));
  }
  for (std::size_t k = 0; k < static_cast<std::size_t>(sets); ++k) {
    const std::string j_name = "JOINTS_" + std::to_string(k), w_name = "WEIGHTS_" + std::to_string(k);
    const int j_index = primitive.attributes.at(j_name), w_index = primitive.attributes.at(w_name);
    if (!decode(j_index, at + j_name, joints[k]) || !decode(w_index, at + w_name, weights[k])) return;
    check_values(j_index, joints[k], false);
    check_values(w_index, weights[k], true);  // non-finite weights are reported per vertex below
    // Another code's business (vertex counts, VEC4 formats): without them, vertices do not pair.
    if (joints[k].components != 4 || weights[k].components != 4 ||
        joints[k].count != weights[k].count || joints[k].count != joints[0].count)
      return;
  }
  const std::string skin_name = skin_label(skin);
  const std::string sets_name =
      sets == 1 ? "weights" : "weights (WEIGHTS_0..WEIGHTS_" + std::to_string(sets - 1) + ")";
  const std::size_t vertices = joints[0].count;
  std::vector<double> used;  // joints of the vertex with a weight, reused: no allocation per vertex
  used.reserve(4 * static_cast<std::size_t>(sets));
  for (std::size_t v = 0; v < vertices; ++v) {
    float sum = 0.0f;
    double tolerance = 0.0;
    bool finite = true;
    double duplicate = -1;
    used.clear();
    for (std::size_t c = 0; c < 4; ++c) {
      for (std::size_t k = 0; k < static_cast<std::size_t>(sets); ++k) {
        const double joint = joints[k].values[4 * v + c];
        const double weight = weights[k].values[4 * v + c];
        if (joint > max_joint) {
          report_each("ACCESSOR_JOINTS_INDEX_OOB", [&] {
            return std::pair(at + "JOINTS_" + std::to_string(k),
                             "vertex " + std::to_string(v) + ": component " + std::to_string(c) +
                                 " is joint " + num(joint) + ", but " + skin_name + " has " +
                                 std::to_string(max_joint + 1) +
                                 (max_joint == 0 ? " joint" : " joints"));
          });
          continue;
        }
        if (!std::isfinite(weight)) {
          report_each("ACCESSOR_INVALID_FLOAT", [&] {
            return std::pair(at + "WEIGHTS_" + std::to_string(k), "vertex " + std::to_string(v) +
                                                                     ": component " +
                                                                     std::to_string(c) + " is " +
                                                                     num(weight));
          });
          finite = false;
          continue;
        }
        if (weight == 0) {
          if (joint != 0)
            report_each("ACCESSOR_JOINTS_USED_ZERO_WEIGHT", [&] {
              return std::pair(at + "JOINTS_" + std::to_string(k),
                               "vertex " + std::to_string(v) + ": component " + std::to_string(c) +
                                   " is joint " + num(joint) + " with weight 0 (unused joints are 0)");
            });
          continue;
        }
        const bool unique = std::find(used.begin(), used.end(), joint) == used.end();
        if (!unique) {
          duplicate = joint;
          report_each("ACCESSOR_JOINTS_INDEX_DUPLICATE", [&] {
            return std::pair(at + "JOINTS_" + std::to_string(k),
                             "vertex " + std::to_string(v) + ": component " + std::to_string(c) +
                                 " is joint " + num(joint) + ", which the vertex already uses");
          });
        } else {
          used.push_back(joint);
        }
        if (weight < 0) {
          report_each("ACCESSOR_WEIGHTS_NEGATIVE", [&] {
            return std::pair(at + "WEIGHTS_" + std::to_string(k), "vertex " + std::to_string(v) +
                                                                     ": component " +
                                                                     std::to_string(c) + " is " +
                                                                     num(weight));
          });
          continue;
        }
        if (!unique) continue;
        sum = static_cast<float>(static_cast<double>(sum) + weight);
        tolerance += options_.weights_sum_tolerance;
      }
    }
    // One finding per WEIGHTS_n of the vertex, as the validator reports it.
    if (finite && std::abs(static_cast<double>(sum) - 1.0) > tolerance)
      for (std::size_t k = 0; k < static_cast<std::size_t>(sets); ++k)
        report_each("ACCESSOR_WEIGHTS_NON_NORMALIZED", [&] {
          std::string message = "vertex " + std::to_string(v) + ": " + sets_name + " sum to " +
                                num(sum) + " (expected 1)";
          if (duplicate >= 0)
            message += "; joint " + num(duplicate) + " is listed twice and its second weight not counted";
          return std::pair(at + "WEIGHTS_" + std::to_string(k), std::move(message));
        });
  }
}

// ---------------------------------------------------------------------------------------------
// Animations. Read from the JSON, as the reader does: tinygltf drops channels without target.node.

void CheckPass::check_animations() {
  auto it = doc_.json.find("animations");
  if (it == doc_.json.end() || !it->is_array()) return;
  job_of_accessor_.assign(model_.accessors.size(), -1);
  first_target_.assign(model_.nodes.size() * 4, {0, -1});
  const json empty = json::array();
  for (std::size_t a = 0; a < it->size(); ++a) {
    const json& animation = (*it)[a];
    if (!animation.is_object()) continue;  // the reader refuses it (LOAD_FAILED)
    auto samplers_it = animation.find("samplers");
    auto channels_it = animation.find("channels");
    const json& samplers =
        samplers_it != animation.end() && samplers_it->is_array() ? *samplers_it : empty;
    const json& channels =
        channels_it != animation.end() && channels_it->is_array() ? *channels_it : empty;
    std::vector<SamplerUse> uses(samplers.size());
    check_channels(a, channels, samplers.size(), uses);
    for (std::size_t s = 0; s < samplers.size(); ++s)
      if (samplers[s].is_object()) check_sampler(a, s, samplers[s], uses[s]);
  }
  for (AccessorJob& j : jobs_) run_job(j);
}

// KHR_animation_pointer (when extensionsUsed declares it): a channel target with its object has
// path "pointer", no node, and a `pointer` that is a JSON pointer (RFC 6901, the extension's
// schema pattern ^(?:/(?:[^/~]|~0|~1)*)*$). What it points at is not checked (neither does the
// validator, which says its support of the extension is incomplete).
bool is_json_pointer(std::string_view p) {
  if (!p.empty() && p[0] != '/') return false;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p[i] == '~' && (i + 1 == p.size() || (p[i + 1] != '0' && p[i + 1] != '1'))) return false;
  return true;
}

void CheckPass::check_pointer_target(const std::string& at, const json& target) {
  auto ext = target.find("extensions");
  if (ext == target.end() || !ext->is_object()) return;
  auto object = ext->find("KHR_animation_pointer");
  if (object == ext->end() || !object->is_object() ||
      !contains_name(extension_names(doc_.json, "extensionsUsed"), "KHR_animation_pointer"))
    return;  // UNDECLARED_EXTENSION, or not an object (tinygltf drops it)
  const std::string ext_at = at + ".extensions.KHR_animation_pointer";
  if (target.contains("node"))
    report("KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_NODE", ext_at,
           "this extension requires the animation channel target node to be undefined");
  if (auto path = target.find("path");
      path != target.end() && path->is_string() && path->get_ref<const std::string&>() != "pointer")
    report("KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_PATH", ext_at,
           "this extension requires the animation channel target path to be 'pointer', found '" +
               path->get<std::string>() + "'");
  auto pointer = object->find("pointer");
  if (pointer == object->end())
    report("UNDEFINED_PROPERTY", ext_at, "property 'pointer' must be defined");
  else if (!pointer->is_string())
    report("TYPE_MISMATCH", ext_at + ".pointer", std::string(pointer->type_name()) + ", expected a string");
  else if (!is_json_pointer(pointer->get_ref<const std::string&>()))
    report("PATTERN_MISMATCH", ext_at + ".pointer",
           "value '" + pointer->get<std::string>() +
               "' does not match regexp pattern '^(?:\\/(?:[^/~]|~0|~1)*)*$' (a JSON pointer)");
}

void CheckPass::check_channels(std::size_t a, const json& channels, std::size_t sampler_count,
                               std::vector<SamplerUse>& uses) {
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const json& channel = channels[c];
    const std::string at = indexed("animations", a) + ".channels" + brackets(c);
    if (!channel.is_object()) continue;
    auto target = channel.find("target");
    if (target == channel.end()) {
      report("UNDEFINED_PROPERTY", at, "property 'target' must be defined");
      continue;
    }
    if (!target->is_object()) {
      report("TYPE_MISMATCH", at + ".target", std::string(target->type_name()) + ", expected an object");
      continue;
    }
    auto path_it = target->find("path");
    auto node_it = target->find("node");
    if (path_it == target->end())
      report("UNDEFINED_PROPERTY", at + ".target", "property 'path' must be defined");
    check_pointer_target(at + ".target", *target);
    // No node, or an extension's path (KHR_animation_pointer): not a node channel.
    if (path_it == target->end() || !path_it->is_string() || node_it == target->end()) continue;
    const int path = path_index(path_it->get_ref<const std::string&>());
    if (path < 0 || !is_index(*node_it)) continue;  // not an index: the reader refuses it
    const auto node64 = node_it->get<std::uint64_t>();
    const int node = node64 < model_.nodes.size() ? static_cast<int>(node64) : -1;
    if (node < 0)
      unresolved(at + ".target.node", "node", static_cast<std::int64_t>(node64), model_.nodes.size());
    int sampler = -1;
    if (auto s = channel.find("sampler"); s != channel.end() && is_index(*s)) {
      const auto s64 = s->get<std::uint64_t>();
      if (s64 < sampler_count)
        sampler = static_cast<int>(s64);
      else
        unresolved(at + ".sampler", "sampler", static_cast<std::int64_t>(s64), sampler_count,
                   "the animation");
    }
    if (node >= 0) {
      const tinygltf::Node& target_node = model_.nodes[static_cast<std::size_t>(node)];
      // glTF 2.0 3.11.1: TRS channels need TRS nodes; weights channels need morph targets.
      if (path != kWeights && !target_node.matrix.empty())
        report("ANIMATION_CHANNEL_TARGET_NODE_MATRIX", at + ".target",
               std::string("animates ") + path_name(path) + " of " + node_label(node) +
                   ", which is given by `matrix`");
      if (path == kWeights && morph_targets(node) == 0)
        report("ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS", at + ".target",
               "animates the weights of " + node_label(node) +
                   (in_range(target_node.mesh, model_.meshes) ? ", whose mesh has no morph targets"
                                                              : ", which has no mesh"));
      // Stamped with the animation, so the table is allocated once for all of them.
      auto& [stamp, earlier] =
          first_target_[static_cast<std::size_t>(node) * 4 + static_cast<std::size_t>(path)];
      // At the first channel's target, naming the later one, as the validator reports it.
      if (stamp == a + 1)
        report("ANIMATION_DUPLICATE_TARGETS",
               indexed("animations", a) + ".channels" + brackets(static_cast<std::size_t>(earlier)) +
                   ".target",
               std::string("animates ") + path_name(path) + " of " + node_label(node) +
                   ", as channels[" + std::to_string(c) + "] does");
      else
        stamp = a + 1, earlier = static_cast<int>(c);
    }
    if (sampler >= 0) {
      SamplerUse& use = uses[static_cast<std::size_t>(sampler)];
      if (use.channel[static_cast<std::size_t>(path)] < 0) {
        use.paths |= 1u << path;
        use.channel[static_cast<std::size_t>(path)] = static_cast<int>(c);
        use.node[static_cast<std::size_t>(path)] = node;
        if (path == kWeights && node >= 0) use.morph_targets = morph_targets(node);
      }
    }
  }
}

// Output formats by path (glTF 2.0 3.11.2, table "Animation sampler output"): translation and
// scale VEC3 FLOAT; rotation VEC4 FLOAT or normalized (UNSIGNED_)BYTE/SHORT; weights SCALAR, same
// component types.
bool output_format_fits(const tinygltf::Accessor& a, int path) {
  const int want = path == kRotation ? TINYGLTF_TYPE_VEC4
                   : path == kWeights ? TINYGLTF_TYPE_SCALAR : TINYGLTF_TYPE_VEC3;
  if (a.type != want) return false;
  if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) return !a.normalized;
  if (path != kRotation && path != kWeights) return false;
  return a.normalized && (a.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
                          a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                          a.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
                          a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
}

const char* output_formats(int path) {
  switch (path) {
    case kRotation:
      return "VEC4 FLOAT, or VEC4 BYTE, UNSIGNED_BYTE, SHORT or UNSIGNED_SHORT normalized";
    case kWeights:
      return "SCALAR FLOAT, or SCALAR BYTE, UNSIGNED_BYTE, SHORT or UNSIGNED_SHORT normalized";
    default: return "VEC3 FLOAT";
  }
}

AccessorJob& CheckPass::job(int accessor) {
  int& j = job_of_accessor_[static_cast<std::size_t>(accessor)];
  if (j < 0) {
    j = static_cast<int>(jobs_.size());
    jobs_.emplace_back().accessor = accessor;
  }
  return jobs_[static_cast<std::size_t>(j)];
}

void CheckPass::check_sampler(std::size_t a, std::size_t s, const json& sampler,
                              const SamplerUse& use) {
  const std::string at = indexed("animations", a) + ".samplers" + brackets(s);
  bool cubic = false;
  if (auto i = sampler.find("interpolation"); i != sampler.end() && i->is_string())
    cubic = i->get_ref<const std::string&>() == "CUBICSPLINE";
  auto index_of = [&](const char* key) -> int {
    auto v = sampler.find(key);
    if (v == sampler.end() || !is_index(*v)) return -1;  // tinygltf or the reader refuses it
    const auto i64 = v->get<std::uint64_t>();
    if (i64 < model_.accessors.size()) return static_cast<int>(i64);
    unresolved(at + "." + key, "accessor", static_cast<std::int64_t>(i64), model_.accessors.size());
    return -1;
  };
  const int input = index_of("input");
  const int output = index_of("output");
  // glTF 2.0 3.11.2: sampler data is tightly packed; a bufferView with byteStride is not allowed.
  auto check_stride = [&](int accessor, const std::string& where) {
    const int view = model_.accessors[static_cast<std::size_t>(accessor)].bufferView;
    if (in_range(view, model_.bufferViews) &&
        model_.bufferViews[static_cast<std::size_t>(view)].byteStride != 0)
      report("ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", where,
             indexed("accessors", static_cast<std::size_t>(accessor)) + " lies in " +
                 indexed("bufferViews", static_cast<std::size_t>(view)) + ", which has byteStride " +
                 std::to_string(model_.bufferViews[static_cast<std::size_t>(view)].byteStride));
  };

  bool times_usable = false;
  if (input >= 0) {
    const std::string in_at = at + ".input";
    const tinygltf::Accessor& in = model_.accessors[static_cast<std::size_t>(input)];
    check_stride(input, in_at);
    if (in.type != TINYGLTF_TYPE_SCALAR || in.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT ||
        in.normalized) {
      report("ANIMATION_SAMPLER_INPUT_ACCESSOR_INVALID_FORMAT", in_at,
             describe(doc_, input) + ": key times must be SCALAR FLOAT");
    } else {
      times_usable = true;
      AccessorJob& j = job(input);
      if (!j.times) {
        j.times = true;
        j.times_at = in_at;
      }
    }
    // glTF 2.0 3.11.2: the input accessor's min and max are the animation's time range (the
    // validator asks for them whatever the accessor's format). Stricter than the reader, which
    // takes the range from the keys themselves and needs neither.
    if (in.minValues.empty() || in.maxValues.empty())
      report("ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", in_at,
             describe(doc_, input) + ": accessor.min and accessor.max must be defined for "
                                       "animation input accessors");
    if (cubic && in.count < 2)
      report("ANIMATION_SAMPLER_INPUT_ACCESSOR_TOO_FEW_ELEMENTS", in_at,
             describe(doc_, input) + " has " + std::to_string(in.count) +
                 " key; CUBICSPLINE needs at least 2");
  }
  if (output < 0) return;
  const std::string out_at = at + ".output";
  const tinygltf::Accessor& out = model_.accessors[static_cast<std::size_t>(output)];
  check_stride(output, out_at);
  // Elements per key, for messages: x3 for CUBICSPLINE, x morph targets for weights.
  const int values_per_key =
      (cubic ? 3 : 1) * (use.paths & (1u << kWeights) ? use.morph_targets : 1);
  bool rotation_keys = false;
  for (int path = 0; path < 4; ++path) {
    if (!(use.paths & (1u << path))) continue;
    const int channel = use.channel[static_cast<std::size_t>(path)];
    const int node = use.node[static_cast<std::size_t>(path)];
    const std::string who = "channels[" + std::to_string(channel) + "] animates " +
                            path_name(path) + " of " +
                            (node >= 0 ? node_label(node) : std::string("a missing node"));
    // The validator checks the output per channel, at the channel's `sampler`: so does skelpipe,
    // for the first channel of each path that uses the sampler.
    const std::string channel_at =
        indexed("animations", a) + ".channels" + brackets(static_cast<std::size_t>(channel)) + ".sampler";
    if (!output_format_fits(out, path)) {
      report("ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT", channel_at,
             who + ": the output must be " + output_formats(path) + ", " +
                 describe(doc_, output) + " is not");
    } else if (path == kRotation) {
      rotation_keys = true;
    }
    if (input < 0) continue;
    // The validator skips the count when it cannot know it (weights without morph targets).
    const std::size_t keys = model_.accessors[static_cast<std::size_t>(input)].count;
    const std::size_t per_key = (cubic ? 3u : 1u) *
        (path == kWeights ? static_cast<std::size_t>(use.morph_targets) : 1u);
    if (per_key != 0 && out.count != keys * per_key) {
      std::string why = std::to_string(keys) + " keys";
      if (path == kWeights) why += " x " + std::to_string(use.morph_targets) + " morph targets";
      if (cubic) why += " x 3 for CUBICSPLINE: in-tangent, value, out-tangent";
      report("ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT", channel_at,
             who + ": " + describe(doc_, output) + " has " + std::to_string(out.count) +
                 " elements, expected " + std::to_string(keys * per_key) + " (" + why + ")");
    }
  }
  AccessorJob& j = job(output);
  if (!j.values) {
    j.values = true;
    j.values_at = out_at;
    j.values_input = times_usable ? input : -1;
    j.values_per_key = values_per_key;
  }
  const std::size_t mode = cubic ? 1 : 0;
  if (rotation_keys && !j.rotations[mode]) {
    j.rotations[mode] = true;
    j.rotations_at[mode] = out_at;
    j.rotations_input[mode] = times_usable ? input : -1;
  }
}

// "key 5 (t=0.2083333)", or "key 5" when the key times are not known.
std::string CheckPass::key_time(int input, std::size_t key) const {
  std::string s = "key " + std::to_string(key);
  if (input < 0 || job_of_accessor_[static_cast<std::size_t>(input)] < 0) return s;
  // A sampler's input job comes before its output job, so its times are kept by now.
  const std::vector<double>& times =
      jobs_[static_cast<std::size_t>(job_of_accessor_[static_cast<std::size_t>(input)])].kept_times;
  return key < times.size() ? s + " (t=" + num(times[key]) + ")" : s;
}

void CheckPass::run_job(AccessorJob& j) {
  // Key times are kept for the messages of later jobs; everything else is decoded into scratch.
  DecodedAccessor times;
  DecodedAccessor* decoded = j.times ? &times : &scratch_;
  if (!decode(j.accessor, j.times ? j.times_at : j.values_at, *decoded)) return;
  // Key times and FLOAT key values are checked for finiteness below, in the sampler's words.
  check_values(j.accessor, *decoded,
               j.times || (j.values && decoded->component_type == TINYGLTF_COMPONENT_TYPE_FLOAT));
  const std::vector<double>& v = decoded->values;
  if (j.times) {
    // The validator's order: a non-finite time is ACCESSOR_INVALID_FLOAT, a negative one is
    // reported and not compared, and every other key must come after the last one compared.
    double previous = 0;
    std::size_t previous_key = 0;
    bool have_previous = false;
    for (std::size_t k = 0; k < v.size(); ++k) {
      const double t = v[k];
      if (!std::isfinite(t)) {
        report_each("ACCESSOR_INVALID_FLOAT", [&] {
          return std::pair(j.times_at, "key " + std::to_string(k) + ": time is " + num(t));
        });
      } else if (t < 0) {
        report_each("ACCESSOR_ANIMATION_INPUT_NEGATIVE", [&] {
          return std::pair(j.times_at, "key " + std::to_string(k) + " (t=" + num(t) + ") is negative");
        });
      } else {
        if (have_previous && !(t > previous))
          report_each("ACCESSOR_ANIMATION_INPUT_NON_INCREASING", [&] {
            return std::pair(j.times_at, "key " + std::to_string(k) + " (t=" + num(t) +
                                             ") is not after key " + std::to_string(previous_key) +
                                             " (t=" + num(previous) + ")");
          });
        previous = t;
        previous_key = k;
        have_previous = true;
      }
    }
  }
  if (j.values && !j.times && decoded->component_type == TINYGLTF_COMPONENT_TYPE_FLOAT) {
    const auto components = static_cast<std::size_t>(decoded->components);
    const auto per_key = static_cast<std::size_t>(j.values_per_key);
    for (std::size_t i = first_non_finite(v); i < v.size(); ++i) {
      if (std::isfinite(v[i])) continue;
      const std::size_t element = i / components;
      report_each("ACCESSOR_INVALID_FLOAT", [&] {
        // "key 2 (t=1)", "key 2 (t=1), element 7" (tangents, morph targets), or "element 7".
        std::string where = per_key == 0 ? "element " + std::to_string(element)
                                         : key_time(j.values_input, element / per_key);
        if (per_key > 1) where += ", element " + std::to_string(element);
        return std::pair(j.values_at, where + ": component " + std::to_string(i % components) +
                                          " is " + num(v[i]));
      });
      i = (element + 1) * components - 1;  // one finding per element
    }
  }
  for (std::size_t mode = 0; mode < 2; ++mode) {
    if (!j.rotations[mode] || decoded->components != 4) continue;
    // CUBICSPLINE keys are (in-tangent, value, out-tangent): only values are rotations.
    const std::size_t stride = mode == 1 ? 3 : 1, offset = mode == 1 ? 1 : 0;
    // | |q| - 1 | <= tolerance as bounds on |q|^2: no square root per key.
    const double tolerance = options_.unit_length_tolerance;
    const double low = tolerance < 1 ? (1 - tolerance) * (1 - tolerance) : 0;
    const double high = (1 + tolerance) * (1 + tolerance);
    for (std::size_t k = 0; (k * stride + offset) < decoded->count; ++k) {
      const double* q = v.data() + 4 * (k * stride + offset);
      const double norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
      if (norm2 >= low && norm2 <= high) continue;
      const double norm = std::sqrt(norm2);
      if (!std::isfinite(norm)) continue;  // reported as ACCESSOR_INVALID_FLOAT
      if (std::abs(norm - 1.0) > tolerance)  // the exact test, for keys near the bounds
        report_each("ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION", [&] {
          return std::pair(j.rotations_at[mode],
                           key_time(j.rotations_input[mode], k) + ": quaternion (" + num(q[0]) +
                               ", " + num(q[1]) + ", " + num(q[2]) + ", " + num(q[3]) +
                               ") has norm " + num(norm) + ", expected 1 +/- " + num(tolerance));
        });
    }
  }
  if (j.times) j.kept_times = std::move(decoded->values);
}

// The shared pass of read_and_check() and check_structure().
bool check_document(const SourceDocument& doc, Findings& findings,
                    const StructureCheckOptions& options) {
  return CheckPass(doc, findings, options).run();
}

// The accessors the Scene build decodes (inverse bind matrices, animation sampler inputs and
// outputs) that hold no stored data.
std::vector<int> unstored_scene_accessors(const SourceDocument& doc) {
  std::vector<int> out;
  auto unstored = [&doc](const json& v) {
    if (!is_index(v) || v.get<std::uint64_t>() >= doc.model.accessors.size()) return false;
    const auto i = v.get<std::size_t>();
    const bool unusable = i < doc.accessor_unusable.size() && doc.accessor_unusable[i];
    return !unusable && !has_stored_data(doc, static_cast<int>(i));  // unusable: LOAD_FAILED
  };
  if (auto skins = doc.json.find("skins"); skins != doc.json.end() && skins->is_array())
    for (const json& skin : *skins)
      if (auto i = skin.find("inverseBindMatrices"); i != skin.end() && unstored(*i)) out.push_back(i->get<int>());
  if (auto anims = doc.json.find("animations"); anims != doc.json.end() && anims->is_array())
    for (const json& anim : *anims) {
      auto samplers = anim.is_object() ? anim.find("samplers") : anim.end();
      if (samplers == anim.end() || !samplers->is_array()) continue;
      for (const json& sampler : *samplers)
        for (const char* key : {"input", "output"})
          if (auto v = sampler.is_object() ? sampler.find(key) : sampler.end(); v != sampler.end() && unstored(*v))
            out.push_back(v->get<int>());
    }
  return out;
}

}  // namespace

std::optional<Asset> read_and_check(const std::filesystem::path& path, Findings& findings,
                                    const StructureCheckOptions& options) {
  std::vector<std::string> warnings;
  DocumentIssues issues;
  auto doc = open_document(path, warnings, &issues);
  // Every problem of buffers, bufferViews and accessors; the file is read on after non-blocking
  // ones only. A blocking one is the reader's error itself (already a finding); a refusal after
  // non-blocking ones (a warning, then a primitive without attributes) is a finding of its own.
  const bool blocked = std::any_of(issues.begin(), issues.end(), [](const DocumentIssue& i) { return i.blocking; });
  for (DocumentIssue& i : issues) findings.add(i.code, std::move(i.path), std::move(i.message));
  if (!doc && blocked) return std::nullopt;
  if (!doc) {
    const Error& e = doc.error();
    Finding f = as_finding(e.code().empty() ? "LOAD_FAILED" : e.code(), e.message());
    findings.add(f.code, std::move(f.path), std::move(f.message));
    return std::nullopt;
  }
  if (check_document(**doc, findings, options)) return std::nullopt;
  // The checks found nothing the reader refuses, as far as they go; the Scene build has rules of
  // its own (a zero node rotation, an unknown interpolation...), reported as they come.
  const std::vector<int> unstored = unstored_scene_accessors(**doc);
  auto asset = build_asset(std::move(*doc), std::move(warnings));
  // The build's error names the accessor it could not use ("... (accessors[3]): ...").
  auto at_fault = std::find_if(unstored.begin(), unstored.end(), [&asset](int a) {
    return !asset && asset.error().message().find(indexed("accessors", static_cast<std::size_t>(a))) !=
                         std::string::npos;
  });
  if (!asset && at_fault != unstored.end()) {
    // The Scene needs data the file does not hold (zeros, or a buffer without uri): the structure
    // is all there is to check, as for the Khronos validator; say why quality was not checked.
    findings.add("DATA_NOT_STORED", indexed("accessors", static_cast<std::size_t>(*at_fault)),
                 "holds no stored data (no bufferView, or a buffer without uri): checked for "
                 "structure only; the Scene cannot be built (" + asset.error().message() + ")");
    return std::nullopt;
  }
  if (!asset) {
    Finding f = as_finding("LOAD_FAILED", asset.error().message());
    findings.add(f.code, std::move(f.path), std::move(f.message));
    return std::nullopt;
  }
  return std::move(*asset);
}

void check_structure(const Asset& asset, Findings& findings, const StructureCheckOptions& options) {
  if (asset.source) check_document(*asset.source, findings, options);
}

}  // namespace skelpipe::io
