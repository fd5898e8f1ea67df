#include "skelpipe/sample/clip_frames.h"

#include "skelpipe/error.h"

namespace skelpipe {

void sample_clip(const Scene& scene, const Animation* animation, std::span<const double> times,
                 std::span<const NodeId> nodes, ClipFrames& out, ClipFrameParts parts) {
  const std::size_t count = times.size() * nodes.size();
  out.times.assign(times.begin(), times.end());
  out.node_ids.assign(nodes.begin(), nodes.end());
  out.translation.resize(count);
  out.rotation.resize(count);
  out.scale.resize(count);
  out.world_position.resize(count);
  out.model_T_node.resize(parts.world_matrices ? count : 0);
  out.world_rotation.resize(parts.world_rotations ? count : 0);
  for ([[maybe_unused]] NodeId id : nodes)
    SKELPIPE_ASSERT(id.valid() && static_cast<std::size_t>(id.value) < scene.nodes.size(),
                    "sample_clip: a node outside the scene");

  PoseSampler sampler(scene, animation);
  Pose pose;
  std::vector<Mat4> world;
  std::vector<Quat> world_rot;
  for (std::size_t f = 0; f < times.size(); ++f) {
    sampler.sample(times[f], pose);
    sampler.world_transforms(pose, world);
    if (parts.world_rotations) sampler.world_rotations(pose, world_rot);
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const auto n = static_cast<std::size_t>(nodes[k].value);
      const std::size_t e = out.at(f, k);
      out.translation[e] = pose.translation[n];
      out.rotation[e] = pose.rotation[n];
      out.scale[e] = pose.scale[n];
      out.world_position[e] = Vec3(world[n][3]);
      if (parts.world_matrices) out.model_T_node[e] = world[n];
      if (parts.world_rotations) out.world_rotation[e] = world_rot[n];
    }
  }
}

}  // namespace skelpipe
