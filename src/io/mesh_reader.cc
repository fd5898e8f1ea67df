// Skinned meshes from the document (io/mesh_reader.h has the contract).
#include "skelpipe/io/mesh_reader.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "io/accessor.h"
#include "io/source_document.h"

namespace skelpipe::io {
namespace {

std::string attribute_path(const std::string& at, const std::string& name, int accessor) {
  return at + ".attributes." + name + " (accessors[" + std::to_string(accessor) + "])";
}

// accessors[index] decoded as `count` elements of `components`, of one of `types` (the
// component types glTF 2.0 section 3.7.2.1 allows for the attribute).
Status read_attribute(const SourceDocument& doc, int index, const std::string& where, int components,
                      std::initializer_list<int> types, std::size_t count, DecodedAccessor& out) {
  if (Status s = read_accessor(doc, index, where, out); !s) return s;
  bool allowed = false;
  for (int t : types) allowed = allowed || t == out.component_type;
  if (out.components != components || !allowed)
    return fail(where, ": ", component_type_name(out.component_type), " with ", out.components,
                " components, which glTF does not allow here");
  if (count != static_cast<std::size_t>(-1) && out.count != count)
    return fail(where, ": ", out.count, " elements, POSITION has ", count);
  return Status::ok();
}

// The triangles of `indices` drawn in `mode` (glTF 2.0 section 3.7.2.1): a strip's triangle i is
// (i, i+1+i%2, i+2-i%2), keeping every triangle counter-clockwise; a fan's is (i+1, i+2, 0).
// Degenerate triangles (two equal indices: how strips are stitched) are dropped.
void triangulate(const std::vector<std::uint32_t>& indices, int mode, std::vector<std::uint32_t>& out) {
  auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    if (a == b || b == c || a == c) return;
    out.insert(out.end(), {a, b, c});
  };
  const std::size_t n = indices.size();
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    for (std::size_t i = 0; i + 2 < n; i += 3) add(indices[i], indices[i + 1], indices[i + 2]);
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (std::size_t i = 0; i + 2 < n; ++i)
      add(indices[i], indices[i + 1 + i % 2], indices[i + 2 - i % 2]);
  } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    for (std::size_t i = 0; i + 2 < n; ++i) add(indices[i + 1], indices[i + 2], indices[0]);
  }
}

Result<MeshPrimitive> read_primitive(const SourceDocument& doc, int mesh, int p, std::size_t skin_joints,
                                     const std::string& user) {
  const tinygltf::Primitive& src = doc.model.meshes[static_cast<std::size_t>(mesh)].primitives[static_cast<std::size_t>(p)];
  const std::string at = "meshes[" + std::to_string(mesh) + "].primitives[" + std::to_string(p) + "]";
  MeshPrimitive out;
  out.mesh = mesh;
  out.primitive = p;
  out.morph_targets = static_cast<int>(src.targets.size());
  auto attribute = [&](const std::string& name) {
    auto it = src.attributes.find(name);
    return it == src.attributes.end() ? -1 : it->second;
  };
  // KHR_mesh_quantization (gltfpack's output) stores positions as integers, normalized or not,
  // and normals as normalized bytes or shorts; without it glTF allows FLOAT only.
  const auto& used = doc.model.extensionsUsed;
  const bool quantized = std::find(used.begin(), used.end(), "KHR_mesh_quantization") != used.end();
  const std::initializer_list<int> float_only = {TINYGLTF_COMPONENT_TYPE_FLOAT};
  const std::initializer_list<int> quantized_positions = {
      TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
      TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT};
  const std::initializer_list<int> quantized_normals = {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_BYTE,
                                                        TINYGLTF_COMPONENT_TYPE_SHORT};
  DecodedAccessor a;
  const int position = attribute("POSITION");
  if (Status s = read_attribute(doc, position, attribute_path(at, "POSITION", position), 3,
                                quantized ? quantized_positions : float_only, static_cast<std::size_t>(-1), a);
      !s)
    return s.error();
  const std::size_t count = a.count;
  out.positions.resize(count);
  for (std::size_t v = 0; v < count; ++v)
    out.positions[v] = Vec3(a.values[3 * v], a.values[3 * v + 1], a.values[3 * v + 2]);
  if (const int normal = attribute("NORMAL"); normal >= 0) {
    const std::string where = attribute_path(at, "NORMAL", normal);
    if (Status s = read_attribute(doc, normal, where, 3, quantized ? quantized_normals : float_only, count, a); !s)
      return s.error();
    if (a.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT && !a.normalized)
      return fail(where, ": integer normals must be normalized (KHR_mesh_quantization)");
    out.normals.resize(count);
    for (std::size_t v = 0; v < count; ++v)
      out.normals[v] = Vec3(a.values[3 * v], a.values[3 * v + 1], a.values[3 * v + 2]);
  }
  int sets = 0;
  while (attribute("JOINTS_" + std::to_string(sets)) >= 0) ++sets;
  // glTF 2.0 section 3.7.3.3: a skinned mesh's primitives carry JOINTS_0 and WEIGHTS_0. Without
  // them the skinning formula puts every vertex at the origin; saying so beats drawing that.
  if (sets == 0) return fail(at, ": no JOINTS_0 / WEIGHTS_0, yet ", user, ": nothing says how its vertices follow the joints");
  if (sets > 0) {
    Influences& inf = out.influences;
    inf.sets = sets;
    inf.joints.resize(count * inf.per_vertex());
    inf.weights.resize(count * inf.per_vertex());
    for (int n = 0; n < sets; ++n) {
      const std::string jn = "JOINTS_" + std::to_string(n), wn = "WEIGHTS_" + std::to_string(n);
      const int joints = attribute(jn), weights = attribute(wn);
      if (weights < 0) return fail(at, ".attributes: ", jn, " without ", wn);
      const std::string jwhere = attribute_path(at, jn, joints);
      if (Status s = read_attribute(doc, joints, jwhere, 4,
                                    {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                                    count, a);
          !s)
        return s.error();
      if (a.normalized) return fail(jwhere, ": joint indices must not be normalized");
      for (std::size_t v = 0; v < count; ++v)
        for (std::size_t k = 0; k < 4; ++k) {
          const double j = a.values[4 * v + k];
          if (j >= static_cast<double>(skin_joints))
            return fail(jwhere, ": vertex ", v, " names joint ", j, ", ", user);
          inf.joints[v * inf.per_vertex() + 4 * static_cast<std::size_t>(n) + k] = static_cast<std::uint16_t>(j);
        }
      const std::string wwhere = attribute_path(at, wn, weights);
      if (Status s = read_attribute(doc, weights, wwhere, 4,
                                    {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                     TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT},
                                    count, a);
          !s)
        return s.error();
      if (a.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT && !a.normalized)
        return fail(wwhere, ": integer weights must be normalized");
      if (std::size_t bad = first_non_finite(a.values); bad < a.values.size())
        return fail(wwhere, ": vertex ", bad / 4, " has a weight that is not a finite number");
      for (std::size_t v = 0; v < count; ++v)
        for (std::size_t k = 0; k < 4; ++k)
          inf.weights[v * inf.per_vertex() + 4 * static_cast<std::size_t>(n) + k] = a.values[4 * v + k];
    }
  }
  std::vector<std::uint32_t> indices;
  if (src.indices >= 0) {
    const std::string where = at + ".indices (accessors[" + std::to_string(src.indices) + "])";
    if (Status s = read_attribute(doc, src.indices, where, 1,
                                  {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                   TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT},
                                  static_cast<std::size_t>(-1), a);
        !s)
      return s.error();
    indices.resize(a.count);
    for (std::size_t i = 0; i < a.count; ++i) {
      if (a.values[i] >= static_cast<double>(count))
        return fail(where, ": index ", i, " is ", a.values[i], ", POSITION has ", count, " vertices");
      indices[i] = static_cast<std::uint32_t>(a.values[i]);
    }
  } else {
    indices.resize(count);
    for (std::size_t v = 0; v < count; ++v) indices[v] = static_cast<std::uint32_t>(v);
  }
  triangulate(indices, src.mode, out.triangles);
  return out;
}

}  // namespace

Result<std::vector<SkinnedMesh>> read_skinned_meshes(const Asset& asset) {
  std::vector<SkinnedMesh> out;
  if (!asset.source) return out;
  const SourceDocument& doc = *asset.source;
  const Scene& scene = asset.scene;
  const std::string file = asset.path.string();
  for (std::size_t n = 0; n < scene.nodes.size(); ++n) {
    const Node& node = scene.nodes[n];
    if (node.mesh < 0 || node.skin < 0) continue;
    if (static_cast<std::size_t>(node.mesh) >= doc.model.meshes.size())
      return fail(file, ": nodes[", n, "].mesh: mesh ", node.mesh, " does not exist");
    SkinnedMesh m;
    m.node = NodeId(static_cast<std::int32_t>(n));
    m.skin = node.skin;
    m.mesh = node.mesh;
    const std::size_t joints = scene.skins[static_cast<std::size_t>(node.skin)].joints.size();
    const std::string user = "skins[" + std::to_string(node.skin) + "] has " + std::to_string(joints) +
                             " joints (nodes[" + std::to_string(n) + "] \"" + node.name + "\" draws it with that skin)";
    const auto& primitives = doc.model.meshes[static_cast<std::size_t>(node.mesh)].primitives;
    for (std::size_t p = 0; p < primitives.size(); ++p) {
      if (primitives[p].attributes.count("POSITION") == 0) continue;
      auto prim = read_primitive(doc, node.mesh, static_cast<int>(p), joints, user);
      if (!prim) return prim.error().at(file);
      m.primitives.push_back(std::move(*prim));
    }
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace skelpipe::io
