// Skinned geometry as plain data: what a glTF mesh primitive holds for skinning, decoded (io/
// mesh_reader.h fills it; mesh/skinning.h poses it; mesh/mesh_file.h writes it). Positions and
// normals are in the mesh's bind space (the space the inverse bind matrices map from), as glTF
// stores them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "skelpipe/math/types.h"
#include "skelpipe/model/ids.h"

namespace skelpipe {

// The skin influences of a vertex set: `sets` groups of four (glTF's JOINTS_n / WEIGHTS_n pairs,
// n = 0 .. sets-1), vertex-major, so vertex v's influences are [v * 4 * sets, (v + 1) * 4 * sets).
// Joint indices index Skin::joints; weights are as stored (normalized integers decoded), not
// renormalised: glTF's skinned position is the weighted sum as written (validate checks the sum).
struct Influences {
  int sets = 0;
  std::vector<std::uint16_t> joints;
  std::vector<double> weights;
  std::size_t per_vertex() const { return static_cast<std::size_t>(4 * sets); }
};

// One primitive of a glTF mesh. Triangle strips and fans are turned into triangles here, with
// the winding glTF 2.0 section 3.7.2.1 gives; points and lines have no triangles.
struct MeshPrimitive {
  int mesh = -1;                     // meshes[mesh].primitives[primitive]
  int primitive = -1;
  std::vector<Vec3> positions;       // POSITION
  std::vector<Vec3> normals;         // NORMAL, empty when the primitive has none
  Influences influences;             // sets == 0 when the primitive has no JOINTS_0/WEIGHTS_0
  std::vector<std::uint32_t> triangles;  // 3 vertex indices each, counter-clockwise front faces
  int morph_targets = 0;             // targets the primitive has (not applied: see io/mesh_reader.h)
  std::size_t vertex_count() const { return positions.size(); }
  std::size_t triangle_count() const { return triangles.size() / 3; }
};

// A node that draws a mesh with a skin: glTF poses every such primitive by the skin's joints and
// ignores the node's own transform (glTF 2.0 section 3.7.3.3).
struct SkinnedMesh {
  NodeId node;
  int skin = -1;                          // index into Scene::skins
  int mesh = -1;                          // glTF mesh index
  std::vector<MeshPrimitive> primitives;  // those with POSITION, in file order
  std::size_t vertex_count() const {
    std::size_t n = 0;
    for (const MeshPrimitive& p : primitives) n += p.vertex_count();
    return n;
  }
};

}  // namespace skelpipe
