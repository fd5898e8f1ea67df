#include "skelpipe/kin/skeleton.h"

#include "skelpipe/model/hierarchy.h"
#include "skelpipe/sample/pose.h"

namespace skelpipe {

Result<Skeleton> make_skeleton(const Scene& scene, int skin) {
  if (skin < 0 || static_cast<std::size_t>(skin) >= scene.skins.size())
    return fail("skin ", skin, " does not exist (", scene.skins.size(), " skins)");
  const Skin& s = scene.skins[static_cast<std::size_t>(skin)];
  const std::size_t n = scene.nodes.size();
  Skeleton k;
  k.skin = skin;
  k.nodes = s.joints;
  std::vector<int> joint_of(n, -1);  // node -> joint index
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    const NodeId id = s.joints[j];
    if (!id.valid() || static_cast<std::size_t>(id.value) >= n)
      return fail("skins[", skin, "].joints[", j, "]: node ", id.value, " does not exist (", n, " nodes)");
    int& slot = joint_of[static_cast<std::size_t>(id.value)];
    if (slot >= 0)
      return fail("skins[", skin, "].joints[", j, "]: node ", id.value, " is listed twice (also joints[",
                  slot, "])");
    slot = static_cast<int>(j);
  }
  const std::size_t joints = s.joints.size();
  k.names.resize(joints);
  k.parent.assign(joints, -1);
  k.parent_is_direct.assign(joints, false);
  k.rest_local.resize(joints);
  k.order.reserve(joints);
  // One pass, parents first: the nearest joint strictly above each node, from its parent's.
  std::vector<int> above(n, -1);
  for (NodeId id : topological_order(scene)) {
    const auto i = static_cast<std::size_t>(id.value);
    const Node& node = scene.nodes[i];
    if (node.parent.valid()) {
      const auto p = static_cast<std::size_t>(node.parent.value);
      above[i] = joint_of[p] >= 0 ? joint_of[p] : above[p];
    }
    const int j = joint_of[i];
    if (j < 0) continue;
    const auto ju = static_cast<std::size_t>(j);
    k.order.push_back(j);
    k.parent[ju] = above[i];
    k.parent_is_direct[ju] = above[i] >= 0 && joint_of[static_cast<std::size_t>(node.parent.value)] == above[i];
    k.names[ju] = node.name;
    k.rest_local[ju] = Trs{node.translation, node.rotation, node.scale};
  }
  if (k.order.size() != joints)  // a joint on a loop of parents: topological_order() skips it
    return fail("skins[", skin, "]: ", joints - k.order.size(), " joints do not descend from a root node");
  PoseSampler rest(scene, nullptr);
  Pose pose;
  rest.sample(0.0, pose);
  std::vector<Mat4> world;
  rest.world_transforms(pose, world);
  std::vector<Quat> world_rotation;
  rest.world_rotations(pose, world_rotation);
  k.rest_world.resize(joints);
  k.rest_world_rotation.resize(joints);
  for (std::size_t j = 0; j < joints; ++j) {
    const auto node = static_cast<std::size_t>(k.nodes[j].value);
    k.rest_world[j] = world[node];
    k.rest_world_rotation[j] = world_rotation[node];
  }
  return k;
}

}  // namespace skelpipe
