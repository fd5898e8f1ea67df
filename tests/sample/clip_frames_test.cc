#include "skelpipe/sample/clip_frames.h"

#include <gtest/gtest.h>

#include "support/math_matchers.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::SceneBuilder;
using testing::trs;

// root (at (0, 1, 0), turning about z from 0 to 90 deg over 1 s) -> arm (1 along x, translated
// by the clip from x = 1 to x = 2) -> hand (0.5 along x, not animated), and an unrelated node.
struct Arm {
  Scene scene;
  NodeId root, arm, hand, other;
};
Arm make_arm() {
  SceneBuilder b;
  Arm r;
  r.root = b.node("root", NodeId(), trs(Vec3(0, 1, 0)));
  r.arm = b.node("arm", r.root, trs(Vec3(1, 0, 0)));
  r.hand = b.node("hand", r.arm, trs(Vec3(0.5, 0, 0)));
  r.other = b.node("other", NodeId(), trs(Vec3(5, 5, 5)));
  Animation& a = b.animation("wave");
  b.channel(a, r.root, Path::rotation,
            testing::linear({0, 1}, testing::quat_values({Quat(), testing::quat_about_z_deg(90)}), 4));
  b.channel(a, r.arm, Path::translation,
            testing::linear({0, 1}, testing::vec3_values({Vec3(1, 0, 0), Vec3(2, 0, 0)}), 3));
  r.scene = b.build();
  return r;
}

TEST(ClipFrames, LocalAndWorldValuesPerFrameAndNode) {
  const Arm r = make_arm();
  const std::vector<double> times = {0.0, 1.0, 0.5};
  const std::vector<NodeId> nodes = {r.hand, r.root, r.other};
  ClipFrames f;
  sample_clip(r.scene, &r.scene.animations[0], times, nodes, f);
  ASSERT_EQ(f.frames(), 3u);
  ASSERT_EQ(f.nodes(), 3u);
  EXPECT_EQ(f.node_ids, nodes);
  EXPECT_EQ(f.times, times);
  // t = 0: no turn, arm at x = 1: hand at (1.5, 1, 0).
  EXPECT_VEC3_NEAR(f.world_position[f.at(0, 0)], Vec3(1.5, 1, 0), 1e-15);
  // t = 1: turned 90 deg, arm at x = 2: hand at (0, 1 + 2.5, 0).
  EXPECT_VEC3_NEAR(f.world_position[f.at(1, 0)], Vec3(0, 3.5, 0), 1e-15);
  EXPECT_ROT_NEAR(f.world_rotation[f.at(1, 0)], testing::quat_about_z_deg(90), 1e-15);
  // t = 0.5: half way, slerp: 45 deg; arm at 1.5, hand at 2 along the turned x.
  const double c = std::sqrt(0.5);
  EXPECT_VEC3_NEAR(f.world_position[f.at(2, 0)], Vec3(2 * c, 1 + 2 * c, 0), 1e-15);
  EXPECT_ROT_NEAR(f.rotation[f.at(2, 1)], testing::quat_about_z_deg(45), 1e-15);
  // Local values: the hand is not animated (rest), the unrelated node neither.
  EXPECT_VEC3_NEAR(f.translation[f.at(2, 0)], Vec3(0.5, 0, 0), 0.0);
  EXPECT_VEC3_NEAR(f.world_position[f.at(1, 2)], Vec3(5, 5, 5), 0.0);
  EXPECT_MAT4_NEAR(f.model_T_node[f.at(1, 2)], compose_trs(Vec3(5, 5, 5), Quat(), Vec3(1.0)), 0.0);
}

TEST(ClipFrames, RestPoseWithoutAnimationAndOptionalParts) {
  const Arm r = make_arm();
  const std::vector<double> times = {0.25};
  const std::vector<NodeId> nodes = {r.hand};
  ClipFrames f;
  sample_clip(r.scene, nullptr, times, nodes, f,
              ClipFrameParts{.world_matrices = false, .world_rotations = false});
  EXPECT_VEC3_NEAR(f.world_position[0], Vec3(1.5, 1, 0), 0.0);
  EXPECT_TRUE(f.model_T_node.empty());
  EXPECT_TRUE(f.world_rotation.empty());
}

// A second call of the same shape reuses the arrays (no reallocation): loops over many clips
// keep one ClipFrames.
TEST(ClipFrames, RefillReusesTheArrays) {
  const Arm r = make_arm();
  const std::vector<double> times = {0.0, 0.5, 1.0};
  const std::vector<NodeId> nodes = {r.root, r.hand};
  ClipFrames f;
  sample_clip(r.scene, &r.scene.animations[0], times, nodes, f);
  const Vec3* positions = f.world_position.data();
  const Mat4* matrices = f.model_T_node.data();
  const Vec3 hand_at_end = f.world_position[f.at(2, 1)];
  sample_clip(r.scene, &r.scene.animations[0], times, nodes, f);
  EXPECT_EQ(f.world_position.data(), positions);
  EXPECT_EQ(f.model_T_node.data(), matrices);
  EXPECT_VEC3_NEAR(f.world_position[f.at(2, 1)], hand_at_end, 0.0);
}

}  // namespace
}  // namespace skelpipe
