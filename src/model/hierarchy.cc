#include "skelpipe/model/hierarchy.h"

namespace skelpipe {

std::vector<NodeId> topological_order(const Scene& scene) {
  std::vector<NodeId> order;
  order.reserve(scene.nodes.size());
  // Breadth-first from every root: a node is appended after its parent, and order itself is the
  // queue, so no recursion and no second container.
  for (std::size_t i = 0; i < scene.nodes.size(); ++i) {
    if (scene.nodes[i].parent.valid()) continue;
    std::size_t head = order.size();
    order.push_back(NodeId(static_cast<std::int32_t>(i)));
    for (; head < order.size(); ++head)
      for (NodeId child : scene.node(order[head]).children) order.push_back(child);
  }
  return order;
}

std::vector<int> node_depths(const Scene& scene) {
  std::vector<int> depth(scene.nodes.size(), 0);
  for (NodeId id : topological_order(scene)) {
    NodeId parent = scene.node(id).parent;
    if (parent.valid()) depth[static_cast<std::size_t>(id.value)] =
        depth[static_cast<std::size_t>(parent.value)] + 1;
  }
  return depth;
}

bool is_ancestor_or_self(const Scene& scene, NodeId ancestor, NodeId node) {
  // Bounded by the node count even if a caller built a cyclic scene by hand.
  for (std::size_t steps = 0; node.valid() && steps <= scene.nodes.size(); ++steps) {
    if (node == ancestor) return true;
    node = scene.node(node).parent;
  }
  return false;
}

std::vector<NodeId> joint_nodes(const Scene& scene) {
  std::vector<NodeId> out;
  std::vector<bool> seen(scene.nodes.size(), false);
  for (const Skin& skin : scene.skins)
    for (NodeId j : skin.joints)
      if (j.valid() && static_cast<std::size_t>(j.value) < seen.size() &&
          !seen[static_cast<std::size_t>(j.value)]) {
        seen[static_cast<std::size_t>(j.value)] = true;
        out.push_back(j);
      }
  return out;
}

}  // namespace skelpipe
