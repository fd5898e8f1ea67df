#include "skelpipe/sample/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "skelpipe/math/transform.h"
#include "skelpipe/sample/error_metric.h"
#include "support/count_allocations.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::linear;
using testing::quat_about_z;
using testing::SceneBuilder;
using testing::three_joints;
using testing::ThreeJoints;
using testing::trs;

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;

std::size_t at(NodeId id) { return static_cast<std::size_t>(id.value); }

void expect_mat_near(const Mat4& got, const Mat4& want, double tol) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(got[c][r], want[c][r], tol) << "column " << c << " row " << r;
}

void expect_vec_near(const Vec3& got, const Vec3& want, double tol) {
  EXPECT_NEAR(got.x, want.x, tol);
  EXPECT_NEAR(got.y, want.y, tol);
  EXPECT_NEAR(got.z, want.z, tol);
}

Vec3 position(const Mat4& m) { return Vec3(m[3]); }

// A matrix from its four columns (column-major, as glTF).
Mat4 columns(const Vec4& c0, const Vec4& c1, const Vec4& c2, const Vec4& c3) {
  Mat4 m;
  m[0] = c0;
  m[1] = c1;
  m[2] = c2;
  m[3] = c3;
  return m;
}

TEST(PoseSampler, WorldTransformsAreProductsAlongTheChain) {
  ThreeJoints t = three_joints();
  PoseSampler sampler(t.scene, nullptr);
  Pose pose;
  sampler.sample(0.0, pose);
  std::vector<Mat4> world;
  sampler.world_transforms(pose, world);
  ASSERT_EQ(world.size(), 4u);
  // root: T(0,1,0). mid: root * T(0,0.5,0) * Rz(90). tip: mid * T(0,0.25,0) * S(2): its x axis
  // is Rz(90) (2, 0, 0) = (0, 2, 0), its y axis (-2, 0, 0), its origin
  // (0, 1.5, 0) + Rz(90) (0, 0.25, 0) = (-0.25, 1.5, 0).
  expect_mat_near(world[at(t.root)],
                  columns({1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 1, 0, 1}), kTol);
  expect_mat_near(world[at(t.mid)],
                  columns({0, 1, 0, 0}, {-1, 0, 0, 0}, {0, 0, 1, 0}, {0, 1.5, 0, 1}), kTol);
  expect_mat_near(world[at(t.tip)],
                  columns({0, 2, 0, 0}, {-2, 0, 0, 0}, {0, 0, 2, 0}, {-0.25, 1.5, 0, 1}), kTol);
  expect_mat_near(world[at(t.prop)],
                  columns({1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {3, 0, 0, 1}), kTol);
}

TEST(PoseSampler, RestPoseWithoutAnimationIsTheNodesOwnTransforms) {
  ThreeJoints t = three_joints();
  PoseSampler sampler(t.scene, nullptr);
  Pose pose;
  for (double time : {0.0, 0.25, 100.0}) {
    sampler.sample(time, pose);
    ASSERT_EQ(pose.translation.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(pose.translation[i], t.scene.nodes[i].translation);
      EXPECT_EQ(pose.rotation[i], t.scene.nodes[i].rotation);
      EXPECT_EQ(pose.scale[i], t.scene.nodes[i].scale);
    }
  }
}

TEST(PoseSampler, ChannelsOverrideTheRestValuesAtTimeT) {
  ThreeJoints t = three_joints();
  PoseSampler sampler(t.scene, &t.scene.animations[0]);
  Pose pose;
  // t = 0.25: halfway through the first segment. root (0,1,0) -> (1,1,0); mid 90 -> 0 degrees;
  // tip scale STEP holds (2,2,2).
  sampler.sample(0.25, pose);
  expect_vec_near(pose.translation[at(t.root)], Vec3(0.5, 1, 0), kTol);
  EXPECT_TRUE(same_rotation(pose.rotation[at(t.mid)], quat_about_z(kPi / 4), 1e-12));
  EXPECT_EQ(pose.scale[at(t.tip)], Vec3(2.0));
  // Paths without a channel keep their rest values.
  EXPECT_EQ(pose.translation[at(t.mid)], Vec3(0, 0.5, 0));
  EXPECT_EQ(pose.rotation[at(t.root)], Quat::identity());
  EXPECT_EQ(pose.translation[at(t.prop)], Vec3(3, 0, 0));

  std::vector<Mat4> world;
  sampler.world_transforms(pose, world);
  const double s = std::sqrt(0.5);
  expect_vec_near(position(world[at(t.mid)]), Vec3(0.5, 1.5, 0), kTol);
  expect_vec_near(position(world[at(t.tip)]), Vec3(0.5 - 0.25 * s, 1.5 + 0.25 * s, 0), kTol);

  // t = 1: halfway through the second segment: root (1,1.5,0), mid -45 degrees, tip scale 1.
  sampler.sample(1.0, pose);
  expect_vec_near(pose.translation[at(t.root)], Vec3(1, 1.5, 0), kTol);
  EXPECT_TRUE(same_rotation(pose.rotation[at(t.mid)], quat_about_z(-kPi / 4), 1e-12));
  EXPECT_EQ(pose.scale[at(t.tip)], Vec3(1.0));
  sampler.world_transforms(pose, world);
  expect_vec_near(position(world[at(t.tip)]), Vec3(1 + 0.25 * s, 2 + 0.25 * s, 0), kTol);
}

TEST(PoseSampler, SamplingBackwardsGivesTheSameAsForwards) {
  ThreeJoints t = three_joints();
  PoseSampler forward(t.scene, &t.scene.animations[0]);
  Pose a, b;
  std::vector<double> times;
  for (int i = 0; i <= 50; ++i) times.push_back(-0.1 + 0.045 * i);
  for (double time : times) forward.sample(time, a);
  for (auto it = times.rbegin(); it != times.rend(); ++it) {
    forward.sample(*it, a);
    PoseSampler once(t.scene, &t.scene.animations[0]);
    once.sample(*it, b);
    for (std::size_t i = 0; i < 4; ++i) {
      ASSERT_EQ(a.translation[i], b.translation[i]) << "t=" << *it;
      ASSERT_EQ(a.rotation[i], b.rotation[i]) << "t=" << *it;
      ASSERT_EQ(a.scale[i], b.scale[i]) << "t=" << *it;
    }
  }
}

TEST(PoseSampler, ANodeGivenAsAMatrixAndNotAnimatedUsesItsMatrix) {
  SceneBuilder b;
  NodeId root = b.node("root", NodeId(), trs(Vec3(0, 1, 0)));
  // A shear (x += 0.5 y) and a translation (1, 0, 0): not a T * R * S, so only the matrix can
  // say what it does.
  const Mat4 shear = columns({1, 0, 0, 0}, {0.5, 1, 0, 0}, {0, 0, 1, 0}, {1, 0, 0, 1});
  NodeId sheared = b.matrix_node("sheared", root, shear);
  NodeId child = b.node("child", sheared, trs(Vec3(0, 1, 0)));
  // An unrelated animation, and a weights channel on the matrix node: neither touches its matrix.
  b.scene().nodes[at(sheared)].morph_target_count = 1;
  Animation& anim = b.animation("other");
  SceneBuilder::channel(anim, root, Path::translation, linear({0, 1}, {0, 1, 0, 0, 1, 0}, 3));
  SceneBuilder::channel(anim, sheared, Path::weights, linear({0, 1}, {0, 1}, 1));
  Scene scene = b.build();

  const std::vector<const Animation*> animations = {nullptr, &scene.animations[0]};
  for (const Animation* a : animations) {
    PoseSampler sampler(scene, a);
    Pose pose;
    sampler.sample(0.5, pose);
    std::vector<Mat4> world;
    sampler.world_transforms(pose, world);
    expect_mat_near(world[at(sheared)],
                    columns({1, 0, 0, 0}, {0.5, 1, 0, 0}, {0, 0, 1, 0}, {1, 1, 0, 1}), kTol);
    // child origin: (0, 1, 0) + shear * (0, 1, 0) + (1, 0, 0) = (1.5, 2, 0).
    expect_vec_near(position(world[at(child)]), Vec3(1.5, 2, 0), kTol);
  }
}

TEST(PoseSampler, AMatrixNodeDrivenByAChannelUsesItsDecompositionWithTheChannel) {
  SceneBuilder b;
  // T(1, 0, 0) * S(2): decomposable; a rotation channel overrides the (identity) rotation part.
  const Mat4 m = columns({2, 0, 0, 0}, {0, 2, 0, 0}, {0, 0, 2, 0}, {1, 0, 0, 1});
  NodeId node = b.matrix_node("driven", NodeId(), m);
  Animation& anim = b.animation("turn");
  const Quat q = quat_about_z(kPi / 2);
  SceneBuilder::channel(anim, node, Path::rotation,
                        linear({0, 1}, {q.x, q.y, q.z, q.w, q.x, q.y, q.z, q.w}, 4));
  Scene scene = b.build();
  PoseSampler sampler(scene, &scene.animations[0]);
  Pose pose;
  sampler.sample(0.5, pose);
  std::vector<Mat4> world;
  sampler.world_transforms(pose, world);
  expect_mat_near(world[0], columns({0, 2, 0, 0}, {-2, 0, 0, 0}, {0, 0, 2, 0}, {1, 0, 0, 1}), kTol);
}

TEST(PoseSampler, WorldRotationsAreProductsOfLocalRotations) {
  SceneBuilder b;
  NodeId a = b.node("a", NodeId(), trs(Vec3(0.0), quat_about_z(0.3)));
  NodeId c = b.node("c", a, trs(Vec3(1, 0, 0), quat_about_z(0.5)));
  NodeId d = b.node("d", c, trs(Vec3(1, 0, 0), testing::quat_about_x(kPi / 2)));
  Scene scene = b.build();
  PoseSampler sampler(scene, nullptr);
  Pose pose;
  sampler.sample(0, pose);
  std::vector<Quat> world;
  sampler.world_rotations(pose, world);
  EXPECT_TRUE(same_rotation(world[at(a)], quat_about_z(0.3), 1e-12));
  EXPECT_TRUE(same_rotation(world[at(c)], quat_about_z(0.8), 1e-12));
  // Rz(0.8) * Rx(90 deg) = (cos 0.4 sin 45, sin 0.4 sin 45, sin 0.4 cos 45, cos 0.4 cos 45).
  const double h = std::sqrt(0.5);
  EXPECT_TRUE(same_rotation(
      world[at(d)],
      Quat::xyzw(std::cos(0.4) * h, std::sin(0.4) * h, std::sin(0.4) * h, std::cos(0.4) * h),
      1e-12));
}

TEST(PoseSampler, HandlesAChain100000DeepWithoutRecursion) {
  constexpr std::size_t kDepth = 100000;
  Scene scene;
  scene.nodes.resize(kDepth);
  for (std::size_t i = 0; i < kDepth; ++i) {
    scene.nodes[i].translation = Vec3(0, 1, 0);
    if (i > 0) {
      scene.nodes[i].parent = NodeId(static_cast<std::int32_t>(i - 1));
      scene.nodes[i - 1].children.push_back(NodeId(static_cast<std::int32_t>(i)));
    }
  }
  PoseSampler sampler(scene, nullptr);
  Pose pose;
  sampler.sample(0, pose);
  std::vector<Mat4> world;
  sampler.world_transforms(pose, world);
  EXPECT_EQ(position(world.back()), Vec3(0, static_cast<double>(kDepth), 0));
}

TEST(PoseSampler, RepeatedSamplingMakesNoHeapAllocation) {
  ThreeJoints t = three_joints();
  PoseSampler sampler(t.scene, &t.scene.animations[0]);
  Pose pose;
  std::vector<Mat4> world;
  std::vector<Quat> rotations;
  sampler.sample(0.0, pose);  // the first call sizes the buffers
  sampler.world_transforms(pose, world);
  sampler.world_rotations(pose, rotations);
  const auto capacity = [&] {
    return std::vector<std::size_t>{pose.translation.capacity(), pose.rotation.capacity(),
                                    pose.scale.capacity(), world.capacity(), rotations.capacity()};
  };
  const std::vector<std::size_t> before = capacity();
  const Vec3* translation_data = pose.translation.data();
  const Mat4* world_data = world.data();

  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 500; ++i) {
    const double time = -0.5 + 0.006 * i;
    sampler.sample(time, pose);
    sampler.world_transforms(pose, world);
    sampler.world_rotations(pose, rotations);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0) << "heap allocations during 500 sample() calls";
  EXPECT_EQ(capacity(), before);
  EXPECT_EQ(pose.translation.data(), translation_data);
  EXPECT_EQ(world.data(), world_data);
}

// Here rather than in error_metric_test.cc because the allocation counter lives in this file.
TEST(WorldErrorMeter, AtMakesNoHeapAllocationAfterTheFirstCall) {
  ThreeJoints t = three_joints();
  const Animation& ref = t.scene.animations[0];
  Animation cand = ref;
  cand.samplers[0].values[0] += 0.5;
  WorldErrorMeter meter(t.scene, ref, cand, moved_nodes(t.scene, ref), 0.03);
  meter.at(0.0);
  g_allocations = 0;
  g_counting = true;
  double total = 0;
  for (int i = 0; i < 200; ++i) total += meter.at(0.01 * i).max_m;
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0) << "heap allocations during 200 at() calls";
  EXPECT_GT(total, 0.0);
}

// Guards the tests above against a counter that counts nothing.
std::vector<int>* volatile g_sink = nullptr;
TEST(AllocationCounter, SeesAHeapAllocation) {
  g_allocations = 0;
  g_counting = true;
  g_sink = new std::vector<int>(100);
  g_counting = false;
  EXPECT_GE(g_allocations.load(), 2);  // the vector object and its elements
  delete g_sink;
}

TEST(SkeletonHeight, IsTheYExtentOfTheJointsAtRest) {
  ThreeJoints t = three_joints();
  // Joints at (0,1,0), (0,1.5,0), (-0.25,1.5,0); "prop" at (3,0,0) is not a joint. The box is
  // 0.25 x 0.5 x 0, +Y up: height 0.5 (its diagonal would be sqrt(0.3125)). The animation does
  // not matter: rest pose.
  EXPECT_NEAR(skeleton_height(t.scene), 0.5, 1e-12);
}

TEST(SkeletonHeight, CoversEverySkin) {
  ThreeJoints t = three_joints();
  t.scene.skins.push_back(Skin{"prop_skin", {t.prop}, {Mat4(1.0)}, NodeId()});
  // Box now from (-0.25, 0, 0) to (3, 1.5, 0).
  EXPECT_NEAR(skeleton_height(t.scene), 1.5, 1e-12);
}

TEST(SkeletonHeight, IsTheDiagonalOfAFlatRig) {
  // A chain lying in the XZ plane (a Z-up export): Y extent 0.05 < kFlatRigFraction x diagonal.
  SceneBuilder b;
  const NodeId root = b.node("root", NodeId(), trs(Vec3(0, 0, 0)));
  const NodeId mid = b.node("mid", root, trs(Vec3(0, 0.05, 1.5)));
  const NodeId tip = b.node("tip", mid, trs(Vec3(2, 0, 0)));
  b.skin("flat", {root, mid, tip});
  const double diagonal = std::sqrt(2.0 * 2.0 + 0.05 * 0.05 + 1.5 * 1.5);
  ASSERT_LT(0.05, kFlatRigFraction * diagonal);
  EXPECT_NEAR(skeleton_height(b.build()), diagonal, 1e-12);
  // Just above the fraction, the Y extent is the height.
  SceneBuilder c;
  const NodeId r2 = c.node("root", NodeId(), trs(Vec3(0, 0, 0)));
  const NodeId t2 = c.node("tip", r2, trs(Vec3(0, 0.3, 2)));
  c.skin("upright", {r2, t2});
  EXPECT_NEAR(skeleton_height(c.build()), 0.3, 1e-12);
}

TEST(SkeletonHeight, IsOneWhenDegenerate) {
  ThreeJoints t = three_joints();
  t.scene.skins.clear();
  EXPECT_EQ(skeleton_height(t.scene), 1.0);
  t.scene.skins.push_back(Skin{"single", {t.tip}, {Mat4(1.0)}, NodeId()});
  EXPECT_EQ(skeleton_height(t.scene), 1.0);
  EXPECT_EQ(skeleton_height(Scene{}), 1.0);
}

}  // namespace
}  // namespace skelpipe
