#include "skelpipe/model/hierarchy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <vector>

#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::SceneBuilder;

std::size_t at(NodeId id) { return static_cast<std::size_t>(id.value); }

// Nodes stored children before parents, two trees and a lone root:
//   0 "leaf_a" <- 2 "mid" <- 4 "root_a";  1 "leaf_b" <- 2 "mid";  3 "lone";  6 "leaf_c" <- 5
//   "root_b"
struct OutOfOrder {
  Scene scene;
  NodeId leaf_a, leaf_b, mid, lone, root_a, root_b, leaf_c;
};

OutOfOrder out_of_order_scene() {
  SceneBuilder b;
  OutOfOrder s;
  s.leaf_a = b.node("leaf_a");
  s.leaf_b = b.node("leaf_b");
  s.mid = b.node("mid");
  s.lone = b.node("lone");
  s.root_a = b.node("root_a");
  s.root_b = b.node("root_b");
  s.leaf_c = b.node("leaf_c");
  b.attach(s.mid, s.root_a);
  b.attach(s.leaf_a, s.mid);
  b.attach(s.leaf_b, s.mid);
  b.attach(s.leaf_c, s.root_b);
  s.scene = b.build();
  return s;
}

// A chain of `n` nodes where node i + 1 is the child of node i.
Scene chain(std::size_t n) {
  Scene scene;
  scene.nodes.resize(n);
  for (std::size_t i = 1; i < n; ++i) {
    scene.nodes[i].parent = NodeId(static_cast<std::int32_t>(i - 1));
    scene.nodes[i - 1].children.push_back(NodeId(static_cast<std::int32_t>(i)));
  }
  return scene;
}

TEST(TopologicalOrder, ListsParentsBeforeChildrenWhenNodesAreStoredOutOfOrder) {
  OutOfOrder s = out_of_order_scene();
  std::vector<NodeId> order = topological_order(s.scene);
  ASSERT_EQ(order.size(), s.scene.nodes.size());
  std::vector<int> position(s.scene.nodes.size(), -1);
  for (std::size_t i = 0; i < order.size(); ++i) {
    ASSERT_TRUE(order[i].valid());
    ASSERT_EQ(position[at(order[i])], -1) << "node " << order[i].value << " listed twice";
    position[at(order[i])] = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < s.scene.nodes.size(); ++i) {
    NodeId parent = s.scene.nodes[i].parent;
    if (parent.valid()) {
      EXPECT_LT(position[at(parent)], position[i]) << "node " << i << " before its parent";
    }
  }
}

TEST(TopologicalOrder, VisitsRootsInIndexOrder) {
  OutOfOrder s = out_of_order_scene();
  std::vector<NodeId> order = topological_order(s.scene);
  std::vector<NodeId> roots;
  for (NodeId id : order)
    if (!s.scene.node(id).parent.valid()) roots.push_back(id);
  EXPECT_EQ(roots, (std::vector<NodeId>{s.lone, s.root_a, s.root_b}));
  // Each root comes before the nodes of its tree; the first node listed is the first root.
  EXPECT_EQ(order.front(), s.lone);
}

TEST(TopologicalOrder, IsEmptyForAnEmptyScene) { EXPECT_TRUE(topological_order(Scene{}).empty()); }

TEST(NodeDepths, CountsAncestors) {
  OutOfOrder s = out_of_order_scene();
  std::vector<int> depth = node_depths(s.scene);
  ASSERT_EQ(depth.size(), 7u);
  EXPECT_EQ(depth[at(s.root_a)], 0);
  EXPECT_EQ(depth[at(s.mid)], 1);
  EXPECT_EQ(depth[at(s.leaf_a)], 2);
  EXPECT_EQ(depth[at(s.leaf_b)], 2);
  EXPECT_EQ(depth[at(s.lone)], 0);
  EXPECT_EQ(depth[at(s.root_b)], 0);
  EXPECT_EQ(depth[at(s.leaf_c)], 1);
}

TEST(IsAncestorOrSelf, IsTrueForSelfParentAndGrandparent) {
  OutOfOrder s = out_of_order_scene();
  EXPECT_TRUE(is_ancestor_or_self(s.scene, s.leaf_a, s.leaf_a));
  EXPECT_TRUE(is_ancestor_or_self(s.scene, s.mid, s.leaf_a));
  EXPECT_TRUE(is_ancestor_or_self(s.scene, s.root_a, s.leaf_a));
  EXPECT_TRUE(is_ancestor_or_self(s.scene, s.root_a, s.root_a));
}

TEST(IsAncestorOrSelf, IsFalseForDescendantsSiblingsAndOtherTrees) {
  OutOfOrder s = out_of_order_scene();
  EXPECT_FALSE(is_ancestor_or_self(s.scene, s.leaf_a, s.mid));     // a descendant
  EXPECT_FALSE(is_ancestor_or_self(s.scene, s.leaf_b, s.leaf_a));  // a sibling
  EXPECT_FALSE(is_ancestor_or_self(s.scene, s.root_b, s.leaf_a));  // another tree
  EXPECT_FALSE(is_ancestor_or_self(s.scene, s.lone, s.leaf_c));
}

TEST(IsAncestorOrSelf, TerminatesOnAHandBuiltCycle) {
  Scene scene;
  scene.nodes.resize(3);
  scene.nodes[0].parent = NodeId(1);
  scene.nodes[1].parent = NodeId(0);
  EXPECT_FALSE(is_ancestor_or_self(scene, NodeId(2), NodeId(0)));
  EXPECT_TRUE(is_ancestor_or_self(scene, NodeId(1), NodeId(0)));
}

TEST(Hierarchy, HandlesAChain100000DeepWithoutRecursion) {
  constexpr std::size_t kDepth = 100000;
  Scene scene = chain(kDepth);
  std::vector<NodeId> order = topological_order(scene);
  ASSERT_EQ(order.size(), kDepth);
  for (std::size_t i = 0; i < kDepth; ++i) ASSERT_EQ(order[i].value, static_cast<int>(i));
  std::vector<int> depth = node_depths(scene);
  ASSERT_EQ(depth.size(), kDepth);
  for (std::size_t i = 0; i < kDepth; ++i) ASSERT_EQ(depth[i], static_cast<int>(i));
  const NodeId leaf(static_cast<std::int32_t>(kDepth - 1));
  EXPECT_TRUE(is_ancestor_or_self(scene, NodeId(0), leaf));
  EXPECT_FALSE(is_ancestor_or_self(scene, leaf, NodeId(0)));
}

TEST(Hierarchy, HandlesAStar100000WideWithoutRecursion) {
  constexpr std::size_t kWidth = 100000;
  Scene scene;
  scene.nodes.resize(kWidth + 1);
  for (std::size_t i = 1; i <= kWidth; ++i) {
    scene.nodes[i].parent = NodeId(0);
    scene.nodes[0].children.push_back(NodeId(static_cast<std::int32_t>(i)));
  }
  std::vector<int> depth = node_depths(scene);
  EXPECT_EQ(depth[0], 0);
  EXPECT_TRUE(std::all_of(depth.begin() + 1, depth.end(), [](int d) { return d == 1; }));
}

}  // namespace
}  // namespace skelpipe
