// Queries over the node hierarchy. All iterative: a file may nest nodes 100,000 deep.
#pragma once

#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/model/scene.h"

namespace skelpipe {

// Every node once, parents before children, roots in index order. The scene must be a forest
// (io/ rejects cycles and nodes with two parents when reading).
std::vector<NodeId> topological_order(const Scene& scene);

// Number of ancestors of each node (0 for roots), indexed by NodeId.
std::vector<int> node_depths(const Scene& scene);

// Whether `ancestor` is `node` or lies on its path to the root.
bool is_ancestor_or_self(const Scene& scene, NodeId ancestor, NodeId node);

// Every node that is a joint of some skin, once, in the order the skins and their joint lists
// first name it. Joints that are not nodes of the scene are left out (io/ refuses them anyway).
std::vector<NodeId> joint_nodes(const Scene& scene);

}  // namespace skelpipe
