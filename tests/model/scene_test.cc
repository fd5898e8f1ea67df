#include "skelpipe/model/scene.h"

#include <gtest/gtest.h>

#include <vector>

#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::cubic;
using testing::linear;
using testing::step;

Animation animation_of(std::vector<Sampler> samplers) {
  Animation a;
  a.samplers = std::move(samplers);
  return a;
}

TEST(Animation, StartAndEndAreTheExtremeKeysOverAllSamplers) {
  Animation a = animation_of({linear({0.5, 1.0, 3.0}, {0, 0, 0}, 1), step({0.25, 2.0}, {0, 0}, 1),
                              linear({1.0, 3.5}, {0, 0}, 1)});
  EXPECT_EQ(a.start_time(), 0.25);
  EXPECT_EQ(a.end_time(), 3.5);
}

TEST(Animation, StartAndEndAreZeroWithoutKeys) {
  EXPECT_EQ(Animation{}.start_time(), 0.0);
  EXPECT_EQ(Animation{}.end_time(), 0.0);
  Animation empty_sampler = animation_of({linear({}, {}, 3)});
  EXPECT_EQ(empty_sampler.start_time(), 0.0);
  EXPECT_EQ(empty_sampler.end_time(), 0.0);
}

TEST(Animation, StartAndEndIgnoreSamplersWithoutKeys) {
  Animation a = animation_of({linear({}, {}, 3), linear({-1.0, 4.0}, {0, 0}, 1)});
  EXPECT_EQ(a.start_time(), -1.0);
  EXPECT_EQ(a.end_time(), 4.0);
}

TEST(Animation, StartIsNotClampedToZero) {
  Animation a = animation_of({step({0.2, 0.35}, {0, 0}, 1)});
  EXPECT_EQ(a.start_time(), 0.2);
  EXPECT_EQ(a.end_time(), 0.35);
}

TEST(Animation, DurationIsTheLastKeyTimeNotEndMinusStart) {
  // Keys from frame 1 at 30 fps: the clip still plays from t = 0 (glTF timeline).
  Animation a = animation_of({linear({1.0 / 30, 1.0, 101.0 / 30}, {0, 0, 0}, 1)});
  EXPECT_EQ(a.duration(), 101.0 / 30);
  EXPECT_EQ(Animation{}.duration(), 0.0);
}

TEST(Animation, KeyTimesAreSortedAndUnique) {
  Animation a =
      animation_of({linear({0.5, 1.0, 3.0}, {0, 0, 0}, 1), step({0.25, 1.0, 2.0}, {0, 0, 0}, 1),
                    linear({}, {}, 1), linear({0.5, 3.0}, {0, 0}, 1)});
  EXPECT_EQ(a.key_times(), (std::vector<double>{0.25, 0.5, 1.0, 2.0, 3.0}));
  EXPECT_TRUE(Animation{}.key_times().empty());
}

TEST(Sampler, StrideIsComponentsForLinearAndStep) {
  EXPECT_EQ(linear({0, 1}, std::vector<double>(8), 4).stride(), 4u);
  EXPECT_EQ(step({0, 1}, std::vector<double>(6), 3).stride(), 3u);
}

TEST(Sampler, ValueOfACubicSplineKeySkipsItsInTangent) {
  // Per key: in-tangent, value, out-tangent (glTF 2.0, Appendix C), 3 components each.
  Sampler s = cubic({0.0, 1.0, 2.0}, {10, 11, 12, 20, 21, 22, 30, 31, 32,   // key 0
                                      40, 41, 42, 50, 51, 52, 60, 61, 62,   // key 1
                                      70, 71, 72, 80, 81, 82, 90, 91, 92},  // key 2
                    3);
  EXPECT_EQ(s.key_count(), 3u);
  EXPECT_EQ(s.stride(), 9u);
  for (std::size_t k = 0; k < 3; ++k) {
    std::span<const double> v = s.value(k);
    ASSERT_EQ(v.size(), 3u);
    const double base = 20.0 + 30.0 * static_cast<double>(k);
    EXPECT_EQ(v[0], base);
    EXPECT_EQ(v[1], base + 1);
    EXPECT_EQ(v[2], base + 2);
  }
}

TEST(Sampler, ValueOfACubicSplineRotationKeyHasFourComponents) {
  std::vector<double> values;
  for (int k = 0; k < 2; ++k)
    for (int part = 0; part < 3; ++part)
      for (int c = 0; c < 4; ++c) values.push_back(100 * k + 10 * part + c);
  Sampler s = cubic({0.0, 1.0}, values, 4);
  std::span<const double> v1 = s.value(1);
  ASSERT_EQ(v1.size(), 4u);
  EXPECT_EQ(v1[0], 110);
  EXPECT_EQ(v1[3], 113);
}

TEST(Sampler, ValueOfALinearKeyIsItsOwnGroup) {
  Sampler s = linear({0.0, 1.0}, {1, 2, 3, 4, 5, 6}, 3);
  EXPECT_EQ(s.key_count(), 2u);
  std::span<const double> v = s.value(1);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0], 4);
  EXPECT_EQ(v[2], 6);
}

TEST(ComponentsOf, FollowsThePathAndTheMorphTargetCount) {
  Node n;
  n.morph_target_count = 5;
  EXPECT_EQ(components_of(Path::translation, n), 3);
  EXPECT_EQ(components_of(Path::scale, n), 3);
  EXPECT_EQ(components_of(Path::rotation, n), 4);
  EXPECT_EQ(components_of(Path::weights, n), 5);
  EXPECT_EQ(components_of(Path::weights, Node{}), 0);
}

TEST(ToString, SpellsPathsAndInterpolationsAsGltf) {
  EXPECT_EQ(to_string(Path::translation), "translation");
  EXPECT_EQ(to_string(Path::rotation), "rotation");
  EXPECT_EQ(to_string(Path::scale), "scale");
  EXPECT_EQ(to_string(Path::weights), "weights");
  EXPECT_EQ(to_string(Interpolation::step), "STEP");
  EXPECT_EQ(to_string(Interpolation::linear), "LINEAR");
  EXPECT_EQ(to_string(Interpolation::cubic_spline), "CUBICSPLINE");
}

TEST(Skin, JointNodeMapsAJointIdToItsNode) {
  Skin skin;
  skin.joints = {NodeId(4), NodeId(1), NodeId(7)};
  EXPECT_EQ(skin.joint_node(JointId(0)), NodeId(4));
  EXPECT_EQ(skin.joint_node(JointId(2)), NodeId(7));
}

TEST(SceneBuilder, ThreeJointsHasTheDocumentedShape) {
  testing::ThreeJoints t = testing::three_joints();
  ASSERT_EQ(t.scene.nodes.size(), 4u);
  EXPECT_EQ(t.scene.node(t.tip).parent, t.mid);
  EXPECT_EQ(t.scene.node(t.mid).parent, t.root);
  EXPECT_FALSE(t.scene.node(t.root).parent.valid());
  EXPECT_FALSE(t.scene.node(t.prop).parent.valid());
  ASSERT_EQ(t.scene.scenes.size(), 1u);
  EXPECT_EQ(t.scene.scenes[0], (std::vector<NodeId>{t.root, t.prop}));
  ASSERT_EQ(t.scene.animations.size(), 1u);
  const Animation& a = t.scene.animations[0];
  EXPECT_EQ(a.key_times(), (std::vector<double>{0.0, 0.5, 1.5, 2.0}));
  EXPECT_EQ(a.channels.size(), 3u);
  for (const Sampler& s : a.samplers) EXPECT_EQ(s.values.size(), s.key_count() * s.stride());
}

}  // namespace
}  // namespace skelpipe
