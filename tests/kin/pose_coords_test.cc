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
  int clips = 0;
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
        }
      }
    }
  }
  EXPECT_GE(clips, 10) << "skinned clips found in the corpus";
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

}  // namespace
}  // namespace skelpipe
