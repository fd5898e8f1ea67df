// World-space error between two animations, checked against distances derived by hand.
#include "skelpipe/sample/error_metric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "skelpipe/math/transform.h"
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
constexpr double kShell = 0.03;

std::vector<double> rotation_keys(const std::vector<double>& angles_about_z) {
  std::vector<double> v;
  for (double a : angles_about_z) {
    const Quat q = quat_about_z(a);
    v.insert(v.end(), {q.x, q.y, q.z, q.w});
  }
  return v;
}

// root at the origin, "end" 1 m along +X below it; both can be rotated about Z.
struct Arm {
  Scene scene;
  NodeId root, end;
};
Arm arm() {
  SceneBuilder b;
  Arm a;
  a.root = b.node("root");
  a.end = b.node("end", a.root, trs(Vec3(1, 0, 0)));
  a.scene = b.build();
  return a;
}

Animation rotate(NodeId node, double angle) {
  Animation a;
  SceneBuilder::channel(a, node, Path::rotation, linear({0, 1}, rotation_keys({angle, angle}), 4));
  return a;
}

TEST(MovedNodes, AreTheTargetsOfChannelsAndTheirDescendants) {
  ThreeJoints t = three_joints();
  EXPECT_EQ(moved_nodes(t.scene, t.scene.animations[0]),
            (std::vector<NodeId>{t.root, t.mid, t.tip}));
  Animation only_mid;
  SceneBuilder::channel(only_mid, t.mid, Path::rotation, linear({0}, {0, 0, 0, 1}, 4));
  EXPECT_EQ(moved_nodes(t.scene, only_mid), (std::vector<NodeId>{t.mid, t.tip}));
  EXPECT_TRUE(moved_nodes(t.scene, Animation{}).empty());
}

TEST(MovedNodes, IgnoreWeightsChannels) {
  ThreeJoints t = three_joints();
  t.scene.node(t.prop).morph_target_count = 1;
  Animation weights;
  SceneBuilder::channel(weights, t.prop, Path::weights, linear({0, 1}, {0, 1}, 1));
  EXPECT_TRUE(moved_nodes(t.scene, weights).empty());
}

TEST(MovedNodes, FollowChainsStoredChildrenFirst) {
  SceneBuilder b;
  NodeId leaf = b.node("leaf");
  NodeId mid = b.node("mid");
  NodeId root = b.node("root");
  NodeId other = b.node("other");
  b.attach(leaf, mid);
  b.attach(mid, root);
  Scene scene = b.build();
  Animation a;
  SceneBuilder::channel(a, root, Path::translation, linear({0}, {0, 0, 0}, 3));
  EXPECT_EQ(moved_nodes(scene, a), (std::vector<NodeId>{leaf, mid, root}));
  (void)other;
}

TEST(KeysAndMidpoints, InterleavesMidpointsBetweenKeys) {
  ThreeJoints t = three_joints();  // keys 0, 0.5, 1.5, 2
  EXPECT_EQ(keys_and_midpoints(t.scene.animations[0]),
            (std::vector<double>{0, 0.25, 0.5, 1.0, 1.5, 1.75, 2.0}));
  EXPECT_TRUE(keys_and_midpoints(Animation{}).empty());
  Animation one;
  SceneBuilder::channel(one, NodeId(0), Path::translation, linear({0.7}, {0, 0, 0}, 3));
  EXPECT_EQ(keys_and_midpoints(one), (std::vector<double>{0.7}));
}

TEST(ErrorTimes, AddCandidateKeysPointsAcrossCubicSegmentsAndLeftLimitsOfSteps) {
  Animation lin;
  SceneBuilder::channel(lin, NodeId(0), Path::translation, linear({0, 1}, {0, 0, 0, 1, 0, 0}, 3));
  EXPECT_EQ(error_times(lin, {}), (std::vector<double>{0, 0.5, 1}));
  // A candidate key at 0.25 (resample's grid): its own segments and midpoints.
  EXPECT_EQ(error_times(lin, std::vector<double>{0.25}),
            (std::vector<double>{0, 0.125, 0.25, 0.625, 1}));
  Animation cub;
  SceneBuilder::channel(cub, NodeId(0), Path::translation,
                        testing::cubic({0, 1}, std::vector<double>(18, 0.0), 3));
  const std::vector<double> c = error_times(cub, {});
  EXPECT_EQ(c.size(), 2 * kCubicSegmentPoints + 1);
  for (std::size_t i = 0; i < c.size(); ++i)
    EXPECT_DOUBLE_EQ(c[i], static_cast<double>(i) / (2.0 * kCubicSegmentPoints));
  Animation stp;
  SceneBuilder::channel(stp, NodeId(0), Path::translation, testing::step({0, 1}, {0, 0, 0, 1, 0, 0}, 3));
  EXPECT_EQ(error_times(stp, {}), (std::vector<double>{0, 0.5, 1 - kLeftLimitFraction, 1}));
  EXPECT_TRUE(error_times(Animation{}, {}).empty());
}

TEST(MeasureClipError, FindsTheMaximumBetweenTheTimesItIsGiven) {
  // The candidate is off by sin(pi t) along x over [0, 1]: at 0, 0.4 and 1 the largest error
  // sampled is sin(0.4 pi) = 0.951; the search around 0.4 finds 1 at t = 0.5.
  ThreeJoints t = three_joints();
  Animation ref, cand;
  std::vector<double> times, rv, cv;
  for (int k = 0; k <= 100; ++k) {
    times.push_back(k / 100.0);
    rv.insert(rv.end(), {0, 1, 0});
    cv.insert(cv.end(), {std::sin(kPi * k / 100.0), 1, 0});
  }
  SceneBuilder::channel(ref, t.root, Path::translation, linear(times, rv, 3));
  SceneBuilder::channel(cand, t.root, Path::translation, linear(times, cv, 3));
  const ClipError e = measure_clip_error(t.scene, ref, cand, std::vector<double>{0, 0.4, 1}, 0.0);
  EXPECT_NEAR(e.max_m, 1.0, 1e-6);
  EXPECT_NEAR(e.worst_time_s, 0.5, 1e-2);
}

TEST(NodePoints, AreThePositionAndShellPointsAlongTheNormalisedAxes) {
  // T(1, 2, 3) Rz(90) S(2): axes x -> (0, 2, 0), y -> (-2, 0, 0), z -> (0, 0, 2).
  const Mat4 w = compose_trs(Vec3(1, 2, 3), quat_about_z(kPi / 2), Vec3(2.0));
  Vec3 p[4];
  node_points(w, 0.5, p);
  const Vec3 want[4] = {Vec3(1, 2, 3), Vec3(1, 2.5, 3), Vec3(0.5, 2, 3), Vec3(1, 2, 3.5)};
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(p[k].x, want[k].x, 1e-12) << k;
    EXPECT_NEAR(p[k].y, want[k].y, 1e-12) << k;
    EXPECT_NEAR(p[k].z, want[k].z, 1e-12) << k;
  }
}

TEST(NodePoints, AZeroScaleAxisGivesThePosition) {
  const Mat4 w = compose_trs(Vec3(1, 2, 3), Quat(), Vec3(1, 0, 1));
  Vec3 p[4];
  node_points(w, 0.5, p);
  EXPECT_EQ(p[2], Vec3(1, 2, 3));
  EXPECT_EQ(p[1], Vec3(1.5, 2, 3));
}

TEST(WorldErrorMeter, IsZeroForIdenticalAnimations) {
  ThreeJoints t = three_joints();
  const Animation& a = t.scene.animations[0];
  WorldErrorMeter meter(t.scene, a, a, moved_nodes(t.scene, a), kShell);
  for (double time : {0.0, 0.3, 1.0, 2.5}) {
    WorldErrorMeter::Sample s = meter.at(time);
    EXPECT_EQ(s.max_m, 0.0);
    EXPECT_EQ(s.sum_m, 0.0);
  }
}

TEST(WorldErrorMeter, ATranslationOffsetMovesTheWholeSubtreeByItsLength) {
  ThreeJoints t = three_joints();
  const Animation& ref = t.scene.animations[0];
  Animation cand = ref;
  std::vector<double>& v = cand.samplers[0].values;  // root translation
  for (std::size_t i = 0; i < v.size(); i += 3) v[i] += 0.1;
  WorldErrorMeter meter(t.scene, ref, cand, moved_nodes(t.scene, ref), kShell);
  WorldErrorMeter::Sample s = meter.at(0.75);
  EXPECT_NEAR(s.max_m, 0.1, 1e-12);
  EXPECT_NEAR(s.sum_m, 0.3, 1e-12);
  ASSERT_EQ(meter.node_errors().size(), 3u);
  for (double e : meter.node_errors()) EXPECT_NEAR(e, 0.1, 1e-12);
}

TEST(WorldErrorMeter, SeesARotationOfAnEndJointThroughTheShell) {
  // Rotating "end" by theta about Z leaves its position; its x and y shell points move along a
  // chord of length 2 shell sin(theta / 2).
  Arm a = arm();
  const double theta = kPi / 2;
  Animation ref = rotate(a.end, 0.0), cand = rotate(a.end, theta);
  WorldErrorMeter meter(a.scene, ref, cand, {a.end}, kShell);
  WorldErrorMeter::Sample s = meter.at(0.5);
  EXPECT_NEAR(s.max_m, 2 * kShell * std::sin(theta / 2), 1e-12);
  EXPECT_EQ(s.worst, a.end);
}

TEST(WorldErrorMeter, ARootRotationErrorGrowsWithDistanceDownTheChain) {
  // Rotating the root by theta: the root's shell points move 2 shell sin(theta/2); "end", 1 m
  // away, moves 2 sin(theta/2) and its x shell point, 1 + shell from the root, 2 (1 + shell)
  // sin(theta/2).
  Arm a = arm();
  const double theta = 0.2;
  Animation ref = rotate(a.root, 0.0), cand = rotate(a.root, theta);
  WorldErrorMeter meter(a.scene, ref, cand, {a.root, a.end}, kShell);
  WorldErrorMeter::Sample s = meter.at(0.0);
  ASSERT_EQ(meter.node_errors().size(), 2u);
  EXPECT_NEAR(meter.node_errors()[0], 2 * kShell * std::sin(theta / 2), 1e-12);
  EXPECT_NEAR(meter.node_errors()[1], 2 * (1 + kShell) * std::sin(theta / 2), 1e-12);
  EXPECT_EQ(s.worst, a.end);
  EXPECT_NEAR(s.max_m, meter.node_errors()[1], 0.0);
  EXPECT_NEAR(s.sum_m, meter.node_errors()[0] + meter.node_errors()[1], 1e-15);
}

TEST(WorldErrorMeter, HasNoWorstNodeWithoutNodes) {
  Arm a = arm();
  Animation ref = rotate(a.root, 0.0);
  WorldErrorMeter meter(a.scene, ref, ref, {}, kShell);
  WorldErrorMeter::Sample s = meter.at(0.0);
  EXPECT_FALSE(s.worst.valid());
  EXPECT_EQ(s.max_m, 0.0);
}

TEST(MeasureClipError, FindsTheWorstTimeAndTheMean) {
  // The candidate's root translation drifts linearly to 0.2 m off at t = 1: errors 0, 0.1, 0.2
  // at t = 0, 0.5, 1 for both nodes (the child moves with it).
  Arm a = arm();
  Animation ref, cand;
  SceneBuilder::channel(ref, a.root, Path::translation, linear({0, 1}, {0, 0, 0, 0, 0, 0}, 3));
  SceneBuilder::channel(cand, a.root, Path::translation, linear({0, 1}, {0, 0, 0, 0, 0.2, 0}, 3));
  const std::vector<double> times = {0.0, 0.5, 1.0};
  ClipError e = measure_clip_error(a.scene, ref, cand, times, kShell);
  EXPECT_NEAR(e.max_m, 0.2, 1e-12);
  EXPECT_EQ(e.worst_time_s, 1.0);
  EXPECT_TRUE(e.worst_node.valid());
  EXPECT_EQ(e.samples, 6u);
  EXPECT_NEAR(e.mean_m, 0.1, 1e-12);
}

TEST(MeasureClipError, MeasuresNodesThatOnlyTheCandidateMoves) {
  Arm a = arm();
  Animation ref;  // moves nothing
  Animation cand = rotate(a.end, kPi / 2);
  ClipError e = measure_clip_error(a.scene, ref, cand, std::vector<double>{0.0}, kShell);
  EXPECT_EQ(e.samples, 1u);
  EXPECT_EQ(e.worst_node, a.end);
  EXPECT_NEAR(e.max_m, 2 * kShell * std::sin(kPi / 4), 1e-12);
}

TEST(MeasureClipError, IsEmptyWithoutTimes) {
  ThreeJoints t = three_joints();
  ClipError e =
      measure_clip_error(t.scene, t.scene.animations[0], t.scene.animations[0], {}, kShell);
  EXPECT_EQ(e.samples, 0u);
  EXPECT_EQ(e.mean_m, 0.0);
  EXPECT_FALSE(e.worst_node.valid());
}

}  // namespace
}  // namespace skelpipe
