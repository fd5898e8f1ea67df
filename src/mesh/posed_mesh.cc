// Skinned meshes posed from sampled frames (mesh/posed_mesh.h).
#include "skelpipe/mesh/posed_mesh.h"

#include <algorithm>
#include <map>
#include <string>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "skelpipe/math/transform.h"

namespace skelpipe {

MeshPoser::MeshPoser(const Scene& scene, std::vector<SkinnedMesh> meshes, SkinningMethod method)
    : scene_(&scene), meshes_(std::move(meshes)), method_(method) {
  std::map<std::int32_t, std::size_t> slot_of;  // node -> index in nodes_
  for (const SkinnedMesh& m : meshes_) {
    const Skin& skin = scene.skins[static_cast<std::size_t>(m.skin)];
    std::vector<std::size_t>& slots = slot_.emplace_back();
    for (NodeId n : skin.joints) {
      auto [it, added] = slot_of.emplace(n.value, nodes_.size());
      if (added) nodes_.push_back(n);
      slots.push_back(it->second);
    }
    for (const MeshPrimitive& p : m.primitives) {
      const auto base = static_cast<std::uint32_t>(vertices_);
      for (std::uint32_t i : p.triangles) triangles_.push_back(base + i);
      normals_ = normals_ && !p.normals.empty();
      const std::size_t per = p.influences.per_vertex();
      for (std::size_t v = 0; v < p.vertex_count(); ++v) {
        vertex_mesh_.push_back(static_cast<std::uint32_t>(&m - meshes_.data()));
        std::size_t best = 0;
        for (std::size_t k = 1; k < per; ++k)
          if (p.influences.weights[v * per + k] > p.influences.weights[v * per + best]) best = k;
        vertex_joint_.push_back(per ? p.influences.joints[v * per + best] : 0);
      }
      vertices_ += p.vertex_count();
    }
  }
  normals_ = normals_ && vertices_ > 0;
}

namespace {

// A joint matrix no rotation represents either mirrors (det < 0, well away from 0 for its size)
// or is singular (det ~ 0, or an axis of zero length: a zero scale, as transform.h counts it).
bool mirrors(const Mat4& m) {
  const Mat3 a(m);
  const double x = glm::length(a[0]), y = glm::length(a[1]), z = glm::length(a[2]);
  if (std::min({x, y, z}) < kMinDecomposableScale) return false;
  return glm::determinant(a) < -1e-9 * x * y * z;
}

}  // namespace

std::string MeshPoser::vertex_path(std::size_t v) const {
  for (const SkinnedMesh& m : meshes_)
    for (const MeshPrimitive& p : m.primitives) {
      if (v < p.vertex_count())
        return "meshes[" + std::to_string(p.mesh) + "].primitives[" + std::to_string(p.primitive) + "] vertex " +
               std::to_string(v);
      v -= p.vertex_count();
    }
  return "vertex " + std::to_string(v) + " (none)";
}

Status MeshPoser::pose(const ClipFrames& frames, std::size_t f, std::vector<Vec3>& positions,
                       std::vector<Vec3>* normals) {
  positions.resize(vertices_);
  const bool with_normals = normals && normals_;
  if (normals) normals->resize(with_normals ? vertices_ : 0);
  std::size_t at = 0;
  for (std::size_t m = 0; m < meshes_.size(); ++m) {
    const SkinnedMesh& mesh = meshes_[m];
    const Skin& skin = scene_->skins[static_cast<std::size_t>(mesh.skin)];
    const std::size_t J = skin.joints.size();
    model_T_joint_.resize(J);
    matrices_.resize(J);
    for (std::size_t j = 0; j < J; ++j) model_T_joint_[j] = frames.model_T_node[frames.at(f, slot_[m][j])];
    joint_matrices(model_T_joint_, skin.inverse_bind_matrices, matrices_);
    if (method_ == SkinningMethod::dqs) {
      if (const std::optional<std::size_t> j = prepare_dqs(matrices_, dqs_)) {
        const NodeId node = skin.joints[*j];
        const double det = glm::determinant(Mat3(matrices_[*j]));
        return fail("t=", frames.times[f], " s: skins[", mesh.skin, "] joint ", *j, " (nodes[", node.value, "] \"",
                    scene_->node(node).name, "\"): its joint matrix ", mirrors(matrices_[*j]) ? "mirrors" : "is singular",
                    " (det ", det, "), which no rotation represents: dual-quaternion skinning cannot pose it "
                    "(use skinning: lbs)");
      }
    }
    for (const MeshPrimitive& p : mesh.primitives) {
      const std::size_t n = p.vertex_count();
      SkinningJob job{.matrices = matrices_,
                      .positions = p.positions,
                      .normals = with_normals ? std::span<const Vec3>(p.normals) : std::span<const Vec3>(),
                      .sets = p.influences.sets,
                      .joints = p.influences.joints,
                      .weights = p.influences.weights,
                      .out_positions = std::span<Vec3>(positions).subspan(at, n),
                      .out_normals = with_normals ? std::span<Vec3>(*normals).subspan(at, n) : std::span<Vec3>()};
      if (method_ == SkinningMethod::dqs) skin_dqs(job, dqs_);
      else skin_lbs(job);
      at += n;
    }
  }
  return Status::ok();
}

}  // namespace skelpipe
