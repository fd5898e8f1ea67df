#include "skelpipe/kin/pose_coords.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/sample/pose.h"
#include "support/corpus.h"
#include "support/math_matchers.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

constexpr PoseReference kReferences[] = {PoseReference::identity, PoseReference::rest,
                                         PoseReference::world_aligned};

// Angle of the rotation between a and b.
double angle_between(const So3& a, const So3& b) { return (a.inverse() * b).angle(); }

// Issue 12, acceptance 1, on every skinned clip of the corpus, every reference, every key time:
// the product of exponentials of the spatial twists gives the chained forward kinematics back
// (world positions to 1e-9 of the rig's height, world rotations to 1e-12 rad), and the exported
// rotation vectors give back the joints' local rotations to 1e-12 rad.
TEST(PoseCoordinates, ProductOfExponentialsIsForwardKinematicsOnTheCorpus) {
  int clips = 0, revolute_clips = 0;
  for (const auto& file : testing::corpus_main_files()) {
    auto asset = io::read_gltf(file);
    if (!asset) continue;  // the broken file of the corpus; io's tests cover it
    const Scene& scene = asset->scene;
    const double height = skeleton_height(scene);
    for (std::size_t s = 0; s < scene.skins.size(); ++s) {
      auto k = make_skeleton(scene, static_cast<int>(s));
      ASSERT_TRUE(k) << file << ": " << k.error().message();
      for (const Animation& a : scene.animations) {
        const std::vector<double> times = a.key_times();
        if (times.empty()) continue;
        ClipFrames frames;
        sample_clip(scene, &a, times, k->nodes, frames);
        ++clips;
        for (PoseReference ref : kReferences) {
          SCOPED_TRACE(file.filename().string() + " skin " + std::to_string(s) + " \"" + a.name +
                       "\" reference " + std::string(to_string(ref)));
          PoseCoordinates coords;
          pose_coordinates(*k, frames, ref, height, coords);
          double worst_position = 0, worst_world_angle = 0, worst_angle = 0;
          std::vector<Se3> motion;
          for (std::size_t t = 0; t < frames.frames(); ++t) {
            poe_motions(*k, coords, t, motion);
            for (std::size_t j = 0; j < k->size(); ++j) {
              const std::size_t e = frames.at(t, j);
              const Vec3 poe_position(motion[j].matrix() * k->rest_world[j][3]);
              worst_position = std::max(worst_position, glm::length(poe_position - frames.world_position[e]));
              const So3 a_j = So3::from_quat(frames.world_rotation[e].normalized());
              worst_world_angle = std::max(
                  worst_world_angle,
                  angle_between(motion[j].rotation * So3::from_quat(k->rest_world_rotation[j]), a_j));
              const int p = k->parent[j];
              const So3 local = p < 0 ? a_j
                                      : So3::from_quat(frames.world_rotation[frames.at(t, static_cast<std::size_t>(p))].normalized())
                                                .inverse() * a_j;
              worst_angle = std::max(worst_angle, angle_between(local_rotation_from(*k, ref, j, coords.rotvec[coords.at(t, j)]), local));
            }
          }
          EXPECT_LE(worst_position, 1e-9 * height);
          EXPECT_LE(worst_world_angle, 1e-12);
          EXPECT_LE(worst_angle, 1e-12);
          if (ref == PoseReference::world_aligned && coords.translated.empty() && coords.scaled.empty()) {
            // Independently of the spatial twists: every non-root joint is the revolute motion
            // exp(theta (-omega x c_rest, omega)) of its world-aligned rotation vector about its
            // rest centre, so chaining those from the root's motion rebuilds the clip. Offsets
            // within kRestOffsetTolerance of rest count as rest (float32 keys repeating the rest
            // translation): each joint up the chain may leave that much out.
            ++revolute_clips;
            double worst_excess = 0;
            std::vector<Se3> m(k->size());
            std::vector<int> depth(k->size(), 0);
            for (std::size_t t = 0; t < frames.frames(); ++t)
              for (int jj : k->order) {
                const auto j = static_cast<std::size_t>(jj);
                const int p = k->parent[j];
                const Vec3 r = coords.rotvec[coords.at(t, j)];
                const Vec3 c_rest(k->rest_world[j][3]);
                if (p >= 0) depth[j] = depth[static_cast<std::size_t>(p)] + 1;
                m[j] = p < 0 ? Se3::exp(coords.spatial_twist[coords.at(t, j)])
                             : m[static_cast<std::size_t>(p)] * Se3::exp(Twist{-glm::cross(r, c_rest), r});
                const double error = glm::length(m[j] * c_rest - frames.world_position[frames.at(t, j)]);
                worst_excess = std::max(worst_excess, error - depth[j] * kRestOffsetTolerance * height);
              }
            EXPECT_LE(worst_excess, 1e-9 * height);
          }
        }
      }
    }
  }
  EXPECT_GE(clips, 10) << "skinned clips found in the corpus";
  EXPECT_GE(revolute_clips, 3) << "clips that keep their rest offsets and scales";
}

// World-aligned rotations are the identity at rest, whatever the rig's bone axes; the local
// twist rebuilds the joint's local rigid transform.
TEST(PoseCoordinates, RestIsIdentityWhenWorldAlignedAndLocalTwistsRebuildTheJoint) {
  testing::SceneBuilder b;
  const NodeId hips = b.node("hips", NodeId(), testing::trs(Vec3(0, 1, 0), testing::quat_about_x(1.2)));
  const NodeId leg = b.node("leg", hips, testing::trs(Vec3(0.1, -0.4, 0), testing::quat_about_z(-0.7)));
  const NodeId foot = b.node("foot", leg, testing::trs(Vec3(0, -0.45, 0.02), testing::quat_about_x(2.9)));
  b.skin_at_rest("body", {hips, leg, foot});
  Animation& a = b.animation("kick");
  b.channel(a, leg, Path::rotation,
            testing::linear({0, 1}, testing::quat_values({testing::quat_about_z(-0.7), testing::quat_about_z(1.9)}), 4));
  const Scene scene = b.build();
  auto k = make_skeleton(scene, 0);
  ASSERT_TRUE(k);
  ClipFrames rest;
  const std::vector<double> at_rest = {0.0};
  sample_clip(scene, nullptr, at_rest, k->nodes, rest);
  PoseCoordinates coords;
  pose_coordinates(*k, rest, PoseReference::world_aligned, 1.0, coords);
  for (std::size_t j = 0; j < 3; ++j) EXPECT_LE(glm::length(coords.rotvec[j]), 1e-15);
  pose_coordinates(*k, rest, PoseReference::rest, 1.0, coords);
  for (std::size_t j = 0; j < 3; ++j) EXPECT_LE(glm::length(coords.rotvec[j]), 1e-15);

  ClipFrames moving;
  const std::vector<double> times = {0.0, 0.3, 1.0};
  sample_clip(scene, &scene.animations[0], times, k->nodes, moving);
  pose_coordinates(*k, moving, PoseReference::identity, 1.0, coords);
  EXPECT_TRUE(coords.translated.empty());
  EXPECT_TRUE(coords.scaled.empty());
  for (std::size_t t = 0; t < 3; ++t)
    for (std::size_t j = 1; j < 3; ++j) {  // the leg and the foot: parent joint is their node parent
      const Se3 rebuilt = Se3::exp(coords.local_twist[coords.at(t, j)]) * Se3(So3(), coords.offset[coords.at(t, j)]);
      const std::size_t e = moving.at(t, j);
      EXPECT_ROT_NEAR(rebuilt.rotation, moving.rotation[e], 1e-15 * 4);
      EXPECT_VEC3_NEAR(rebuilt.translation, moving.translation[e], 1e-15 * 4);
    }
}

// A clip that moves a non-root joint's offset, or scales anything above a joint, has that joint
// listed: neither is a rotation, and neither is folded into the rotation vectors.
TEST(PoseCoordinates, ListsAnimatedOffsetsAndScales) {
  testing::SceneBuilder b;
  const NodeId hips = b.node("hips", NodeId(), testing::trs(Vec3(0, 1, 0)));
  const NodeId helper = b.node("helper", hips, testing::trs(Vec3(0, 0.1, 0)));
  const NodeId spine = b.node("spine", helper, testing::trs(Vec3(0, 0.2, 0)));
  const NodeId head = b.node("head", spine, testing::trs(Vec3(0, 0.3, 0)));
  b.skin_at_rest("body", {hips, spine, head});
  Animation& stretch = b.animation("stretch");  // head's offset grows
  b.channel(stretch, head, Path::translation,
            testing::linear({0, 1}, testing::vec3_values({Vec3(0, 0.3, 0), Vec3(0, 0.35, 0)}), 3));
  Animation& grow = b.animation("grow");  // the helper (not a joint) scales: spine and head move
  b.channel(grow, helper, Path::scale,
            testing::linear({0, 1}, testing::vec3_values({Vec3(1.0), Vec3(1.0, 1.2, 1.0)}), 3));
  const Scene scene = b.build();
  auto k = make_skeleton(scene, 0);
  ASSERT_TRUE(k);
  const std::vector<double> times = {0.0, 0.5, 1.0};
  PoseCoordinates coords;
  ClipFrames frames;
  // World matrices are needed only where a scale channel reaches a joint (the helper above spine).
  const ClipFrameParts stretch_parts = pose_coordinate_parts(scene, &scene.animations[0], *k);
  EXPECT_FALSE(stretch_parts.world_matrices);
  EXPECT_TRUE(stretch_parts.world_rotations);
  sample_clip(scene, &scene.animations[0], times, k->nodes, frames, stretch_parts);
  pose_coordinates(*k, frames, PoseReference::identity, 1.0, coords);
  EXPECT_EQ(coords.translated, (std::vector<int>{2}));
  EXPECT_TRUE(coords.scaled.empty());
  // The product of exponentials still gives the head back: its twist has a prismatic part.
  std::vector<Se3> m;
  poe_motions(*k, coords, 2, m);
  EXPECT_VEC3_NEAR(m[2] * Vec3(k->rest_world[2][3]), frames.world_position[frames.at(2, 2)], 1e-15 * 4);
  EXPECT_GT(glm::length(coords.spatial_twist[coords.at(2, 2)].v), 0.04);

  const ClipFrameParts grow_parts = pose_coordinate_parts(scene, &scene.animations[1], *k);
  EXPECT_TRUE(grow_parts.world_matrices);
  {
    // A scale channel that only repeats the rest scale (Blender's ones) needs no world matrices;
    // its last key off by 1e-5 does.
    testing::SceneBuilder held_b;
    const NodeId root = held_b.node("root", NodeId(), testing::trs(Vec3(0, 1, 0)));
    const NodeId tip = held_b.node("tip", root, testing::trs(Vec3(0, 0.5, 0)));
    held_b.skin_at_rest("body", {root, tip});
    Animation& held = held_b.animation("held");
    held_b.channel(held, tip, Path::scale, testing::linear({0, 1}, testing::vec3_values({Vec3(1.0), Vec3(1.0)}), 3));
    Animation& off = held_b.animation("off");
    held_b.channel(off, root, Path::scale,
                   testing::linear({0, 1}, testing::vec3_values({Vec3(1.0), Vec3(1.0, 1.0, 1.00001)}), 3));
    const Scene held_scene = held_b.build();
    auto held_k = make_skeleton(held_scene, 0);
    ASSERT_TRUE(held_k);
    EXPECT_FALSE(pose_coordinate_parts(held_scene, &held_scene.animations[0], *held_k).world_matrices);
    EXPECT_TRUE(pose_coordinate_parts(held_scene, &held_scene.animations[1], *held_k).world_matrices);
    EXPECT_FALSE(pose_coordinate_parts(held_scene, nullptr, *held_k).world_matrices);
  }
  sample_clip(scene, &scene.animations[1], times, k->nodes, frames, grow_parts);
  pose_coordinates(*k, frames, PoseReference::identity, 1.0, coords);
  EXPECT_EQ(coords.scaled, (std::vector<int>{1, 2}));
  EXPECT_EQ(coords.translated, (std::vector<int>{1, 2}));  // the scale moves them, too
}

}  // namespace
}  // namespace skelpipe
