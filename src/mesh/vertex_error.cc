// The skinned-vertex error and its bound from the joint error (mesh/vertex_error.h).
#include "skelpipe/mesh/vertex_error.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace skelpipe {
namespace {

// Times sampled per sample_clip call: two blocks of frames x joints x 128 bytes, whatever the
// clip's length.
constexpr std::size_t kTimesPerBlock = 256;

}  // namespace

Result<VertexError> measure_vertex_error(MeshPoser& poser, const Animation* reference, const Animation* candidate,
                                         std::span<const double> times) {
  VertexError out;
  const std::size_t V = poser.vertex_count();
  out.vertex_max_m.assign(V, 0.0);
  out.time_max_m.assign(times.size(), 0.0);
  ClipFrames ref, cand;
  std::vector<Vec3> a, b;
  double sum = 0;
  const ClipFrameParts parts{.world_matrices = true, .world_rotations = false};
  for (std::size_t begin = 0; begin < times.size(); begin += kTimesPerBlock) {
    const std::span<const double> block = times.subspan(begin, std::min(kTimesPerBlock, times.size() - begin));
    sample_clip(poser.scene(), reference, block, poser.nodes(), ref, parts);
    sample_clip(poser.scene(), candidate, block, poser.nodes(), cand, parts);
    for (std::size_t f = 0; f < block.size(); ++f) {
      if (Status s = poser.pose(ref, f, a); !s) return s.error().at("before");
      if (Status s = poser.pose(cand, f, b); !s) return s.error().at("after");
      for (std::size_t v = 0; v < V; ++v) {
        const double d = glm::length(a[v] - b[v]);
        sum += d;
        out.vertex_max_m[v] = std::max(out.vertex_max_m[v], d);
        out.time_max_m[begin + f] = std::max(out.time_max_m[begin + f], d);
        if (d > out.max_m) {
          out.max_m = d;
          out.worst_vertex = v;
          out.worst_time_s = block[f];
        }
      }
    }
  }
  out.samples = times.size() * V;
  out.mean_m = out.samples ? sum / static_cast<double>(out.samples) : 0;
  if (V > 0) {
    const SkinnedMesh& m = poser.meshes()[poser.vertex_mesh()[out.worst_vertex]];
    out.worst_joint = poser.scene().skins[static_cast<std::size_t>(m.skin)].joints[poser.vertex_joint()[out.worst_vertex]];
  }
  return out;
}

std::vector<double> vertex_error_bound(const MeshPoser& poser, std::span<const double> joint_error_m, double shell_m) {
  const Scene& scene = poser.scene();
  // The unit axes of the bound are those of each joint's rest world matrix: its column lengths
  // turn a point of the joint's frame into lengths along them.
  ClipFrames rest;
  sample_clip(scene, nullptr, std::vector<double>{0.0}, poser.nodes(), rest,
              {.world_matrices = true, .world_rotations = false});
  std::vector<double> out;
  out.reserve(poser.vertex_count());
  for (const SkinnedMesh& mesh : poser.meshes()) {
    const Skin& skin = scene.skins[static_cast<std::size_t>(mesh.skin)];
    // Each skin joint's slot in rest: the poser samples nodes() in its own order.
    std::vector<std::size_t> slot(skin.joints.size());
    for (std::size_t j = 0; j < skin.joints.size(); ++j)
      slot[j] = static_cast<std::size_t>(
          std::find(poser.nodes().begin(), poser.nodes().end(), skin.joints[j]) - poser.nodes().begin());
    for (const MeshPrimitive& p : mesh.primitives) {
      const std::size_t per = p.influences.per_vertex();
      for (std::size_t v = 0; v < p.vertex_count(); ++v) {
        double bound = 0;
        for (std::size_t k = v * per; k < (v + 1) * per; ++k) {
          const double w = p.influences.weights[k];
          if (w == 0) continue;
          const std::size_t j = p.influences.joints[k];
          const auto node = static_cast<std::size_t>(skin.joints[j].value);
          const double e = node < joint_error_m.size() && !std::isnan(joint_error_m[node]) ? joint_error_m[node] : 0;
          const Mat4& world = rest.model_T_node[slot[j]];
          const Vec4 l = skin.inverse_bind_matrices[j] * Vec4(p.positions[v], 1.0);
          double sum = 0, sum_abs = 0;
          for (int c = 0; c < 3; ++c) {
            const double along = l[c] * glm::length(Vec3(world[c])) / shell_m;
            sum += along;
            sum_abs += std::abs(along);
          }
          bound += std::abs(w) * (std::abs(1 - sum) + sum_abs) * e;
        }
        out.push_back(bound);
      }
    }
  }
  return out;
}

}  // namespace skelpipe
