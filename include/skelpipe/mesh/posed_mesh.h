// The skinned meshes of a scene posed frame by frame, for every caller that needs the visible
// surface (pose_mesh's files, the skinned-vertex error, the report's pictures): the joint
// matrices of each mesh's skin from sampled frames, then mesh/skinning.h, into one vertex array.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/mesh/skinning.h"
#include "skelpipe/model/mesh.h"
#include "skelpipe/model/scene.h"
#include "skelpipe/sample/clip_frames.h"

namespace skelpipe {

enum class SkinningMethod { lbs, dqs };

class MeshPoser {
 public:
  // `meshes` (io::read_skinned_meshes) of `scene`, whose skins they name.
  MeshPoser(const Scene& scene, std::vector<SkinnedMesh> meshes, SkinningMethod method);

  // The nodes to sample (sample_clip, with world matrices): every joint of the meshes' skins,
  // each once.
  std::span<const NodeId> nodes() const { return nodes_; }
  // The meshes' vertices one after the other (mesh by mesh, primitive by primitive), and their
  // triangles renumbered into that order.
  std::size_t vertex_count() const { return vertices_; }
  std::span<const std::uint32_t> triangles() const { return triangles_; }
  bool has_normals() const { return normals_; }  // every primitive has NORMAL
  const std::vector<SkinnedMesh>& meshes() const { return meshes_; }
  // For each vertex, its mesh (index into meshes()) and the joint with its largest weight (index
  // into that mesh's skin.joints): where a vertex error is said to be.
  std::span<const std::uint32_t> vertex_mesh() const { return vertex_mesh_; }
  std::span<const std::uint16_t> vertex_joint() const { return vertex_joint_; }
  // Vertex v as the file has it: "meshes[0].primitives[1] vertex 17".
  std::string vertex_path(std::size_t v) const;

  // Frame `f` of `frames` (sampled for nodes(), world matrices kept) posed into `positions`, and
  // into `*normals` when it is given (left empty unless has_normals()), world space. Allocates
  // nothing after the first call. Errors (DQS only): a joint matrix no rotation represents,
  // naming the time, skin, joint and node.
  Status pose(const ClipFrames& frames, std::size_t f, std::vector<Vec3>& positions,
              std::vector<Vec3>* normals = nullptr);
  const Scene& scene() const { return *scene_; }

 private:
  const Scene* scene_;
  std::vector<SkinnedMesh> meshes_;
  SkinningMethod method_;
  std::vector<NodeId> nodes_;
  std::vector<std::vector<std::size_t>> slot_;  // per mesh, per skin joint: its index in nodes_
  std::size_t vertices_ = 0;
  bool normals_ = true;
  std::vector<std::uint32_t> triangles_, vertex_mesh_;
  std::vector<std::uint16_t> vertex_joint_;
  std::vector<Mat4> model_T_joint_, matrices_;
  std::vector<DqsJoint> dqs_;
};

}  // namespace skelpipe
