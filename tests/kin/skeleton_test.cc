#include "skelpipe/kin/skeleton.h"

#include <gtest/gtest.h>

#include "support/math_matchers.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::SceneBuilder;
using testing::trs;

// armature (not a joint) -> hips -> spine -> helper (not a joint) -> head, and a prop below the
// head that is not a joint either. The skin lists its joints out of hierarchy order.
struct Rig {
  Scene scene;
  NodeId armature, hips, spine, helper, head, prop;
};
Rig make_rig() {
  SceneBuilder b;
  Rig r;
  r.armature = b.node("Armature", NodeId(), trs(Vec3(0.0), Quat(), Vec3(0.01)));
  r.hips = b.node("Hips", r.armature, trs(Vec3(0, 100, 0)));
  r.spine = b.node("Spine", r.hips, trs(Vec3(0, 20, 0), testing::quat_about_z_deg(90)));
  r.helper = b.node("helper", r.spine, trs(Vec3(0, 10, 0)));
  r.head = b.node("Head", r.helper, trs(Vec3(0, 5, 0)));
  r.prop = b.node("prop", r.head, trs(Vec3(1, 0, 0)));
  b.skin_at_rest("body", {r.spine, r.head, r.hips});
  r.scene = b.build();
  return r;
}

TEST(Skeleton, ParentsAreTheNearestJointAboveInSkinOrder) {
  const Rig r = make_rig();
  const auto k = make_skeleton(r.scene, 0);
  ASSERT_TRUE(k) << k.error().message();
  ASSERT_EQ(k->size(), 3u);
  EXPECT_EQ(k->nodes, (std::vector<NodeId>{r.spine, r.head, r.hips}));
  EXPECT_EQ(k->names, (std::vector<std::string>{"Spine", "Head", "Hips"}));
  // spine's parent is hips (joint 2), head's is spine (joint 0) through the helper, hips is a
  // root of the skeleton although the armature is above it.
  EXPECT_EQ(k->parent, (std::vector<int>{2, 0, -1}));
  EXPECT_EQ(k->parent_is_direct, (std::vector<bool>{true, false, false}));
  EXPECT_EQ(k->order, (std::vector<int>{2, 0, 1}));
}

TEST(Skeleton, RestPoseIsTheNodesOwnTrsAndTheirWorldTransforms) {
  const Rig r = make_rig();
  const auto k = make_skeleton(r.scene, 0);
  ASSERT_TRUE(k);
  EXPECT_VEC3_NEAR(k->rest_local[0].translation, Vec3(0, 20, 0), 0.0);
  EXPECT_QUAT_NEAR(k->rest_local[0].rotation, testing::quat_about_z_deg(90), 0.0);
  // Head in the world, by hand: armature scale 0.01, hips up 100 -> (0, 1, 0); spine up 20 more
  // -> (0, 1.2, 0), turned 90 deg about z so its +y is world -x; helper 10 and head 5 along it.
  EXPECT_VEC3_NEAR(Vec3(k->rest_world[1][3]), Vec3(-0.15, 1.2, 0), 1e-15);
  EXPECT_VEC3_NEAR(Vec3(k->rest_world[2][3]), Vec3(0, 1, 0), 1e-15);
}

TEST(Skeleton, RefusesJointsListedTwiceOrMissing) {
  Rig r = make_rig();
  r.scene.skins[0].joints.push_back(r.spine);
  auto twice = make_skeleton(r.scene, 0);
  ASSERT_FALSE(twice);
  EXPECT_EQ(twice.error().message(), "skins[0].joints[3]: node 2 is listed twice (also joints[0])");
  r.scene.skins[0].joints.back() = NodeId(42);
  auto missing = make_skeleton(r.scene, 0);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().message(), "skins[0].joints[3]: node 42 does not exist (6 nodes)");
  EXPECT_FALSE(make_skeleton(r.scene, 1));
}

}  // namespace
}  // namespace skelpipe
