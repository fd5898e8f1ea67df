// The OpenMesh side of mesh/ (private: no public header includes this). A triangle mesh in double
// precision built from plain data (model/mesh.h), with the skin influences as custom vertex
// properties, for OpenMesh's IO and algorithms.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "skelpipe/math/types.h"
#include "skelpipe/model/mesh.h"

namespace skelpipe::mesh {

struct Traits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;

// Counts of what building had to change (mesh_file.h MeshFileReport says why).
struct BuildCounts {
  std::size_t triangles_dropped = 0;
  std::vector<std::uint32_t> copied_from;  // vertex positions.size() + i copies vertex copied_from[i]
};

// The mesh of `positions` (+ `normals` when not empty) and `triangles` (indices checked by the
// caller). Vertices [0, positions.size()) keep their numbers; a triangle OpenMesh cannot add
// without a complex edge or vertex gets three new vertices appended. `influences` (sets == 0:
// none) become the vertex properties kSkinJoints / kSkinWeights, one entry per influence set
// (a copied vertex copies them).
inline constexpr const char* kSkinJoints = "skin_joints";
inline constexpr const char* kSkinWeights = "skin_weights";
using SkinJoints = std::vector<std::array<std::uint16_t, 4>>;
using SkinWeights = std::vector<std::array<double, 4>>;
TriMesh build_trimesh(std::span<const Vec3> positions, std::span<const Vec3> normals,
                      std::span<const std::uint32_t> triangles, const Influences* influences, BuildCounts& counts);

}  // namespace skelpipe::mesh
