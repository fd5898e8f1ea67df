#include "skelpipe/io/gltf_writer.h"

#include <algorithm>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <unordered_map>

#include "io/as_read.h"
#include "io/copied_images.h"
#include "io/glb_container.h"
#include "io/source_document.h"
#include "io/uri.h"
#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/atomic_file.h"

namespace skelpipe::io {
namespace {

using nlohmann::json;

constexpr int kFloat = 5126;
constexpr std::int64_t kPendingView = -2;  // marks new accessors until their bufferView exists

std::size_t align4(std::size_t n) { return (n + 3) & ~std::size_t{3}; }

// The BIN chunk (or .bin file) as a list of byte ranges, laid out first and written once, straight
// into the output file's image (write()): building it in a vector that was then copied into the GLB
// moved every byte of a 5 MB output three times (the new animation data, grown by doubling, then
// the BIN, then the GLB) and faulted in as much fresh memory. Pieces start on 4-byte boundaries;
// the gaps are zeros.
class BinLayout {
 public:
  // Places `length` bytes that `write` will put at the returned offset.
  std::size_t add(std::size_t length, std::function<void(char*)> write) {
    const std::size_t at = align4(size_);
    pieces_.push_back({at, length, std::move(write)});
    size_ = at + length;
    return at;
  }
  // Places a copy of [data, data + length), which must outlive write().
  std::size_t add_copy(const void* data, std::size_t length) {
    return add(length, [data, length](char* out) { std::memcpy(out, data, length); });
  }
  // Places bytes the layout keeps (an image read from its file).
  std::size_t add_owned(std::vector<unsigned char> bytes) {
    owned_.push_back(std::move(bytes));
    const std::vector<unsigned char>& kept = owned_.back();
    return add_copy(kept.data(), kept.size());
  }
  std::size_t size() const { return align4(size_); }  // padded, as the buffer's byteLength
  bool empty() const { return size_ == 0; }
  // Writes all size() bytes to `out`.
  void write(char* out) const {
    std::size_t end = 0;
    for (const Piece& p : pieces_) {
      std::memset(out + end, 0, p.offset - end);
      p.write(out + p.offset);
      end = p.offset + p.length;
    }
    std::memset(out + end, 0, size() - end);
  }

 private:
  struct Piece {
    std::size_t offset = 0, length = 0;
    std::function<void(char*)> write;
  };
  std::vector<Piece> pieces_;
  std::deque<std::vector<unsigned char>> owned_;  // deque: the pieces point into it
  std::size_t size_ = 0;
};

// obj[key] when obj is an object that has it, else null: a look-up that neither throws on a value
// of the wrong type nor inserts a null member into the document.
json* member(json& obj, const char* key) {
  if (!obj.is_object()) return nullptr;
  auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

// obj.extensions[name][key], likewise.
json* extension_member(json& obj, const char* name, const char* key) {
  json* extensions = member(obj, "extensions");
  json* extension = extensions ? member(*extensions, name) : nullptr;
  return extension ? member(*extension, key) : nullptr;
}

// Every place the core spec (and the extensions skelpipe knows) refers to an accessor.
template <typename F>
void for_each_accessor_ref(json& doc, F&& f) {
  auto each_value = [&f](json& obj) {
    if (obj.is_object())
      for (auto& [key, ref] : obj.items()) f(ref);
  };
  if (auto meshes = doc.find("meshes"); meshes != doc.end() && meshes->is_array())
    for (json& mesh : *meshes) {
      auto prims = mesh.find("primitives");
      if (prims == mesh.end() || !prims->is_array()) continue;
      for (json& p : *prims) {
        if (auto a = p.find("attributes"); a != p.end()) each_value(*a);
        if (auto i = p.find("indices"); i != p.end()) f(*i);
        if (auto t = p.find("targets"); t != p.end() && t->is_array())
          for (json& target : *t) each_value(target);
      }
    }
  if (auto skins = doc.find("skins"); skins != doc.end() && skins->is_array())
    for (json& skin : *skins)
      if (auto i = skin.find("inverseBindMatrices"); i != skin.end()) f(*i);
  if (auto anims = doc.find("animations"); anims != doc.end() && anims->is_array())
    for (json& anim : *anims)
      if (auto s = anim.find("samplers"); s != anim.end() && s->is_array())
        for (json& sampler : *s) {
          if (auto i = sampler.find("input"); i != sampler.end()) f(*i);
          if (auto o = sampler.find("output"); o != sampler.end()) f(*o);
        }
  if (auto nodes = doc.find("nodes"); nodes != doc.end() && nodes->is_array())
    for (json& node : *nodes)
      if (json* attributes = extension_member(node, "EXT_mesh_gpu_instancing", "attributes")) each_value(*attributes);
}

// Every place that refers to a bufferView.
template <typename F>
void for_each_view_ref(json& doc, F&& f) {
  if (auto accessors = doc.find("accessors"); accessors != doc.end() && accessors->is_array())
    for (json& a : *accessors) {
      if (auto v = a.find("bufferView"); v != a.end()) f(*v);
      if (auto sp = a.find("sparse"); sp != a.end() && sp->is_object())
        for (const char* part : {"indices", "values"})
          if (auto p = sp->find(part); p != sp->end() && p->contains("bufferView"))
            f((*p)["bufferView"]);
    }
  if (auto images = doc.find("images"); images != doc.end() && images->is_array())
    for (json& image : *images)
      if (auto v = image.find("bufferView"); v != image.end()) f(*v);
  if (auto meshes = doc.find("meshes"); meshes != doc.end() && meshes->is_array())
    for (json& mesh : *meshes)
      if (auto prims = mesh.find("primitives"); prims != mesh.end() && prims->is_array())
        for (json& p : *prims)
          if (json* view = extension_member(p, "KHR_draco_mesh_compression", "bufferView")) f(*view);
}

template <typename ForEach>
std::vector<bool> referenced(json& doc, std::size_t count, ForEach for_each) {
  std::vector<bool> used(count, false);
  for_each(doc, [&](json& ref) {
    if (ref.is_number_integer() && ref.get<std::int64_t>() >= 0 &&
        static_cast<std::size_t>(ref.get<std::int64_t>()) < count)
      used[static_cast<std::size_t>(ref.get<std::int64_t>())] = true;
  });
  return used;
}

// Removes the entries of doc[array] that were referenced before (`before`) and are not any more
// (`after`), renumbering every reference. Entries nothing known referred to in the first place
// are kept: an extension skelpipe does not know may use them.
template <typename ForEach>
int drop_unreferenced(json& doc, const char* array, const std::vector<bool>& before,
                      ForEach for_each) {
  if (!doc.contains(array)) return 0;
  json& items = doc[array];
  const std::size_t count = items.size();
  std::vector<bool> after = referenced(doc, count, for_each);
  std::vector<std::int64_t> remap(count, -1);
  json kept = json::array();
  for (std::size_t i = 0; i < count; ++i) {
    bool was = i < before.size() ? before[i] : true;
    if (was && !after[i]) continue;
    remap[i] = static_cast<std::int64_t>(kept.size());
    kept.push_back(std::move(items[i]));
  }
  const int dropped = static_cast<int>(count - kept.size());
  if (dropped == 0) {
    items = std::move(kept);
    return 0;
  }
  items = std::move(kept);
  for_each(doc, [&](json& ref) {
    if (ref.is_number_integer() && ref.get<std::int64_t>() >= 0 &&
        static_cast<std::size_t>(ref.get<std::int64_t>()) < count)
      ref = remap[static_cast<std::size_t>(ref.get<std::int64_t>())];
  });
  if (items.empty()) doc.erase(array);
  return dropped;
}

// New data (animations, and inverse bind matrices of a scene built in code): float accessors
// packed into one bufferView, key times shared between samplers that have the same ones. Only the
// layout is decided here; the floats are written once, into the output file's image (write()),
// from the doubles they come from.
class NewData {
 public:
  explicit NewData(json& accessors) : accessors_(accessors) {}

  int add_matrices(const std::vector<Mat4>& matrices) {
    std::vector<double>& values = owned_.emplace_back();
    values.reserve(matrices.size() * 16);
    for (const Mat4& m : matrices)
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) values.push_back(m[c][r]);
    return push(add(values, 16, "MAT4"));
  }

  int add_times(const std::vector<double>& times) {
    std::uint64_t h = hash_doubles(times);
    auto [lo, hi] = shared_times_.equal_range(h);
    for (auto it = lo; it != hi; ++it)
      if (it->second.first == &times || *it->second.first == times) return it->second.second;
    json a = add(times, 1, "SCALAR");
    a["min"] = json::array({static_cast<float>(times.front())});
    a["max"] = json::array({static_cast<float>(times.back())});
    int index = push(std::move(a));
    shared_times_.emplace(h, std::make_pair(&times, index));
    return index;
  }

  // `path` is the path of the channels that use the sampler, if any do.
  int add_values(const Sampler& s, std::optional<Path> path) {
    const bool scalar = path ? *path == Path::weights : s.components != 3 && s.components != 4;
    const char* type = scalar ? "SCALAR" : s.components == 4 ? "VEC4" : "VEC3";
    return push(add(s.values, scalar ? 1 : s.components, type));
  }

  // Points the new accessors at bufferView `view_index`, known only once the old accessors and
  // views are compacted (which also renumbers the new accessors: hence the marker, not indices).
  static void place(json& accessors, int view_index) {
    for (json& a : accessors)
      if (a.value("bufferView", std::int64_t{0}) == kPendingView) a["bufferView"] = view_index;
  }
  std::size_t size() const { return size_; }
  bool empty() const { return created_.empty(); }
  // Writes the size() bytes of the bufferView to `out`: every value as a float32.
  void write(char* out) const {
    for (const Piece& p : pieces_) {
      char* at = out + p.offset;
      for (double v : *p.values) {
        const auto f = static_cast<float>(v);
        std::memcpy(at, &f, 4);
        at += 4;
      }
    }
  }

 private:
  json add(const std::vector<double>& values, int components, const char* type) {
    json a = {{"bufferView", kPendingView},
              {"byteOffset", size_},
              {"componentType", kFloat},
              {"count", values.size() / static_cast<std::size_t>(components)},
              {"type", type}};
    pieces_.push_back({size_, &values});
    size_ += values.size() * 4;
    return a;
  }

  int push(json a) {
    accessors_.push_back(std::move(a));
    int index = static_cast<int>(accessors_.size() - 1);
    created_.push_back(index);
    return index;
  }

  struct Piece {
    std::size_t offset = 0;              // in the bufferView
    const std::vector<double>* values;   // the scene's, or owned_
  };
  json& accessors_;
  std::vector<Piece> pieces_;
  std::deque<std::vector<double>> owned_;  // values built here (matrices); deque: pieces point in
  std::size_t size_ = 0;
  std::vector<int> created_;
  std::unordered_multimap<std::uint64_t, std::pair<const std::vector<double>*, int>> shared_times_;
};

// Sets a node's transform properties in `node` from the model: its matrix, or T, R and S.
void put_transform(json& node, const Node& n) {
  node.erase("matrix");
  node.erase("translation");
  node.erase("rotation");
  node.erase("scale");
  if (n.matrix) {
    json m = json::array();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m.push_back((*n.matrix)[c][r]);
    node["matrix"] = m;
    return;
  }
  if (n.translation != Vec3(0.0)) node["translation"] = {n.translation.x, n.translation.y, n.translation.z};
  if (!(n.rotation == Quat())) node["rotation"] = {n.rotation.x, n.rotation.y, n.rotation.z, n.rotation.w};
  if (n.scale != Vec3(1.0)) node["scale"] = {n.scale.x, n.scale.y, n.scale.z};
}

bool same_transform(const Node& a, const Node& b) {
  return a.translation == b.translation && a.rotation == b.rotation && a.scale == b.scale &&
         a.matrix == b.matrix;
}

json node_json(const Node& n) {
  json node = json::object();
  if (!n.name.empty()) node["name"] = n.name;
  put_transform(node, n);
  if (!n.children.empty()) {
    node["children"] = json::array();
    for (NodeId c : n.children) node["children"].push_back(c.value);
  }
  if (n.skin >= 0) node["skin"] = n.skin;
  return node;
}

// Brings doc's nodes up to date with the scene: nodes as read (`read`) are patched where a stage
// changed them (transform, name, children); nodes past them are new and appended, new roots
// joining the default scene.
void patch_nodes(json& doc, const Scene& scene, const std::vector<Node>& read) {
  if (scene.nodes.empty()) return;
  json& nodes = doc["nodes"];
  if (!nodes.is_array()) nodes = json::array();
  for (std::size_t i = 0; i < scene.nodes.size(); ++i) {
    const Node& now = scene.nodes[i];
    if (i >= read.size()) {
      nodes.push_back(node_json(now));
      continue;
    }
    json& node = nodes[i];
    const Node& was = read[i];
    if (!same_transform(now, was)) {
      // A stage that moved a node given as a matrix changed its TRS: write that instead.
      Node changed = now;
      if (now.matrix && was.matrix && *now.matrix == *was.matrix) changed.matrix.reset();
      put_transform(node, changed);
    }
    if (now.name != was.name) node["name"] = now.name;
    if (now.children != was.children) {
      node["children"] = json::array();
      for (NodeId c : now.children) node["children"].push_back(c.value);
      if (now.children.empty()) node.erase("children");
    }
  }
  std::vector<bool> in_scene(scene.nodes.size(), false);
  if (doc.contains("scenes"))
    for (const json& s : doc["scenes"])
      for (const json& n : s.value("nodes", json::array()))
        if (n.is_number_integer() && n.get<std::size_t>() < in_scene.size()) in_scene[n.get<std::size_t>()] = true;
  for (std::size_t i = read.size(); i < scene.nodes.size(); ++i) {
    if (scene.nodes[i].parent.valid() || in_scene[i]) continue;
    if (!doc.contains("scenes") || doc["scenes"].empty()) doc["scenes"] = json::array({{{"nodes", json::array()}}});
    const std::size_t target = doc.value("scene", 0);
    doc["scenes"][target < doc["scenes"].size() ? target : 0]["nodes"].push_back(i);
    if (!doc.contains("scene")) doc["scene"] = 0;
  }
}

// Likewise for skins; changed inverse bind matrices become new data.
template <typename NewMatrices>
void patch_skins(json& doc, const Scene& scene, const std::vector<Skin>& read, NewMatrices&& add_matrices) {
  if (scene.skins.empty()) return;
  json& skins = doc["skins"];
  if (!skins.is_array()) skins = json::array();
  for (std::size_t i = 0; i < scene.skins.size(); ++i) {
    const Skin& now = scene.skins[i];
    const Skin* was = i < read.size() ? &read[i] : nullptr;
    if (!was) skins.push_back(json::object());
    json& skin = skins[i];
    if (!was || now.joints != was->joints) {
      skin["joints"] = json::array();
      for (NodeId j : now.joints) skin["joints"].push_back(j.value);
    }
    if (!was || now.name != was->name) {
      if (now.name.empty()) skin.erase("name");
      else skin["name"] = now.name;
    }
    if (!was || now.skeleton != was->skeleton) {
      if (now.skeleton.valid()) skin["skeleton"] = now.skeleton.value;
      else skin.erase("skeleton");
    }
    if (!was || now.inverse_bind_matrices != was->inverse_bind_matrices) {
      if (now.inverse_bind_matrices.empty()) skin.erase("inverseBindMatrices");  // identity
      else skin["inverseBindMatrices"] = add_matrices(now.inverse_bind_matrices);
    }
  }
}

// The scenes of a scene built in code: as given, else one holding every root.
json scenes_for(const Scene& scene) {
  json scenes = json::array();
  for (const auto& roots : scene.scenes) {
    json s = {{"nodes", json::array()}};
    for (NodeId r : roots) s["nodes"].push_back(r.value);
    scenes.push_back(std::move(s));
  }
  if (scenes.empty() && !scene.nodes.empty()) {
    json s = {{"nodes", json::array()}};
    for (std::size_t i = 0; i < scene.nodes.size(); ++i)
      if (!scene.nodes[i].parent.valid()) s["nodes"].push_back(i);
    scenes.push_back(std::move(s));
  }
  return scenes;
}

Result<std::vector<unsigned char>> read_whole_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot open ", path.string());
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}
// The steps of write_gltf(), in the order it takes them. Each says what it takes and what it
// leaves; errors name the output (`out_name`).

// Step 1. Refuses an output that is not .glb or .gltf, or whose files would replace a file the
// asset was read from. Callers check this before they start (check_write, plan_run); the writer
// refuses it again, so that no path through the code can write onto the files the asset was read
// from. Leaves nothing.
Status check_output(const Asset& asset, const std::filesystem::path& out) {
  const std::string out_name = out.string();
  std::string ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".glb" && ext != ".gltf")
    return fail(out_name, ": output must end in .glb or .gltf");
  if (auto clash = find_write_clash(asset_files(asset), output_files(asset, out))) return fail(*clash);
  return Status::ok();
}

// Step 2. The document to patch: the file's own JSON, or for a scene built in code a new one
// with its scenes. Nodes, skins and animations are not yet the scene's.
json start_document(const Scene& scene, const SourceDocument* source) {
  json doc = source ? source->json : json{{"asset", {{"version", "2.0"}, {"generator", "skelpipe"}}}};
  if (!source && !scene.nodes.empty()) {
    doc["scenes"] = scenes_for(scene);
    doc["scene"] = scene.default_scene >= 0 ? scene.default_scene : 0;
  }
  return doc;
}

// Step 3. Nodes and skins: what a stage changed is patched into the file's own objects; a scene
// built in code has no objects yet, so all of it is new. Changed inverse bind matrices go to
// `data`.
void patch_nodes_and_skins(json& doc, const Scene& scene, const SourceDocument* source, NewData& data) {
  static const std::vector<Node> kNoNodes;
  static const std::vector<Skin> kNoSkins;
  patch_nodes(doc, scene, source ? source->nodes : kNoNodes);
  patch_skins(doc, scene, source ? source->skins : kNoSkins,
              [&data](const std::vector<Mat4>& m) { return data.add_matrices(m); });
}

// The JSON of animation `a`, which a stage changed: `original` (the file's animation, when `a`
// came from one, with `origin`) with new samplers and channels, whose data is laid out in `data`,
// and the file's pass-through channels (and their samplers) after them.
Result<json> rebuilt_animation(const Animation& a, const AnimationOrigin* origin, json& original_anims,
                               const Scene& scene, NewData& data, const std::string& out_name) {
  json anim = origin ? original_anims[static_cast<std::size_t>(a.source_index)] : json::object();
  if (!a.name.empty()) anim["name"] = a.name;
  json samplers = json::array(), channels = json::array();
  std::vector<std::optional<Path>> sampler_path(a.samplers.size());
  for (std::size_t ci = 0; ci < a.channels.size(); ++ci) {
    const Channel& c = a.channels[ci];
    if (c.sampler < 0 || static_cast<std::size_t>(c.sampler) >= a.samplers.size() || !c.node.valid() ||
        static_cast<std::size_t>(c.node.value) >= scene.nodes.size())
      return fail(out_name, ": animation \"", a.name, "\" channel ", ci, " refers to sampler ", c.sampler,
                  " of ", a.samplers.size(), " / node ", c.node.value, " of ", scene.nodes.size());
    sampler_path[static_cast<std::size_t>(c.sampler)] = c.path;
  }
  for (std::size_t k = 0; k < a.samplers.size(); ++k) {
    const Sampler& s = a.samplers[k];
    if (s.times.empty()) return fail(out_name, ": animation \"", a.name, "\" sampler ", k, " has no keys");
    samplers.push_back({{"input", data.add_times(s.times)},
                        {"output", data.add_values(s, sampler_path[k])},
                        {"interpolation", to_string(s.interpolation)}});
  }
  for (const Channel& c : a.channels)
    channels.push_back({{"sampler", c.sampler},
                        {"target", {{"node", c.node.value}, {"path", to_string(c.path)}}}});
  if (origin) {
    std::map<std::int64_t, std::size_t> moved;  // source sampler -> new index
    const json& src = original_anims[static_cast<std::size_t>(a.source_index)];
    for (int ci : origin->passthrough) {
      json ch = src["channels"][static_cast<std::size_t>(ci)];
      std::int64_t old = ch.value("sampler", std::int64_t{-1});
      if (old >= 0 && static_cast<std::size_t>(old) < src["samplers"].size()) {
        auto [it, inserted] = moved.emplace(old, samplers.size());
        if (inserted) samplers.push_back(src["samplers"][static_cast<std::size_t>(old)]);
        ch["sampler"] = it->second;
      }
      channels.push_back(std::move(ch));
    }
  }
  anim["samplers"] = std::move(samplers);
  anim["channels"] = std::move(channels);
  return anim;
}

// Step 4. doc.animations becomes the scene's: the untouched ones verbatim (is_as_read()), the
// changed ones rebuilt around their pass-through channels (rebuilt_animation(), new data in
// `data`), the ones left without any channel dropped (glTF requires at least one: the clip is
// gone, its data too). Counts the rebuilt ones in report.animations_rewritten.
Status write_animations(json& doc, const Scene& scene, const SourceDocument* source, NewData& data,
                        const std::string& out_name, WriteReport& report) {
  json original_anims = doc.contains("animations") ? doc["animations"] : json::array();
  json anims = json::array();
  for (const Animation& a : scene.animations) {
    const AnimationOrigin* origin =
        source && a.source_index >= 0 &&
                static_cast<std::size_t>(a.source_index) < source->animations.size()
            ? &source->animations[static_cast<std::size_t>(a.source_index)]
            : nullptr;
    if (origin && is_as_read(*source, a)) {
      anims.push_back(original_anims[static_cast<std::size_t>(a.source_index)]);
      continue;
    }
    const bool has_channels = !a.channels.empty() || (origin && !origin->passthrough.empty());
    if (!has_channels) continue;  // glTF requires at least one channel: the clip is gone, data too
    ++report.animations_rewritten;
    auto anim = rebuilt_animation(a, origin, original_anims, scene, data, out_name);
    if (!anim) return anim.error();
    anims.push_back(std::move(*anim));
  }
  if (anims.empty()) doc.erase("animations");
  else doc["animations"] = std::move(anims);
  return Status::ok();
}

// Step 6. One buffer: every kept bufferView's bytes (from the source's buffers), then the new
// data (its accessors pointed at its view), placed in `bin`. Returns the bufferViews, renumbered
// into that one buffer, for step 7 to append embedded images to; doc.bufferViews is set in step
// 8. Leaves doc.accessors removed when it is empty.
Result<json> lay_out_buffer_views(json& doc, const SourceDocument* source, NewData& data, BinLayout& bin,
                                  const std::string& out_name) {
  json views = doc.contains("bufferViews") ? doc["bufferViews"] : json::array();
  for (json& v : views) {
    auto b = v.value("buffer", std::int64_t{-1});
    auto offset = v.value("byteOffset", std::uint64_t{0});
    auto length = v.value("byteLength", std::uint64_t{0});
    if (!source || b < 0 || static_cast<std::size_t>(b) >= source->buffers.size() ||
        offset + length > source->buffers[static_cast<std::size_t>(b)].size())
      return fail(out_name, ": a bufferView refers to data that was not read");
    const std::span<const unsigned char> data_bytes = source->buffers[static_cast<std::size_t>(b)];
    v["buffer"] = 0;
    v["byteOffset"] = bin.add_copy(data_bytes.data() + offset, length);
  }
  if (!data.empty()) {
    const std::size_t at = bin.add(data.size(), [&data](char* dst) { data.write(dst); });
    json view = {{"buffer", 0}, {"byteOffset", at}, {"byteLength", data.size()}};
    NewData::place(doc["accessors"], static_cast<int>(views.size()));
    views.push_back(std::move(view));
  }
  if (doc.contains("accessors") && doc["accessors"].empty()) doc.erase("accessors");
  return views;
}

// An image that cannot be read stays external, reachable from where the output is written.
void keep_external(json& image, const std::filesystem::path& file, const std::filesystem::path& out_dir) {
  std::error_code ec;
  std::filesystem::path rel = std::filesystem::relative(
      std::filesystem::absolute(file, ec), std::filesystem::absolute(out_dir.empty() ? "." : out_dir, ec), ec);
  if (!ec && !rel.empty()) image["uri"] = path_to_uri(rel);
}

// Step 7a (.gltf). External images are copied beside the output (io/asset_files.h states the
// names), so that the output folder can be moved or shipped without the source tree: `copies`
// (copied_images()) are read into `copy_bytes`, each a file of `image_files` (spans into
// `copy_bytes`, whose capacity is reserved here), and doc.images point at the copies. An image
// that cannot be read stays external (a warning in `report`).
void copy_images_beside(json& doc, const std::vector<CopiedImage>& copies,
                        const std::filesystem::path& out_dir,
                        std::vector<std::vector<unsigned char>>& copy_bytes,
                        std::vector<PendingFile>& image_files, WriteReport& report) {
  copy_bytes.reserve(copies.size());  // the spans of image_files point into its elements
  if (auto images = doc.find("images"); images != doc.end() && images->is_array()) {
    for (const CopiedImage& c : copies) {
      if (auto read = read_whole_file(c.source)) {
        copy_bytes.push_back(std::move(*read));
        const std::vector<unsigned char>& kept = copy_bytes.back();
        image_files.push_back({c.destination, std::span<const char>(reinterpret_cast<const char*>(kept.data()), kept.size())});
        for (std::size_t i : c.images) (*images)[i]["uri"] = path_to_uri(c.destination.filename());
        continue;
      }
      for (std::size_t i : c.images) {
        keep_external((*images)[i], c.source, out_dir);
        report.warnings.push_back("images[" + std::to_string(i) + "].uri: \"" + (*images)[i]["uri"].get<std::string>() +
                                  "\" cannot be read; the output refers to it where it is");
      }
    }
  }
}

// Step 7b (.glb). Every image given by a URI (data: or a file beside the source, `source_dir`) is
// embedded: its bytes placed in `bin`, a bufferView for them appended to `views`, the image
// pointed at it. A file that cannot be read stays external (a warning in `report`).
Status embed_images(json& doc, const std::filesystem::path& source_dir, const std::filesystem::path& out_dir,
                    BinLayout& bin, json& views, const std::string& out_name, WriteReport& report) {
  auto images = doc.find("images");
  if (images == doc.end() || !images->is_array()) return Status::ok();
  for (std::size_t i = 0; i < images->size(); ++i) {
    json& image = (*images)[i];
    if (!image.contains("uri") || !image["uri"].is_string()) continue;
    const std::string uri = image["uri"].get<std::string>();
    std::optional<std::vector<unsigned char>> bytes;
    std::string mime;
    if (is_data_uri(uri)) {
      bytes = decode_data_uri(uri, &mime);
      if (!bytes) return fail(out_name, ": images[", i, "].uri: malformed data URI");
    } else {
      std::filesystem::path file = source_dir / uri_to_path(uri);
      if (auto read = read_whole_file(file)) {
        bytes = std::move(*read);
        mime = image.value("mimeType", mime_from_extension(file));
      } else {
        report.warnings.push_back("images[" + std::to_string(i) + "].uri: \"" + uri +
                                  "\" not found; the .glb refers to it by URI");
        keep_external(image, file, out_dir);
        continue;
      }
    }
    const std::size_t length = bytes->size();
    json view = {{"buffer", 0}, {"byteOffset", bin.add_owned(std::move(*bytes))}, {"byteLength", length}};
    views.push_back(std::move(view));
    image.erase("uri");
    image["bufferView"] = views.size() - 1;
    if (!mime.empty()) image["mimeType"] = mime;
  }
  return Status::ok();
}

// Step 8. doc.bufferViews becomes `views` and doc.buffers the one buffer of `bin` (keeping the
// first buffer's name, extras and extensions; a .gltf's refers to `bin_path`), or neither when
// there is nothing to hold.
void put_buffers(json& doc, json views, const BinLayout& bin, bool binary,
                 const std::filesystem::path& bin_path) {
  if (views.empty()) doc.erase("bufferViews");
  else doc["bufferViews"] = std::move(views);
  if (bin.empty()) {
    doc.erase("buffers");
  } else {
    json buffer = json::object();
    if (doc.contains("buffers") && !doc["buffers"].empty()) {
      const json& first = doc["buffers"][0];
      for (const char* key : {"name", "extras", "extensions"})
        if (first.contains(key)) buffer[key] = first[key];
    }
    buffer["byteLength"] = bin.size();
    if (!binary) buffer["uri"] = path_to_uri(bin_path.filename());
    doc["buffers"] = json::array({std::move(buffer)});
  }
}

// Step 9 (.glb). Writes `doc` and `bin` as one GLB file, atomically; returns its size.
Result<std::size_t> write_glb_file(const json& doc, const BinLayout& bin, const std::filesystem::path& out,
                                   const std::string& out_name) {
  std::string text = doc.dump(-1, ' ', false, json::error_handler_t::replace);
  while (text.size() % 4 != 0) text.push_back(' ');
  const std::size_t total = 12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size());
  if (total > 0xFFFFFFFFull) return fail(out_name, ": a .glb cannot exceed 4 GiB");
  // The file's image, filled once: header, JSON chunk, BIN chunk.
  std::unique_ptr<char[]> glb(new char[total]);  // default-initialised: every byte is written
  char* at = glb.get();
  auto put = [&at](std::uint32_t v) {
    std::memcpy(at, &v, 4);
    at += 4;
  };
  put(kGlbMagic);
  put(2);
  put(static_cast<std::uint32_t>(total));
  put(static_cast<std::uint32_t>(text.size()));
  put(kChunkJson);
  std::memcpy(at, text.data(), text.size());
  at += text.size();
  if (!bin.empty()) {
    put(static_cast<std::uint32_t>(bin.size()));
    put(kChunkBin);
    bin.write(at);
  }
  if (Status s = write_file_atomic(out, std::span<const char>(glb.get(), total)); !s) return s.error();
  return total;
}

// Step 9 (.gltf). Writes `doc` (indented), the .bin of `bin` and the copied images as one atomic
// unit: the .bin and the copied images, then the .gltf that refers to them. Returns their sizes'
// sum.
Result<std::size_t> write_gltf_files(const json& doc, const BinLayout& bin, const std::filesystem::path& out,
                                     const std::filesystem::path& bin_path,
                                     const std::vector<PendingFile>& image_files) {
  std::string text = doc.dump(2, ' ', false, json::error_handler_t::replace);
  text.push_back('\n');
  std::unique_ptr<char[]> bin_bytes(new char[bin.size()]);
  bin.write(bin_bytes.get());
  std::vector<PendingFile> files;
  if (!bin.empty()) files.push_back({bin_path, std::span<const char>(bin_bytes.get(), bin.size())});
  files.insert(files.end(), image_files.begin(), image_files.end());
  files.push_back({out, std::span<const char>(text.data(), text.size())});
  std::size_t bytes = 0;
  for (const PendingFile& f : files) bytes += f.bytes.size();
  if (Status s = write_files_atomic(files); !s) return s.error();
  return bytes;
}

}  // namespace

Result<WriteReport> write_gltf(const Asset& asset, const std::filesystem::path& out) {
  const Scene& scene = asset.scene;
  const SourceDocument* source = asset.source.get();
  const std::string out_name = out.string();
  const bool binary = is_glb_path(out);
  WriteReport report;
  if (Status s = check_output(asset, out); !s) return s.error();                            // step 1

  json doc = start_document(scene, source);                                                 // step 2
  // What the file's own objects refer to before any step changes them: step 5 drops only what
  // was referenced then and is not any more.
  const std::size_t original_accessors = doc.contains("accessors") ? doc["accessors"].size() : 0;
  const std::size_t original_views = doc.contains("bufferViews") ? doc["bufferViews"].size() : 0;
  const std::vector<bool> accessors_before =
      referenced(doc, original_accessors, [](json& d, auto&& f) { for_each_accessor_ref(d, f); });
  const std::vector<bool> views_before =
      referenced(doc, original_views, [](json& d, auto&& f) { for_each_view_ref(d, f); });
  if (!doc.contains("accessors")) doc["accessors"] = json::array();
  NewData data(doc["accessors"]);  // new accessors are appended to doc.accessors as steps add them

  patch_nodes_and_skins(doc, scene, source, data);                                          // step 3
  if (Status s = write_animations(doc, scene, source, data, out_name, report); !s)          // step 4
    return s.error();

  // Step 5. Compact: accessors the rewritten animations no longer use, then the bufferViews
  // behind them.
  report.accessors_dropped = drop_unreferenced(
      doc, "accessors", accessors_before, [](json& d, auto&& f) { for_each_accessor_ref(d, f); });
  drop_unreferenced(doc, "bufferViews", views_before,
                    [](json& d, auto&& f) { for_each_view_ref(d, f); });

  BinLayout bin;
  auto views = lay_out_buffer_views(doc, source, data, bin, out_name);                      // step 6
  if (!views) return views.error();

  // Step 7. External images: copied beside a .gltf, embedded into a .glb.
  const std::filesystem::path source_dir = source ? source->path.parent_path() : std::filesystem::path();
  const std::filesystem::path out_dir = out.parent_path();
  const std::vector<CopiedImage> copies =
      source && !binary ? copied_images(source->json, source->path, out) : std::vector<CopiedImage>{};
  std::vector<std::vector<unsigned char>> copy_bytes;  // of the copies that could be read
  std::vector<PendingFile> image_files;
  copy_images_beside(doc, copies, out_dir, copy_bytes, image_files, report);
  if (binary)
    if (Status s = embed_images(doc, source_dir, out_dir, bin, *views, out_name, report); !s)
      return s.error();

  const std::filesystem::path bin_path = std::filesystem::path(out).replace_extension(".bin");
  put_buffers(doc, std::move(*views), bin, binary, bin_path);                               // step 8

  auto bytes = binary ? write_glb_file(doc, bin, out, out_name)                             // step 9
                      : write_gltf_files(doc, bin, out, bin_path, image_files);
  if (!bytes) return bytes.error();
  report.bytes = *bytes;
  return report;
}

}  // namespace skelpipe::io
