// The Scene built from a document open_document() accepted (contract: io/scene_build.h).
#include "io/scene_build.h"

#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "io/accessor.h"
#include "io/as_read.h"
#include "io/json_prechecks.h"
#include "skelpipe/math/approx.h"
#include "skelpipe/math/transform.h"
#include "skelpipe/model/hierarchy.h"

namespace skelpipe::io {

using nlohmann::json;

namespace {

constexpr double kMinQuatNorm = 1e-9;                 // below this a quaternion has no direction

Vec3 vec3_or(const std::vector<double>& v, Vec3 fallback) {
  return v.size() == 3 ? Vec3(v[0], v[1], v[2]) : fallback;
}

}  // namespace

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

namespace {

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

}  // namespace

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

namespace {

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

}  // namespace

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
  origin.shape = shape_fingerprint(anim);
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

Mat4 node_matrix(const tinygltf::Node& node) {
  Mat4 m(1.0);
  if (node.matrix.size() != 16) return m;
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row)
      m[col][row] = node.matrix[static_cast<std::size_t>(col * 4 + row)];  // column-major
  return m;
}

}  // namespace skelpipe::io
