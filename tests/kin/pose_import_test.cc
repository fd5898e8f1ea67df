#include "skelpipe/kin/pose_import.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "skelpipe/math/so3.h"
#include "skelpipe/sample/clip_frames.h"
#include "skelpipe/stages/joint_map_file.h"
#include "support/math_matchers.h"
#include "support/scene_builder.h"
#include "support/temp_dir.h"

namespace skelpipe {
namespace {

using testing::trs;

// ---- reading arrays ------------------------------------------------------------------------

NamedArray reals(std::string name, std::vector<std::size_t> shape, double fill = 0.1) {
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = fill * static_cast<double>(i % 7) - 0.2;
  return real_array(std::move(name), std::move(shape), std::move(v));
}

std::vector<NamedArray> amass_smplh(std::size_t frames) {
  std::vector<NamedArray> a;
  a.push_back(reals("poses", {frames, 156}));
  a.push_back(reals("trans", {frames, 3}));
  a.push_back(real_array("mocap_framerate", {}, {120.0}));
  a.push_back(reals("betas", {16}));
  a.push_back(text_array("gender", {}, {"female"}));
  a.push_back(reals("dmpls", {frames, 8}));
  return a;
}

TEST(ReadPoseTrack, ReadsAmassSmplhWithItsFrameRate) {
  const auto arrays = amass_smplh(5);
  auto t = read_pose_track(arrays, {});
  ASSERT_TRUE(t) << t.error().message();
  EXPECT_EQ(t->layout, "SMPL-H");
  EXPECT_EQ(t->joints(), 52u);
  EXPECT_EQ(t->frames, 5u);
  EXPECT_EQ(t->reference, PoseReference::world_aligned);
  EXPECT_EQ(t->up, UpAxis::z);
  EXPECT_EQ(t->joint_names[22], "left_index1");
  EXPECT_EQ(t->parents[22], 20);
  EXPECT_DOUBLE_EQ(t->times[3], static_cast<double>(static_cast<float>(3.0 / 120.0)));
  // poses[f, 3j + c]: frame 2, joint 22 (columns 66..68).
  const NamedArray& poses = arrays[0];
  EXPECT_EQ(t->rotvec[2 * 52 + 22], Vec3(poses.real[2 * 156 + 66], poses.real[2 * 156 + 67], poses.real[2 * 156 + 68]));
  EXPECT_EQ(t->trans[4], Vec3(arrays[1].real[12], arrays[1].real[13], arrays[1].real[14]));
  EXPECT_EQ(t->ignored, (std::vector<std::string>{"betas", "gender", "dmpls"}));
}

TEST(ReadPoseTrack, ReadsAmassSmplxPosesAndSplitArraysAlike) {
  std::vector<NamedArray> whole = {reals("poses", {3, 165}), real_array("mocap_frame_rate", {}, {60.0})};
  auto a = read_pose_track(whole, {});
  ASSERT_TRUE(a) << a.error().message();
  EXPECT_EQ(a->layout, "SMPL-X");
  EXPECT_EQ(a->joints(), 55u);
  // The split arrays hold the same numbers as `poses`, cut at root 3, body 63, jaw 3, eyes 6, hands 90.
  auto cut = [&](std::string name, std::size_t from, std::size_t width) {
    std::vector<double> v;
    for (std::size_t f = 0; f < 3; ++f)
      for (std::size_t c = 0; c < width; ++c) v.push_back(whole[0].real[f * 165 + from + c]);
    return real_array(std::move(name), {3, width}, std::move(v));
  };
  std::vector<NamedArray> split = {cut("pose_hand", 75, 90), cut("root_orient", 0, 3), cut("pose_body", 3, 63),
                                   cut("pose_jaw", 66, 3), cut("pose_eye", 69, 6),
                                   real_array("mocap_frame_rate", {}, {60.0})};
  auto b = read_pose_track(split, {});
  ASSERT_TRUE(b) << b.error().message();
  EXPECT_EQ(b->joint_names, a->joint_names);
  EXPECT_EQ(b->parents, a->parents);
  EXPECT_EQ(b->rotvec, a->rotvec);
  EXPECT_EQ(b->times, a->times);
}

TEST(ReadPoseTrack, SplitArraysWithoutHandsLeaveTheHandsOut) {
  std::vector<NamedArray> split = {reals("root_orient", {2, 3}), reals("pose_body", {2, 63})};
  auto t = read_pose_track(split, {.fps = 30.0});
  ASSERT_TRUE(t) << t.error().message();
  EXPECT_EQ(t->joints(), 22u);
  EXPECT_EQ(t->joint_names[21], "right_wrist");
}

TEST(ReadPoseTrack, RefusesAWidthOfNoLayoutNamingItAndTheLayouts) {
  std::vector<NamedArray> a = {reals("poses", {4, 150}), real_array("mocap_framerate", {}, {30.0})};
  auto t = read_pose_track(a, {});
  ASSERT_FALSE(t);
  const std::string& m = t.error().message();
  EXPECT_NE(m.find("150"), std::string::npos) << m;
  EXPECT_NE(m.find("SMPL 72"), std::string::npos) << m;
  EXPECT_NE(m.find("SMPL-H 156"), std::string::npos) << m;
  EXPECT_NE(m.find("SMPL-X 165"), std::string::npos) << m;
}

TEST(ReadPoseTrack, NeedsAFrameRateOrFps) {
  std::vector<NamedArray> a = {reals("poses", {4, 72})};
  auto t = read_pose_track(a, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message().find("--fps"), std::string::npos) << t.error().message();
  a.push_back(real_array("mocap_framerate", {}, {0.0}));
  auto zero = read_pose_track(a, {});
  ASSERT_FALSE(zero);
  EXPECT_NE(zero.error().message().find("mocap_framerate"), std::string::npos) << zero.error().message();
  auto given = read_pose_track(a, {.fps = 25.0});
  ASSERT_TRUE(given) << given.error().message();
  EXPECT_EQ(given->layout, "SMPL");
  EXPECT_DOUBLE_EQ(given->times[2], static_cast<double>(static_cast<float>(2.0 / 25.0)));
}

TEST(ReadPoseTrack, RefusesValuesThatAreNotFiniteNamingFrameAndJoint) {
  std::vector<NamedArray> a = {reals("poses", {3, 72}), real_array("mocap_framerate", {}, {30.0})};
  a[0].real[2 * 72 + 3 * 16 + 1] = std::nan("");
  auto t = read_pose_track(a, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message().find("frame 2, joint 16 \"left_shoulder\""), std::string::npos) << t.error().message();
}

TEST(ReadPoseTrack, RefusesTimesThatDoNotIncrease) {
  std::vector<NamedArray> a = {reals("poses", {3, 72}), real_array("times", {3}, {0.0, 0.5, 0.5})};
  auto t = read_pose_track(a, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message().find("frame 2"), std::string::npos) << t.error().message();
}

TEST(ReadPoseTrack, RefusesTextWherePosesShouldBe) {
  std::vector<NamedArray> a = {text_array("poses", {1}, {"x"})};
  auto t = read_pose_track(a, {.fps = 30.0});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message().find("`poses` holds text"), std::string::npos) << t.error().message();
}

// A skelpipe file of three joints a <- b <- c, 2 frames, with offsets and rest translations.
std::vector<NamedArray> skelpipe_file(std::vector<std::int64_t> parents) {
  std::vector<NamedArray> a;
  a.push_back(text_array("joint_names", {3}, {"a", "b", "c"}));
  a.push_back(reals("poses", {2, 9}));
  a.push_back(text_array("reference", {}, {"rest"}));
  a.push_back(integer_array("parents", {3}, std::move(parents)));
  a.push_back(reals("trans", {2, 3}));
  a.push_back(reals("rest_translations", {3, 3}));
  a.push_back(reals("offsets", {2, 3, 3}));
  a.push_back(real_array("times", {2}, {0.0, 0.5}));
  return a;
}

TEST(ReadPoseTrack, RefusesParentsWithACycleOrNoRootNamingTheJoints) {
  ASSERT_TRUE(read_pose_track(skelpipe_file({-1, 0, 1}), {}));
  auto cycle = read_pose_track(skelpipe_file({-1, 2, 1}), {});
  ASSERT_FALSE(cycle);
  EXPECT_NE(cycle.error().message().find("joint 1 \"b\" has no chain of parents to a root: \"c\" -> \"b\" -> \"c\""),
            std::string::npos) << cycle.error().message();
  auto rootless = read_pose_track(skelpipe_file({1, 2, 0}), {});
  ASSERT_FALSE(rootless);
  EXPECT_NE(rootless.error().message().find("`parents`: no joint is a root (-1); joint 0 \"a\""), std::string::npos)
      << rootless.error().message();
}

TEST(ReadPoseTrack, RefusesOffsetsAndRestTranslationsNamingFrameAndJoint) {
  std::vector<NamedArray> a = skelpipe_file({-1, 0, 1});
  a[6].real[(1 * 3 + 2) * 3 + 1] = std::nan("");  // offsets, frame 1, joint 2
  auto t = read_pose_track(a, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message().find("`offsets`: frame 1, joint 2 \"c\": not a finite number"), std::string::npos)
      << t.error().message();
  a = skelpipe_file({-1, 0, 1});
  a[5].real[1 * 3] = INFINITY;  // rest_translations, joint 1
  t = read_pose_track(a, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message().find("`rest_translations`: joint 1 \"b\": not a finite number"), std::string::npos)
      << t.error().message();
}

TEST(ReadPoseTrack, WarnsThatFpsIsIgnoredForAFileWithTimes) {
  auto t = read_pose_track(skelpipe_file({-1, 0, 1}), {.fps = 60.0});
  ASSERT_TRUE(t) << t.error().message();
  EXPECT_DOUBLE_EQ(t->times[1], 0.5);
  ASSERT_EQ(t->warnings.size(), 1u);
  EXPECT_NE(t->warnings[0].find("--fps 60 is ignored"), std::string::npos) << t->warnings[0];
}

TEST(ReadPoseTrack, AnUnreadableArrayFailsOnlyWhereItIsNeeded) {
  std::vector<NamedArray> a = amass_smplh(3);
  NamedArray vids;
  vids.name = "markers_latent_vids";
  vids.dtype = "|O";
  vids.shape = {1};
  vids.unreadable = "holds Python objects, which need pickle";
  a.push_back(vids);
  auto t = read_pose_track(a, {});
  ASSERT_TRUE(t) << t.error().message();
  EXPECT_NE(std::find(t->ignored.begin(), t->ignored.end(), "markers_latent_vids (not read: dtype |O)"), t->ignored.end());
  a[0].unreadable = "holds Python objects, which need pickle";
  a[0].real.clear();
  t = read_pose_track(a, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message().find("`poses` cannot be read: holds Python objects"), std::string::npos)
      << t.error().message();
}

// ---- the animation -------------------------------------------------------------------------

PoseImportOptions opts(const JointMap* map = nullptr, std::optional<UpAxis> up = std::nullopt) {
  PoseImportOptions o;
  o.name = "clip";
  o.up = up;
  o.joint_map = map;
  o.height = 1.0;
  return o;
}

// A rig whose frames are not SMPL's: an armature above the skeleton (offset, turned, scaled 2x), a
// helper node between pelvis and spine, turned rest rotations everywhere, skin joints in no chain
// order, one joint the file does not have (knee).
struct Rig {
  Scene scene;
  Skeleton skeleton;
  std::vector<NodeId> nodes;  // pelvis, hip, spine, head, knee
};

Rig make_rig() {
  testing::SceneBuilder b;
  const So3 turn = So3::exp(Vec3(0.2, -0.4, 0.3));
  NodeId arm = b.node("armature", NodeId(), trs(Vec3(1, 0, -0.5), testing::quat_about_x(0.3), Vec3(2.0)));
  NodeId pelvis = b.node("Pelvis", arm, trs(Vec3(0, 1, 0), So3::exp(Vec3(0.1, 0.5, 0)).quat()));
  NodeId hip = b.node("Left-Hip", pelvis, trs(Vec3(0.1, -0.1, 0), turn.quat()));
  NodeId helper = b.node("helper", pelvis, trs(Vec3(0, 0.1, 0), testing::quat_about_z(0.4)));
  NodeId spine = b.node("SPINE1", helper, trs(Vec3(0, 0.2, 0.05), So3::exp(Vec3(-0.3, 0, 0.2)).quat()));
  NodeId head = b.node("head", spine, trs(Vec3(0, 0.3, 0), So3::exp(Vec3(0, 0.7, 0)).quat()));
  NodeId knee = b.node("knee", hip, trs(Vec3(0, -0.4, 0.02), testing::quat_about_z(-0.2)));
  b.skin_at_rest("skin", {spine, knee, pelvis, head, hip});
  Rig r;
  r.scene = b.build();
  r.skeleton = *make_skeleton(r.scene, 0);
  r.nodes = {pelvis, hip, spine, head, knee};
  return r;
}

// A skelpipe-layout track: pelvis, left_hip, spine1, head, tail (which the rig does not have).
PoseTrack make_track(PoseReference reference, UpAxis up, std::size_t frames, unsigned seed) {
  PoseTrack t;
  t.layout = "skelpipe";
  t.reference = reference;
  t.up = up;
  t.joint_names = {"pelvis", "left_hip", "spine1", "head", "tail"};
  t.parents = {-1, 0, 0, 2, 0};
  t.frames = frames;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  for (std::size_t f = 0; f < frames; ++f) {
    t.times.push_back(static_cast<double>(static_cast<float>(0.1 * static_cast<double>(f))));
    for (std::size_t j = 0; j < t.joints(); ++j) t.rotvec.emplace_back(u(rng), u(rng), u(rng));
    t.trans.emplace_back(u(rng), u(rng), u(rng));
  }
  return t;
}

Vec3 rest_position(const Rig& r, std::size_t k) { return Vec3(r.skeleton.rest_world[k][3]); }
Quat rest_rotation(const Rig& r, std::size_t k) { return r.skeleton.rest_world_rotation[k]; }
// Skeleton index of node n.
std::size_t joint_of(const Rig& r, NodeId n) {
  for (std::size_t k = 0; k < r.skeleton.size(); ++k)
    if (r.skeleton.nodes[k] == n) return k;
  ADD_FAILURE() << "no joint";
  return 0;
}

ClipFrames sample(const Rig& r, const Animation& a, const PoseTrack& t) {
  ClipFrames f;
  sample_clip(r.scene, &a, t.times, r.nodes, f);
  return f;
}

// World-aligned rotations (SMPL's own FK, KINEMATICS.md "World-aligned"): G_j = G_p exp(r_j),
// joint j's world rotation G_j A_rest_j, its world position c_p + G_p (c_rest_j - c_rest_p); the root
// at Rx^-1 (J0 + trans) turned by Rx^-1 exp(r_root). A joint the file lacks moves with its parent.
TEST(ImportPoseTrack, WorldAlignedPosesGiveSmplsForwardKinematicsOnAnyRig) {
  const Rig r = make_rig();
  const PoseTrack t = make_track(PoseReference::world_aligned, UpAxis::z, 6, 7);
  PoseImportReport report;
  auto a = import_pose_track(r.skeleton, t, opts(), report);
  ASSERT_TRUE(a) << a.error().message();
  EXPECT_EQ(a->name, "clip");
  EXPECT_EQ(report.file_unmatched, std::vector<std::string>{"tail"});
  EXPECT_EQ(report.rig_unmatched, std::vector<std::string>{"knee"});
  EXPECT_EQ(report.root_rig_joint, static_cast<int>(joint_of(r, r.nodes[0])));
  EXPECT_EQ(a->channels.size(), 5u);  // four rotations, the root's translation
  const ClipFrames f = sample(r, *a, t);
  const So3 rx_inv = So3::from_angle_axis(-std::numbers::pi / 2, Vec3(1, 0, 0));
  std::vector<std::size_t> k;
  for (NodeId n : r.nodes) k.push_back(joint_of(r, n));
  // file joint of each rig node: pelvis 0, hip 1, spine 2, head 3, knee none.
  for (std::size_t fr = 0; fr < t.frames; ++fr) {
    auto rv = [&](std::size_t j) { return So3::exp(t.rotvec[fr * t.joints() + j]); };
    const So3 g_pelvis = rx_inv * rv(0);
    const So3 g_hip = g_pelvis * rv(1), g_spine = g_pelvis * rv(2), g_head = g_spine * rv(3);
    const Vec3 c_pelvis = rx_inv * (rest_position(r, k[0]) + t.trans[fr]);
    auto child = [&](const Vec3& c_parent, const So3& g_parent, std::size_t j, std::size_t p) {
      return c_parent + g_parent * (rest_position(r, k[j]) - rest_position(r, k[p]));
    };
    const Vec3 c_hip = child(c_pelvis, g_pelvis, 1, 0), c_spine = child(c_pelvis, g_pelvis, 2, 0);
    const Vec3 c_head = child(c_spine, g_spine, 3, 2), c_knee = child(c_hip, g_hip, 4, 1);
    const Vec3 expected[] = {c_pelvis, c_hip, c_spine, c_head, c_knee};
    const So3 world[] = {g_pelvis, g_hip, g_spine, g_head, g_hip};
    for (std::size_t n = 0; n < 5; ++n) {
      EXPECT_VEC3_NEAR(f.world_position[f.at(fr, n)], expected[n], 1e-6) << "frame " << fr << " node " << n;
      EXPECT_ROT_NEAR(f.world_rotation[f.at(fr, n)], (world[n] * So3::from_quat(rest_rotation(r, k[n]))).quat(), 1e-6)
          << "frame " << fr << " node " << n;
    }
  }
}

// Identity reference, up y: each rotation is the joint's rotation in its parent joint's frame
// (A_j = A_p exp(r_j)); the root's is its world rotation and nothing turns.
TEST(ImportPoseTrack, IdentityPosesAreLocalRotationsAndUpYTurnsNothing) {
  const Rig r = make_rig();
  const PoseTrack t = make_track(PoseReference::identity, UpAxis::y, 4, 11);
  PoseImportReport report;
  auto a = import_pose_track(r.skeleton, t, opts(), report);
  ASSERT_TRUE(a) << a.error().message();
  EXPECT_EQ(report.up, UpAxis::y);
  const ClipFrames f = sample(r, *a, t);
  for (std::size_t fr = 0; fr < t.frames; ++fr) {
    auto rv = [&](std::size_t j) { return So3::exp(t.rotvec[fr * t.joints() + j]); };
    const So3 a_pelvis = rv(0), a_spine = a_pelvis * rv(2);
    EXPECT_ROT_NEAR(f.world_rotation[f.at(fr, 0)], a_pelvis.quat(), 1e-6);
    EXPECT_ROT_NEAR(f.world_rotation[f.at(fr, 2)], a_spine.quat(), 1e-6);
    EXPECT_ROT_NEAR(f.world_rotation[f.at(fr, 3)], (a_spine * rv(3)).quat(), 1e-6);
    EXPECT_VEC3_NEAR(f.world_position[f.at(fr, 0)], rest_position(r, joint_of(r, r.nodes[0])) + t.trans[fr], 1e-6);
  }
  // --up z over the file's y: the root turns.
  auto turned = import_pose_track(r.skeleton, t, opts(nullptr, UpAxis::z), report);
  ASSERT_TRUE(turned);
  const ClipFrames g = sample(r, *turned, t);
  const So3 rx_inv = So3::from_angle_axis(-std::numbers::pi / 2, Vec3(1, 0, 0));
  EXPECT_ROT_NEAR(g.world_rotation[g.at(1, 0)], (rx_inv * So3::exp(t.rotvec[t.joints()])).quat(), 1e-6);
  // Rest reference, up z: the world rotation Rx^-1 A_rest exp(r) (the turn acts on the world, as
  // kin/pose_export.h writes it), the other joints relative to it as before.
  PoseTrack rest = t;
  rest.reference = PoseReference::rest;
  auto h = import_pose_track(r.skeleton, rest, opts(nullptr, UpAxis::z), report);
  ASSERT_TRUE(h);
  const ClipFrames hf = sample(r, *h, rest);
  const So3 a_rest = So3::from_quat(rest_rotation(r, joint_of(r, r.nodes[0])));
  const So3 root = rx_inv * a_rest * So3::exp(rest.rotvec[2 * rest.joints()]);
  EXPECT_ROT_NEAR(hf.world_rotation[hf.at(2, 0)], root.quat(), 1e-6);
  const std::size_t ks = joint_of(r, r.nodes[2]);
  const So3 spine_rest_local = a_rest.inverse() * So3::from_quat(rest_rotation(r, ks));
  EXPECT_ROT_NEAR(hf.world_rotation[hf.at(2, 2)],
                  (root * spine_rest_local * So3::exp(rest.rotvec[2 * rest.joints() + 2])).quat(), 1e-6);
}

// A joint whose rotation is its rest rotation at every frame keeps the rest pose without a channel
// (rest reference: a zero rotation vector is the rest rotation).
TEST(ImportPoseTrack, AJointThatOnlyHoldsItsRestRotationGetsNoChannel) {
  const Rig r = make_rig();
  PoseTrack t = make_track(PoseReference::rest, UpAxis::y, 4, 13);
  for (std::size_t f = 0; f < t.frames; ++f) t.rotvec[f * t.joints() + 3] = Vec3(0.0);  // head
  PoseImportReport report;
  auto a = import_pose_track(r.skeleton, t, opts(), report);
  ASSERT_TRUE(a) << a.error().message();
  EXPECT_EQ(report.at_rest, std::vector<int>{static_cast<int>(joint_of(r, r.nodes[3]))});
  EXPECT_EQ(a->channels.size(), 4u);  // pelvis, hip and spine rotations, the root's translation
  for (const Channel& c : a->channels) EXPECT_NE(c.node, r.nodes[3]);
  const ClipFrames f = sample(r, *a, t);
  EXPECT_ROT_NEAR(f.rotation[f.at(2, 3)], r.scene.node(r.nodes[3]).rotation, 1e-15);
}

// skelpipe files carry animated offsets; they apply on the rig they came from only.
TEST(ImportPoseTrack, AnimatedOffsetsApplyOnlyOntoTheSameRig) {
  const Rig r = make_rig();
  PoseTrack t = make_track(PoseReference::rest, UpAxis::y, 3, 5);
  // The rig's rest offsets t_j = A_rest_p^-1 (c_j - c_p) for the file joints (tail: made up).
  const std::size_t kp = joint_of(r, r.nodes[0]);
  const int file_to_node[] = {0, 1, 2, 3, -1};
  t.rest_translations.assign(t.joints(), Vec3(0.0));
  for (std::size_t i = 1; i < 4; ++i) {
    const std::size_t kj = joint_of(r, r.nodes[static_cast<std::size_t>(file_to_node[i])]);
    const std::size_t kpar = i == 3 ? joint_of(r, r.nodes[2]) : kp;
    t.rest_translations[i] = So3::from_quat(rest_rotation(r, kpar)).inverse() *
                             (rest_position(r, kj) - rest_position(r, kpar));
  }
  t.rest_translations[0] = rest_position(r, kp);
  t.offsets.clear();
  for (std::size_t fr = 0; fr < t.frames; ++fr)
    for (std::size_t i = 0; i < t.joints(); ++i)
      t.offsets.push_back(t.rest_translations[i] + (i == 1 ? Vec3(0.05 * static_cast<double>(fr), 0, 0) : Vec3(0.0)));
  PoseImportReport report;
  auto a = import_pose_track(r.skeleton, t, opts(), report);
  ASSERT_TRUE(a) << a.error().message();
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
  ASSERT_EQ(report.translated.size(), 1u);
  EXPECT_EQ(report.translated[0], static_cast<int>(joint_of(r, r.nodes[1])));
  const ClipFrames f = sample(r, *a, t);
  for (std::size_t fr = 0; fr < t.frames; ++fr) {
    // c_hip = c_pelvis + A_pelvis t_hip(f).
    const Vec3 expected = f.world_position[f.at(fr, 0)] +
                          So3::from_quat(f.world_rotation[f.at(fr, 0)]) * t.offsets[fr * t.joints() + 1];
    EXPECT_VEC3_NEAR(f.world_position[f.at(fr, 1)], expected, 1e-6) << fr;
  }
  // Another rig's rest offsets: a warning, and the hip keeps its rest offset.
  t.rest_translations[2] += Vec3(0, 0.01, 0);
  auto other = import_pose_track(r.skeleton, t, opts(), report);
  ASSERT_TRUE(other);
  EXPECT_TRUE(report.translated.empty());
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("left_hip"), std::string::npos) << report.warnings[0];
}

TEST(ImportPoseTrack, JointMapDrivesRigJointsOfOtherNames) {
  const Rig r = make_rig();
  PoseTrack t = make_track(PoseReference::world_aligned, UpAxis::z, 2, 3);
  t.joint_names = {"hips", "thigh_l", "spine1", "head", "tail"};
  testing::TempDir dir;
  std::ofstream(dir / "map.yaml") << "hips: Pelvis\nthigh_l: 2\ntail: knee\n";
  auto map = read_joint_map(dir / "map.yaml");
  ASSERT_TRUE(map) << map.error().message();
  PoseImportReport report;
  auto a = import_pose_track(r.skeleton, t, opts(&*map), report);
  ASSERT_TRUE(a) << a.error().message();
  EXPECT_TRUE(report.file_unmatched.empty());
  EXPECT_TRUE(report.rig_unmatched.empty());
  const std::pair<int, int> hips{0, static_cast<int>(joint_of(r, r.nodes[0]))};
  const std::pair<int, int> thigh{1, static_cast<int>(joint_of(r, NodeId(2)))};
  EXPECT_EQ(report.matched[0], hips);
  EXPECT_EQ(report.matched[1], thigh);
  EXPECT_EQ(r.scene.node(NodeId(2)).name, "Left-Hip");
  EXPECT_EQ(report.matched[4].second, static_cast<int>(joint_of(r, r.nodes[4])));  // tail -> knee
}

TEST(ImportPoseTrack, JointMapErrorsNameTheEntryAndSuggest) {
  const Rig r = make_rig();
  const PoseTrack t = make_track(PoseReference::world_aligned, UpAxis::z, 2, 3);
  testing::TempDir dir;
  std::ofstream(dir / "a.yaml") << "pelvis: Pelvis\nleft_hp: knee\n";
  std::ofstream(dir / "b.yaml") << "pelvis: Pelivs\n";
  std::ofstream(dir / "c.yaml") << "pelvis: 0\n";  // node 0 is the armature
  std::ofstream(dir / "d.yaml") << "pelvis: Pelvis\nspine1: 1\n";  // node 1 is Pelvis
  auto a = read_joint_map(dir / "a.yaml");
  auto b = read_joint_map(dir / "b.yaml");
  auto c = read_joint_map(dir / "c.yaml");
  ASSERT_TRUE(a && b && c);
  PoseImportReport report;
  auto ea = import_pose_track(r.skeleton, t, opts(&*a), report);
  ASSERT_FALSE(ea);
  EXPECT_NE(ea.error().message().find("a.yaml:2:1"), std::string::npos) << ea.error().message();
  EXPECT_NE(ea.error().message().find("did you mean `left_hip`"), std::string::npos) << ea.error().message();
  auto eb = import_pose_track(r.skeleton, t, opts(&*b), report);
  ASSERT_FALSE(eb);
  EXPECT_NE(eb.error().message().find("did you mean `Pelvis`"), std::string::npos) << eb.error().message();
  auto ec = import_pose_track(r.skeleton, t, opts(&*c), report);
  ASSERT_FALSE(ec);
  EXPECT_NE(ec.error().message().find("node 0"), std::string::npos) << ec.error().message();
  auto d = read_joint_map(dir / "d.yaml");
  ASSERT_TRUE(d);
  auto ed = import_pose_track(r.skeleton, t, opts(&*d), report);
  ASSERT_FALSE(ed);
  EXPECT_NE(ed.error().message().find("d.yaml:2:1"), std::string::npos) << ed.error().message();
}

TEST(ImportPoseTrack, RefusesATrackThatMatchesNothing) {
  const Rig r = make_rig();
  PoseTrack t = make_track(PoseReference::world_aligned, UpAxis::z, 2, 3);
  t.joint_names = {"a", "b", "c", "d", "e"};
  PoseImportReport report;
  auto a = import_pose_track(r.skeleton, t, opts(), report);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message().find("none of the pose file's 5 joints"), std::string::npos) << a.error().message();
}

}  // namespace
}  // namespace skelpipe
