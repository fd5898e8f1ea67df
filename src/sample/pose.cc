#include "skelpipe/sample/pose.h"

#include <algorithm>
#include <array>
#include <limits>

#include "skelpipe/math/transform.h"
#include "skelpipe/model/hierarchy.h"
#include "skelpipe/sample/sampler.h"

namespace skelpipe {

PoseSampler::PoseSampler(const Scene& scene, const Animation* animation)
    : scene_(scene), animation_(animation), order_(topological_order(scene)) {
  use_matrix_.resize(scene.nodes.size());
  for (std::size_t i = 0; i < scene.nodes.size(); ++i)
    use_matrix_[i] = scene.nodes[i].matrix.has_value();
  if (animation_) {
    for (const Channel& c : animation_->channels)
      if (c.path != Path::weights) use_matrix_[static_cast<std::size_t>(c.node.value)] = false;
    hints_.assign(animation_->channels.size(), 0);
  }
}

void PoseSampler::sample(double t, Pose& pose) {
  const std::size_t n = scene_.nodes.size();
  pose.translation.resize(n);
  pose.rotation.resize(n);
  pose.scale.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Node& node = scene_.nodes[i];
    pose.translation[i] = node.translation;
    pose.rotation[i] = node.rotation;
    pose.scale[i] = node.scale;
  }
  if (!animation_) return;
  std::array<double, 4> v{};
  for (std::size_t ci = 0; ci < animation_->channels.size(); ++ci) {
    const Channel& c = animation_->channels[ci];
    if (c.path == Path::weights) continue;
    const Sampler& s = animation_->samplers[static_cast<std::size_t>(c.sampler)];
    const auto node = static_cast<std::size_t>(c.node.value);
    evaluate(s, c.path == Path::rotation, t, v, &hints_[ci]);
    switch (c.path) {
      case Path::translation: pose.translation[node] = Vec3(v[0], v[1], v[2]); break;
      case Path::rotation: pose.rotation[node] = Quat::xyzw(v[0], v[1], v[2], v[3]); break;
      case Path::scale: pose.scale[node] = Vec3(v[0], v[1], v[2]); break;
      case Path::weights: break;
    }
  }
}

void PoseSampler::world_transforms(const Pose& pose, std::vector<Mat4>& world) const {
  world.resize(scene_.nodes.size());
  for (NodeId id : order_) {
    const auto i = static_cast<std::size_t>(id.value);
    const Node& node = scene_.nodes[i];
    Mat4 local = use_matrix_[i] ? *node.matrix
                                : compose_trs(pose.translation[i], pose.rotation[i], pose.scale[i]);
    world[i] = node.parent.valid() ? world[static_cast<std::size_t>(node.parent.value)] * local : local;
  }
}

void PoseSampler::world_rotations(const Pose& pose, std::vector<Quat>& world) const {
  world.resize(scene_.nodes.size());
  for (NodeId id : order_) {
    const auto i = static_cast<std::size_t>(id.value);
    const Node& node = scene_.nodes[i];
    world[i] = node.parent.valid() ? world[static_cast<std::size_t>(node.parent.value)] * pose.rotation[i]
                                   : pose.rotation[i];
  }
}

double skeleton_height(const Scene& scene) {
  PoseSampler rest(scene, nullptr);
  Pose pose;
  rest.sample(0.0, pose);
  std::vector<Mat4> world;
  rest.world_transforms(pose, world);
  Vec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  bool any = false;
  for (NodeId j : joint_nodes(scene)) {
    const Vec3 p(world[static_cast<std::size_t>(j.value)][3]);
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
    any = true;
  }
  if (!any) return 1.0;
  // glTF is +Y up: the height is the Y extent. A rig lying flat (or exported Z-up) has next to
  // none; its size is then the box's diagonal, not a sliver of it.
  const double height = hi.y - lo.y;
  const double diagonal = glm::length(hi - lo);
  const double h = height >= kFlatRigFraction * diagonal ? height : diagonal;
  return h > 0 ? h : 1.0;
}

}  // namespace skelpipe
