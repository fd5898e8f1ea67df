#include "skelpipe/kin/pose_export.h"

#include <algorithm>
#include <cmath>
#include <numbers>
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

const NamedArray& array(const std::vector<NamedArray>& arrays, std::string_view name) {
  const NamedArray* a = find_array(arrays, name);
  EXPECT_NE(a, nullptr) << name;
  static const NamedArray none;
  return a ? *a : none;
}

Vec3 vec3_at(const std::vector<double>& v, std::size_t at) { return {v[at], v[at + 1], v[at + 2]}; }
Twist twist_at(const std::vector<double>& v, std::size_t at) { return {vec3_at(v, at), vec3_at(v, at + 3)}; }

double angle_between(const So3& a, const So3& b) { return (a.inverse() * b).angle(); }

// A hips-leg-foot rig whose rest frames are not world-aligned, the hips moving and turning, the
// leg bending: small enough to check every value.
Scene kick_scene() {
  testing::SceneBuilder b;
  const NodeId hips = b.node("hips", NodeId(), testing::trs(Vec3(0, 1, 0), testing::quat_about_x(1.2)));
  const NodeId leg = b.node("", hips, testing::trs(Vec3(0.1, -0.4, 0), testing::quat_about_z(-0.7)));
  const NodeId foot = b.node("foot", leg, testing::trs(Vec3(0, -0.45, 0.02), testing::quat_about_x(2.9)));
  b.skin_at_rest("body", {hips, leg, foot});
  Animation& a = b.animation("kick");
  b.channel(a, leg, Path::rotation,
            testing::linear({0, 1}, testing::quat_values({testing::quat_about_z(-0.7), testing::quat_about_z(1.9)}), 4));
  b.channel(a, hips, Path::rotation,
            testing::linear({0, 1}, testing::quat_values({testing::quat_about_x(1.2), testing::quat_about_z(0.8)}), 4));
  b.channel(a, hips, Path::translation,
            testing::linear({0, 1}, testing::vec3_values({Vec3(0, 1, 0), Vec3(0.5, 0.9, -0.3)}), 3));
  return b.build();
}

struct Sampled {
  Skeleton skeleton;
  ClipFrames frames;
  PoseCoordinates coords;
};

Sampled sample(const Scene& scene, const Animation& a, std::span<const double> times, PoseReference ref) {
  Sampled s;
  auto k = make_skeleton(scene, 0);
  EXPECT_TRUE(k);
  s.skeleton = *k;
  sample_clip(scene, &a, times, s.skeleton.nodes, s.frames);
  pose_coordinates(s.skeleton, s.frames, ref, skeleton_height(scene), s.coords);
  return s;
}

TEST(PoseExport, ArraysHaveTheIssuesKeysShapesAndKinds) {
  const Scene scene = kick_scene();
  const std::vector<double> times = {0.0, 0.25, 0.5, 1.0};
  const Sampled s = sample(scene, scene.animations[0], times, PoseReference::rest);
  const std::vector<NamedArray> arrays = pose_export_arrays(s.skeleton, s.coords, times, UpAxis::y);
  struct Expected {
    const char* name;
    ArrayKind kind;
    std::vector<std::size_t> shape;
  };
  const Expected expected[] = {
      {"poses", ArrayKind::real, {4, 9}},         {"trans", ArrayKind::real, {4, 3}},
      {"times", ArrayKind::real, {4}},            {"mocap_framerate", ArrayKind::real, {}},
      {"joint_names", ArrayKind::text, {3}},      {"parents", ArrayKind::integer, {3}},
      {"reference", ArrayKind::text, {}},         {"up", ArrayKind::text, {}},
      {"twists", ArrayKind::real, {4, 3, 6}},     {"spatial_twists", ArrayKind::real, {4, 3, 6}},
      {"rest_translations", ArrayKind::real, {3, 3}}, {"offsets", ArrayKind::real, {4, 3, 3}}};
  ASSERT_EQ(arrays.size(), std::size(expected));
  for (std::size_t i = 0; i < arrays.size(); ++i) {
    EXPECT_EQ(arrays[i].name, expected[i].name);
    EXPECT_EQ(arrays[i].kind, expected[i].kind) << expected[i].name;
    EXPECT_EQ(arrays[i].shape, expected[i].shape) << expected[i].name;
  }
  EXPECT_EQ(array(arrays, "joint_names").text, (std::vector<std::string>{"hips", "node_1", "foot"}));
  EXPECT_EQ(array(arrays, "parents").integer, (std::vector<std::int64_t>{-1, 0, 1}));
  EXPECT_EQ(array(arrays, "reference").text, (std::vector<std::string>{"rest"}));
  EXPECT_EQ(array(arrays, "up").text, (std::vector<std::string>{"y"}));
  EXPECT_EQ(array(arrays, "times").real, times);
  EXPECT_EQ(array(arrays, "mocap_framerate").real, (std::vector<double>{0.0}));  // 0.25, 0.25, 0.5
  // The rest offsets: the root's rest world position, the others in their parent's rest frame.
  const std::vector<double>& rest = array(arrays, "rest_translations").real;
  EXPECT_VEC3_NEAR(vec3_at(rest, 0), Vec3(0, 1, 0), 1e-15);
  EXPECT_VEC3_NEAR(vec3_at(rest, 3), Vec3(0.1, -0.4, 0), 1e-15);
  EXPECT_VEC3_NEAR(vec3_at(rest, 6), Vec3(0, -0.45, 0.02), 1e-15);
}

// SMPL's relation: the root joint sits at J0 + trans, J0 its rest world position.
TEST(PoseExport, RootSitsAtJ0PlusTrans) {
  const Scene scene = kick_scene();
  const std::vector<double> times = {0.0, 0.5, 1.0};
  const Sampled s = sample(scene, scene.animations[0], times, PoseReference::world_aligned);
  const std::vector<NamedArray> arrays = pose_export_arrays(s.skeleton, s.coords, times, UpAxis::y);
  const Vec3 j0 = vec3_at(array(arrays, "rest_translations").real, 0);
  for (std::size_t t = 0; t < times.size(); ++t)
    EXPECT_VEC3_NEAR(j0 + vec3_at(array(arrays, "trans").real, 3 * t), s.frames.world_position[s.frames.at(t, 0)], 1e-15);
  EXPECT_VEC3_NEAR(vec3_at(array(arrays, "trans").real, 6), Vec3(0.5, -0.1, -0.3), 1e-15);
}

// With up z only the roots turn, by Rx = +90 deg about X, and the file stays self-consistent: the
// root's rotation maps back to Rx times its glTF rotation in every reference, J0 + trans is Rx
// times its world position, the local twist rebuilds the turned root transform, and the product
// of exponentials of the spatial twists times the (unturned) rest world transforms is Rx times
// the world transforms.
TEST(PoseExport, UpZTurnsOnlyTheRoot) {
  const Scene scene = kick_scene();
  const std::vector<double> times = {0.0, 0.3, 0.7, 1.0};
  const So3 rx = z_up_from_y_up();
  EXPECT_VEC3_NEAR(rx * Vec3(0, 1, 0), Vec3(0, 0, 1), 1e-15);
  for (PoseReference ref : kReferences) {
    SCOPED_TRACE(std::string(to_string(ref)));
    const Sampled s = sample(scene, scene.animations[0], times, ref);
    const std::vector<NamedArray> y = pose_export_arrays(s.skeleton, s.coords, times, UpAxis::y);
    const std::vector<NamedArray> z = pose_export_arrays(s.skeleton, s.coords, times, UpAxis::z);
    EXPECT_EQ(array(z, "up").text, (std::vector<std::string>{"z"}));
    EXPECT_EQ(array(z, "rest_translations").real, array(y, "rest_translations").real);
    const Vec3 j0 = vec3_at(array(z, "rest_translations").real, 0);
    for (std::size_t t = 0; t < times.size(); ++t) {
      const std::size_t e = s.frames.at(t, 0);
      const So3 root_y = local_rotation_from(s.skeleton, ref, 0, vec3_at(array(y, "poses").real, 9 * t));
      const So3 root_z = local_rotation_from(s.skeleton, ref, 0, vec3_at(array(z, "poses").real, 9 * t));
      EXPECT_LE(angle_between(root_z, rx * root_y), 1e-14);
      EXPECT_VEC3_NEAR(j0 + vec3_at(array(z, "trans").real, 3 * t), rx * s.frames.world_position[e], 1e-15);
      const Se3 local = Se3::exp(twist_at(array(z, "twists").real, 18 * t)) *
                        Se3(So3(), vec3_at(array(z, "offsets").real, 9 * t));
      EXPECT_LE(angle_between(local.rotation, rx * So3::from_quat(s.frames.world_rotation[e])), 1e-14);
      EXPECT_VEC3_NEAR(local.translation, rx * s.frames.world_position[e], 1e-14);
      for (std::size_t j = 1; j < 3; ++j) {  // the others do not change
        EXPECT_EQ(vec3_at(array(z, "poses").real, 9 * t + 3 * j), vec3_at(array(y, "poses").real, 9 * t + 3 * j));
        EXPECT_EQ(twist_at(array(z, "spatial_twists").real, 18 * t + 6 * j).w,
                  twist_at(array(y, "spatial_twists").real, 18 * t + 6 * j).w);
      }
      Se3 m;
      for (std::size_t j = 0; j < 3; ++j) {  // a chain: hips, leg, foot
        m = m * Se3::exp(twist_at(array(z, "spatial_twists").real, 18 * t + 6 * j));
        const Vec3 world = m * Vec3(s.skeleton.rest_world[j][3]);
        EXPECT_VEC3_NEAR(world, rx * s.frames.world_position[s.frames.at(t, j)], 1e-14);
        EXPECT_LE(angle_between(m.rotation * So3::from_quat(s.skeleton.rest_world_rotation[j]),
                                rx * So3::from_quat(s.frames.world_rotation[s.frames.at(t, j)])),
                  1e-14);
      }
    }
  }
}

// Issue 12, acceptance 1, read from the exported arrays of CMU_01_01 (2,752 key times x 31 joints),
// every reference, both up axes: the product of exponentials of `spatial_twists` times the rest
// world transforms is the chained forward kinematics (world positions to 1e-9 of the rig's
// height), and `poses` give back the source local rotations to 1e-12 rad.
TEST(PoseExport, SpatialTwistsAndPosesOfACorpusClipGiveTheSourceBack) {
  auto asset = io::read_gltf(testing::corpus_main_file("CMU_01_01"));
  ASSERT_TRUE(asset) << asset.error().message();
  const Scene& scene = asset->scene;
  const double height = skeleton_height(scene);
  const std::vector<double> times = scene.animations[0].key_times();
  const So3 rx = z_up_from_y_up();
  for (PoseReference ref : kReferences)
    for (UpAxis up : {UpAxis::y, UpAxis::z}) {
      SCOPED_TRACE(std::string(to_string(ref)) + " up " + std::string(to_string(up)));
      const Sampled s = sample(scene, scene.animations[0], times, ref);
      const Skeleton& k = s.skeleton;
      ASSERT_EQ(k.size(), 31u);
      ASSERT_EQ(times.size(), 2752u);  // 1/120 s to 22.933 s
      const std::vector<NamedArray> arrays = pose_export_arrays(k, s.coords, times, up);
      const std::vector<double>& spatial = array(arrays, "spatial_twists").real;
      const std::vector<double>& poses = array(arrays, "poses").real;
      const So3 turn = up == UpAxis::z ? rx : So3();
      double worst_position = 0, worst_angle = 0;
      std::vector<Se3> m(k.size());
      for (std::size_t t = 0; t < times.size(); ++t)
        for (int jj : k.order) {
          const auto j = static_cast<std::size_t>(jj);
          const int p = k.parent[j];
          const Se3 step = Se3::exp(twist_at(spatial, (t * k.size() + j) * 6));
          m[j] = p < 0 ? step : m[static_cast<std::size_t>(p)] * step;
          const std::size_t e = s.frames.at(t, j);
          worst_position = std::max(worst_position, glm::length(m[j] * Vec3(k.rest_world[j][3]) -
                                                                turn * s.frames.world_position[e]));
          const So3 a = So3::from_quat(s.frames.world_rotation[e].normalized());
          const So3 local = p < 0 ? turn * a
                                  : So3::from_quat(s.frames.world_rotation[s.frames.at(t, static_cast<std::size_t>(p))].normalized())
                                            .inverse() * a;
          worst_angle = std::max(worst_angle,
                                 angle_between(local_rotation_from(k, ref, j, vec3_at(poses, (t * k.size() + j) * 3)), local));
        }
      EXPECT_LE(worst_position, 1e-9 * height);
      EXPECT_LE(worst_angle, 1e-12);
      EXPECT_EQ(array(arrays, "mocap_framerate").real, (std::vector<double>{120.0}));
    }
}

TEST(PoseExport, FrameRateIsZeroUnlessTheStepsAreUniform) {
  EXPECT_EQ(uniform_frame_rate(testing::frame_times(10, 30)), 30.0);
  std::vector<double> stored = testing::frame_times(2751, 120);
  for (double& t : stored) t = static_cast<float>(t);  // glTF's float32 key times
  EXPECT_EQ(uniform_frame_rate(stored), 120.0);
  EXPECT_NEAR(uniform_frame_rate(testing::frame_times(100, 29.97)), 29.97, 1e-9);
  std::vector<double> gap = testing::frame_times(10, 30);
  gap[5] += 0.01;
  EXPECT_EQ(uniform_frame_rate(gap), 0.0);
  EXPECT_EQ(uniform_frame_rate(std::vector<double>{0.5}), 0.0);
}

// Past ~130 s at 120 Hz float32 rounding of the times (ulp 15 us at 256 s) is larger than
// kUniformStepTolerance of the step (8 us): still uniform.
TEST(PoseExport, FrameRateOfALongFloat32ClipIsItsRate) {
  std::vector<double> stored = testing::frame_times(300 * 120 + 1, 120);
  for (double& t : stored) t = static_cast<float>(t);
  EXPECT_EQ(uniform_frame_rate(stored), 120.0);
  std::vector<double> gap = stored;
  gap[gap.size() / 2] += 0.1 / 120;  // a tenth of a step, far above float32 rounding
  EXPECT_EQ(uniform_frame_rate(gap), 0.0);
}

TEST(PoseExport, SelectedJointsHangFromTheirNearestSelectedAncestor) {
  const Scene scene = kick_scene();
  auto k = make_skeleton(scene, 0);
  ASSERT_TRUE(k);
  const std::vector<std::string> pick = {"foot", "0"};
  auto sub = select_joints(*k, pick);
  ASSERT_TRUE(sub) << sub.error().message();
  EXPECT_EQ(sub->nodes, (std::vector<NodeId>{k->nodes[0], k->nodes[2]}));
  EXPECT_EQ(sub->parent, (std::vector<int>{-1, 0}));
  EXPECT_EQ(sub->parent_is_direct, (std::vector<bool>{false, false}));
  EXPECT_EQ(sub->order, (std::vector<int>{0, 1}));
  // Coordinates of the restricted skeleton: the foot relative to the hips.
  const std::vector<double> times = {0.0, 1.0};
  ClipFrames frames;
  sample_clip(scene, &scene.animations[0], times, sub->nodes, frames);
  PoseCoordinates coords;
  pose_coordinates(*sub, frames, PoseReference::identity, 1.0, coords);
  const std::vector<NamedArray> arrays = pose_export_arrays(*sub, coords, times, UpAxis::y);
  EXPECT_EQ(array(arrays, "joint_names").text, (std::vector<std::string>{"hips", "foot"}));
  const So3 expected = So3::from_quat(frames.world_rotation[frames.at(1, 0)]).inverse() *
                       So3::from_quat(frames.world_rotation[frames.at(1, 1)]);
  EXPECT_LE(angle_between(So3::exp(vec3_at(array(arrays, "poses").real, 6 + 3)), expected), 1e-14);

  const std::vector<std::string> bad = {"knee"};
  auto missing = select_joints(*k, bad);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message().find("no joint \"knee\""), std::string::npos) << missing.error().message();
  EXPECT_NE(missing.error().message().find("1 \"node_1\""), std::string::npos) << missing.error().message();
}

}  // namespace
}  // namespace skelpipe
