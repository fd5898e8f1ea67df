// check_quality (stages/validate.h): for each code, a clean scene gives none of it and a scene
// that breaks only that rule gives exactly that finding, with its severity, path and a message
// naming the node, keys and times. Then the shared corpus: no error under the default rules.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/stages/validate.h"
#include "support/corpus.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::frame_times;
using testing::quat_about_z_deg;
using testing::quat_values;
using testing::SceneBuilder;
using testing::trs;
using testing::vec3_values;

std::string dump(const Findings& findings) {
  std::string s;
  for (const Finding& f : findings.all())
    s += "\n  " + f.code + " (" + std::string(to_string(f.severity)) + ") " + f.path + ": " +
         f.message;
  return s.empty() ? " (no findings)" : s;
}

Findings check(const Scene& scene, const ValidateRules& rules = {}) {
  io::Asset asset;
  asset.scene = scene;
  Findings findings;
  check_quality(asset, rules, findings);
  return findings;
}

// The one finding there is, which must have `code`, `severity` and `path`.
Finding sole(const Findings& findings, std::string_view code, Severity severity,
             std::string_view path) {
  EXPECT_EQ(findings.all().size(), 1u) << dump(findings);
  for (const Finding& f : findings.all())
    if (f.code == code) {
      EXPECT_EQ(f.severity, severity) << f.code;
      EXPECT_EQ(f.path, path) << f.code;
      return f;
    }
  ADD_FAILURE() << "no " << code << ":" << dump(findings);
  return {};
}

// The first finding of `code`.
Finding first_of(const Findings& findings, std::string_view code) {
  for (const Finding& f : findings.all())
    if (f.code == code) return f;
  ADD_FAILURE() << "no " << code << ":" << dump(findings);
  return {};
}

#define EXPECT_HAS(text, part)                               \
  EXPECT_NE(std::string(text).find(part), std::string::npos) \
      << "\"" << (text) << "\" lacks " << (part)

// armature (0) -> hips (1) -> spine (2) -> head (3), plus an unrelated "prop" (4). Skin "body"
// over hips, spine, head, bound in the rest pose. Animation "walk", 4 keys at 30 fps:
//   channel 0: hips translation LINEAR, moving 1 cm a frame along x
//   channel 1: spine rotation LINEAR, 0, 10, 20, 30 degrees about z
// Local units are metres times `unit` (100: centimetres under an armature scaled by 0.01).
struct Rig {
  SceneBuilder b;
  NodeId armature, hips, spine, head, prop;

  explicit Rig(double unit = 1) {
    armature = b.node("armature", NodeId(), trs(Vec3(0.0), Quat(), Vec3(1 / unit)));
    hips = b.node("hips", armature, trs(Vec3(0, 1, 0) * unit));
    spine = b.node("spine", hips, trs(Vec3(0, 0.2, 0) * unit));
    head = b.node("head", spine, trs(Vec3(0, 0.3, 0) * unit));
    prop = b.node("prop", NodeId(), trs(Vec3(3, 0, 0)));
    b.skin_at_rest("body", {hips, spine, head});
    Animation& a = b.animation("walk");
    SceneBuilder::channel(
        a, hips, Path::translation,
        testing::linear(frame_times(4, 30),
                        vec3_values({Vec3(0, 1, 0) * unit, Vec3(0.01, 1, 0) * unit,
                                     Vec3(0.02, 1, 0) * unit, Vec3(0.03, 1, 0) * unit}),
                        3));
    SceneBuilder::channel(a, spine, Path::rotation, rotation({0, 10, 20, 30}));
  }
  Animation& walk() { return b.scene().animations[0]; }
  Sampler& sampler(int channel) {
    return walk().samplers[static_cast<std::size_t>(
        walk().channels[static_cast<std::size_t>(channel)].sampler)];
  }
  // LINEAR rotation keys about z at 30 fps.
  static Sampler rotation(std::initializer_list<double> degrees) {
    std::vector<double> v;
    for (double d : degrees) {
      const Quat q = quat_about_z_deg(d);
      v.insert(v.end(), {q.x, q.y, q.z, q.w});
    }
    return testing::linear(frame_times(degrees.size(), 30), v, 4);
  }
  Scene scene() const { return b.build(); }
};

// Every rule on, none broken.
ValidateRules all_rules() {
  ValidateRules r;
  r.expect_fps = 30;
  r.min_duration_s = 0.05;
  r.max_duration_s = 10;
  r.max_joints = 3;
  r.required_animations = {"walk"};
  r.joint_name_pattern = "[a-z]+";
  r.animation_name_pattern = "[a-z]+";
  return r;
}

TEST(ValidateQuality, CleanRigHasNoFindingsUnderEveryRule) {
  Rig rig;
  const Findings f = check(rig.scene(), all_rules());
  EXPECT_TRUE(f.empty()) << dump(f);
  // Centimetre joints under a 0.01 armature are the same rig.
  const Findings cm = check(Rig(100).scene(), all_rules());
  EXPECT_TRUE(cm.empty()) << dump(cm);
}

TEST(ValidateQuality, AnEmptyAssetHasNothingToFind) {
  EXPECT_TRUE(check(Scene{}).empty());
  const Findings f = check(Scene{}, all_rules());
  sole(f, "ANIMATION_MISSING", Severity::error, "animations");  // "walk" is required
  EXPECT_HAS(f.all().at(0).message, "the file has none");
}

// --- QUATERNION_HEMISPHERE_FLIP ----------------------------------------------------------------

TEST(ValidateQuality, HemisphereFlipNamesTheFirstPair) {
  Rig rig;
  Sampler& s = rig.sampler(1);
  for (std::size_t k = 2; k < 4; ++k)  // keys 2 and 3 stored as -q: same rotations
    for (std::size_t c = 0; c < 4; ++c) s.values[k * 4 + c] = -s.values[k * 4 + c];
  const Finding f = sole(check(rig.scene()), "QUATERNION_HEMISPHERE_FLIP", Severity::warning,
                         "animations[0].channels[1]");
  EXPECT_HAS(f.message, "animation \"walk\", \"spine\" (nodes[2]) rotation");
  EXPECT_HAS(f.message, "keys 1-2 (t=0.0333-0.0667)");
  EXPECT_HAS(f.message, "dot -0.996");
  EXPECT_EQ(f.message.find("such pairs"), std::string::npos) << f.message;  // only one pair
}

TEST(ValidateQuality, HemisphereFlipIsNotCheckedForStep) {
  Rig rig;
  Sampler& s = rig.sampler(1);
  s.interpolation = Interpolation::step;
  for (std::size_t c = 0; c < 4; ++c) s.values[8 + c] = -s.values[8 + c];
  const Findings f = check(rig.scene());
  EXPECT_TRUE(f.empty()) << dump(f);
}

TEST(ValidateQuality, HemisphereFlipInCubicSplineValues) {
  Rig rig;
  const Quat a = quat_about_z_deg(0), b = -quat_about_z_deg(20);
  rig.sampler(1) =
      testing::cubic(frame_times(2, 30), {0, 0, 0, 0, a.x, a.y, a.z, a.w, 0, 0, 0, 0,  //
                                          0, 0, 0, 0, b.x, b.y, b.z, b.w, 0, 0, 0, 0},
                     4);
  const Finding f = sole(check(rig.scene()), "QUATERNION_HEMISPHERE_FLIP", Severity::warning,
                         "animations[0].channels[1]");
  EXPECT_HAS(f.message, "keys 0-1 (t=0.0000-0.0333)");
  EXPECT_HAS(f.message, "the spline interpolates components");
}

TEST(ValidateQuality, EqualKeysOfOppositeSignAreAFlipButNoStep) {
  Rig rig;
  const Quat q = quat_about_z_deg(10);
  rig.sampler(1).values = quat_values({q, -q, quat_about_z_deg(20), quat_about_z_deg(30)});
  const Findings f = check(rig.scene());
  EXPECT_EQ(f.count("ROTATION_STEP_TOO_LARGE"), 0u) << dump(f);
  const Finding flip =
      sole(f, "QUATERNION_HEMISPHERE_FLIP", Severity::warning, "animations[0].channels[1]");
  EXPECT_HAS(flip.message, "keys 0-1 (t=0.0000-0.0333)");
  EXPECT_HAS(flip.message, "2 such pairs");  // -q(10) -> q(20) flips back
}

TEST(ValidateQuality, AHalfTurnIsAStepButNotAFlip) {
  // dot = 0: neither arc is shorter, so the hemisphere is undefined; the step says it.
  Rig rig;
  rig.sampler(1) = Rig::rotation({0, 180});
  const Finding f = sole(check(rig.scene()), "ROTATION_STEP_TOO_LARGE", Severity::warning,
                         "animations[0].channels[1]");
  EXPECT_HAS(f.message, "keys 0-1 (t=0.0000-0.0333): rotation turns 180.0 deg");
}

// --- ROTATION_STEP_TOO_LARGE -------------------------------------------------------------------

TEST(ValidateQuality, LargeRotationStepNamesTheLargestStep) {
  Rig rig;
  rig.sampler(1) = Rig::rotation({0, 10, 83.2, 150});  // steps 10, 73.2, 66.8
  const Finding f = sole(check(rig.scene()), "ROTATION_STEP_TOO_LARGE", Severity::warning,
                         "animations[0].channels[1]");
  EXPECT_HAS(f.message,
             "animation \"walk\", \"spine\" (nodes[2]) rotation: keys 1-2 "
             "(t=0.0333-0.0667): rotation turns 73.2 deg, above max_step_deg 60 "
             "(the largest of 2 such steps)");
}

TEST(ValidateQuality, RotationStepAtTheThresholdIsNoFinding) {
  Rig rig;
  rig.sampler(1) = Rig::rotation({0, 60, 120});
  EXPECT_TRUE(check(rig.scene()).empty()) << dump(check(rig.scene()));
  rig.sampler(1) = Rig::rotation({0, 60.01});
  EXPECT_EQ(check(rig.scene()).count("ROTATION_STEP_TOO_LARGE"), 1u);
  ValidateRules rules;
  rules.max_step_deg = 45;
  rig.sampler(1) = Rig::rotation({0, 45, 90.001});
  const Finding f = sole(check(rig.scene(), rules), "ROTATION_STEP_TOO_LARGE", Severity::warning,
                         "animations[0].channels[1]");
  EXPECT_HAS(f.message,
             "keys 1-2 (t=0.0333-0.0667): rotation turns 45.0 deg, above max_step_deg 45");
}

TEST(ValidateQuality, RotationStepCountsForStepInterpolationToo) {
  Rig rig;
  rig.sampler(1) = Rig::rotation({0, 90});
  rig.sampler(1).interpolation = Interpolation::step;
  sole(check(rig.scene()), "ROTATION_STEP_TOO_LARGE", Severity::warning,
       "animations[0].channels[1]");
}

TEST(ValidateQuality, OneKeyClipHasNothingToCompare) {
  Rig rig;
  rig.sampler(0) = testing::linear({0.5}, {0, 1, 0}, 3);
  rig.sampler(1) = testing::linear({0.5}, quat_values({quat_about_z_deg(170)}), 4);
  ValidateRules rules = all_rules();
  rules.min_duration_s = 0;
  const Findings f = check(rig.scene(), rules);
  EXPECT_TRUE(f.empty()) << dump(f);
}

TEST(ValidateQuality, PathsUseTheSourceAnimationIndex) {
  Rig rig;
  rig.walk().source_index = 4;
  rig.sampler(1) = Rig::rotation({0, 90});
  sole(check(rig.scene()), "ROTATION_STEP_TOO_LARGE", Severity::warning,
       "animations[4].channels[1]");
}

// --- REDUNDANT_KEYS ----------------------------------------------------------------------------

TEST(ValidateQuality, RedundantKeysReportEachRun) {
  Rig rig;
  const Vec3 a(0, 1, 0), b(0.01, 1, 0), c(0.02, 1, 0);
  rig.sampler(0) = testing::linear(frame_times(9, 30), vec3_values({a, b, b, b, c, c, a, a, a}), 3);
  rig.sampler(1) = Rig::rotation({0, 10, 20, 30, 40, 50, 60, 70, 80});
  const Findings f = check(rig.scene());
  ASSERT_EQ(f.all().size(), 2u) << dump(f);  // the pair c, c is no run
  for (const Finding& x : f.all()) {
    EXPECT_EQ(x.code, "REDUNDANT_KEYS");
    EXPECT_EQ(x.severity, Severity::info);
    EXPECT_EQ(x.path, "animations[0].channels[0]");
  }
  EXPECT_HAS(f.all()[0].message,
             "animation \"walk\", \"hips\" (nodes[1]) translation: keys 1-3 "
             "(t=0.0333-0.1000): 3 identical keys; the 1 inside change nothing");
  EXPECT_HAS(f.all()[1].message, "keys 6-8 (t=0.2000-0.2667): 3 identical keys");
}

TEST(ValidateQuality, RedundantRotationKeysCompareUpToSign) {
  Rig rig;
  const Quat q = quat_about_z_deg(10);
  rig.sampler(1) =
      testing::step(frame_times(4, 30), quat_values({q, -q, q, quat_about_z_deg(20)}), 4);
  const Finding f =
      sole(check(rig.scene()), "REDUNDANT_KEYS", Severity::info, "animations[0].channels[1]");
  EXPECT_HAS(f.message, "keys 0-2 (t=0.0000-0.0667): 3 identical keys");
}

TEST(ValidateQuality, RedundantKeysHonourTheRunLength) {
  Rig rig;
  const Vec3 a(0, 1, 0), b(0.01, 1, 0);
  rig.sampler(0) = testing::linear(frame_times(5, 30), vec3_values({a, b, b, b, a}), 3);
  rig.sampler(1) = Rig::rotation({0, 10, 20, 30, 40});
  ValidateRules rules;
  rules.redundant_run = 4;
  EXPECT_TRUE(check(rig.scene(), rules).empty()) << dump(check(rig.scene(), rules));
  rules.redundant_run = 3;
  EXPECT_EQ(check(rig.scene(), rules).count("REDUNDANT_KEYS"), 1u);
}

TEST(ValidateQuality, CubicSplineKeysWithTangentsAreNotRedundant) {
  Rig rig;
  std::vector<double> flat, bent;
  for (int k = 0; k < 3; ++k) {
    flat.insert(flat.end(), {0, 0, 0, 0, 1, 0, 0, 0, 0});
    bent.insert(bent.end(), {0, 0, 0, 0, 1, 0, 0.5, 0, 0});  // out-tangent 0.5 m/s along x
  }
  rig.sampler(0) = testing::cubic(frame_times(3, 30), flat, 3);
  EXPECT_EQ(check(rig.scene()).count("REDUNDANT_KEYS"), 1u) << dump(check(rig.scene()));
  rig.sampler(0) = testing::cubic(frame_times(3, 30), bent, 3);
  EXPECT_TRUE(check(rig.scene()).empty()) << dump(check(rig.scene()));
}

// --- KEYS_OFF_RATE -----------------------------------------------------------------------------

TEST(ValidateQuality, KeysOffRateNameTheFirstOffKey) {
  Rig rig;
  rig.sampler(1).times = {0, 1.0 / 30, 0.08, 0.1};  // key 2 at 2.4 frames
  ValidateRules rules;
  EXPECT_TRUE(check(rig.scene(), rules).empty());  // expect_fps 0: not checked
  rules.expect_fps = 30;
  const Finding f = sole(check(rig.scene(), rules), "KEYS_OFF_RATE", Severity::warning,
                         "animations[0].channels[1]");
  EXPECT_HAS(f.message,
             "\"spine\" (nodes[2]) rotation: key 2 (t=0.0800) is 0.400 frames off the "
             "30 fps grid that starts at the animation's first key (t=0.0000)");
}

TEST(ValidateQuality, KeysOffRateAllowAClipThatStartsOffZero) {
  Rig rig;
  ValidateRules rules;
  rules.expect_fps = 30;
  for (double t0 : {1.0 / 30, 0.01, 0.5}) {
    SCOPED_TRACE(t0);
    rig.sampler(0).times = frame_times(4, 30, t0);
    rig.sampler(1).times = frame_times(4, 30, t0);
    EXPECT_TRUE(check(rig.scene(), rules).empty()) << dump(check(rig.scene(), rules));
  }
  // One channel off the others' grid is off.
  rig.sampler(1).times = frame_times(4, 30, 0.5 + 0.01);
  const Finding f = sole(check(rig.scene(), rules), "KEYS_OFF_RATE", Severity::warning,
                         "animations[0].channels[1]");
  EXPECT_HAS(f.message, "key 0 (t=0.5100) is 0.300 frames off");
  EXPECT_HAS(f.message, "4 keys in 1 channel are off");
}

TEST(ValidateQuality, KeysOffRateAllowFloat32TimesOfALongClip) {
  // 60 s at 120 fps written as float32, as every glTF stores times.
  SceneBuilder b;
  const NodeId root = b.node("root");
  const NodeId tip = b.node("tip", root, trs(Vec3(0, 1, 0)));
  b.skin_at_rest("skin", {root, tip});
  std::vector<double> times, values;
  for (int k = 0; k <= 7200; ++k) {
    times.push_back(static_cast<double>(static_cast<float>(k / 120.0 + 1.0 / 120)));
    const Quat q = quat_about_z_deg(static_cast<double>(k % 7));
    values.insert(values.end(), {q.x, q.y, q.z, q.w});
  }
  SceneBuilder::channel(b.animation("long"), tip, Path::rotation,
                        testing::linear(times, values, 4));
  ValidateRules rules;
  rules.expect_fps = 120;
  EXPECT_TRUE(check(b.build(), rules).empty()) << dump(check(b.build(), rules));
  rules.expect_fps = 100;
  EXPECT_EQ(check(b.build(), rules).count("KEYS_OFF_RATE"), 1u);
}

// --- JOINT_SCALE_ANIMATED ----------------------------------------------------------------------

TEST(ValidateQuality, AnimatedJointScaleNamesTheLargestKey) {
  Rig rig;
  SceneBuilder::channel(
      rig.walk(), rig.spine, Path::scale,
      testing::linear(frame_times(3, 30), vec3_values({Vec3(1), Vec3(1, 1.2, 1), Vec3(1, 1.05, 1)}),
                      3));
  const Finding f = sole(check(rig.scene()), "JOINT_SCALE_ANIMATED", Severity::warning,
                         "animations[0].channels[2]");
  EXPECT_HAS(f.message,
             "animation \"walk\", \"spine\" (nodes[2]) scale: 2 of 3 keys differ from "
             "the rest scale (1, 1, 1); the most at key 1 (t=0.0333): (1, 1.2, 1)");
}

TEST(ValidateQuality, ConstantScaleAwayFromRestIsAnimatedScale) {
  Rig rig;
  SceneBuilder::channel(
      rig.walk(), rig.head, Path::scale,
      testing::step(frame_times(3, 30), vec3_values({Vec3(1.2), Vec3(1.2), Vec3(1.2)}), 3));
  const Findings f = check(rig.scene());
  EXPECT_EQ(f.count("REDUNDANT_KEYS"), 1u) << dump(f);
  EXPECT_EQ(f.count("JOINT_SCALE_ANIMATED"), 1u) << dump(f);
  EXPECT_HAS(first_of(f, "JOINT_SCALE_ANIMATED").message, "3 of 3 keys differ");
}

TEST(ValidateQuality, ScaleChannelsThatRepeatTheRestScaleAreNoFinding) {
  Rig rig;
  rig.b.scene().nodes[3].scale = Vec3(2.0);  // head, bound again at that scale
  rig.b.scene().skins[0].inverse_bind_matrices[2] = glm::inverse(rig.b.rest_world(rig.head));
  SceneBuilder::channel(
      rig.walk(), rig.spine, Path::scale,
      testing::linear(frame_times(2, 30), vec3_values({Vec3(1), Vec3(1.0005)}), 3));
  SceneBuilder::channel(rig.walk(), rig.head, Path::scale,
                        testing::linear(frame_times(2, 30), vec3_values({Vec3(2), Vec3(2)}), 3));
  // Not a joint: a prop may scale.
  SceneBuilder::channel(rig.walk(), rig.prop, Path::scale,
                        testing::linear(frame_times(2, 30), vec3_values({Vec3(1), Vec3(3)}), 3));
  const Findings f = check(rig.scene());
  EXPECT_TRUE(f.empty()) << dump(f);
}

TEST(ValidateQuality, CubicSplineScaleTangentsCount) {
  Rig rig;
  // Values at rest, but out-tangent 3/s at key 0: over 1/30 s it bends the curve by ~10%.
  SceneBuilder::channel(rig.walk(), rig.spine, Path::scale,
                        testing::cubic(frame_times(2, 30),
                                       {0, 0, 0, 1, 1, 1, 3, 0, 0,  //
                                        0, 0, 0, 1, 1, 1, 0, 0, 0},
                                       3));
  const Finding f = sole(check(rig.scene()), "JOINT_SCALE_ANIMATED", Severity::warning,
                         "animations[0].channels[2]");
  EXPECT_HAS(f.message, "1 of 2 keys differ");
}

// --- BONE_LENGTH_ANIMATED ----------------------------------------------------------------------

TEST(ValidateQuality, BoneLengthChangeNamesTheWorstKey) {
  Rig rig;
  SceneBuilder::channel(rig.walk(), rig.head, Path::translation,
                        testing::linear(frame_times(3, 30),
                                        vec3_values({Vec3(0, 0.3, 0), Vec3(0, 0.35, 0),
                                                     Vec3(0.3, 0, 0)}),  // turned, same length
                                        3));
  const Finding f = sole(check(rig.scene()), "BONE_LENGTH_ANIMATED", Severity::warning,
                         "animations[0].channels[2]");
  EXPECT_HAS(f.message,
             "animation \"walk\", \"head\" (nodes[3]) translation: key 1 (t=0.0333): "
             "bone length 0.3500 m against 0.3000 m at rest, off by 0.0500 m, above "
             "bone_length_tolerance_m 0.001 (1 of 3 keys)");
}

TEST(ValidateQuality, ConstantBoneLengthAwayFromRest) {
  // The clip was made on a skeleton with a 3 mm shorter neck (CesiumMan's shoulders are so).
  Rig rig;
  SceneBuilder::channel(rig.walk(), rig.head, Path::translation,
                        testing::linear(frame_times(4, 30),
                                        vec3_values({Vec3(0, 0.297, 0), Vec3(0, 0.297, 0),
                                                     Vec3(0, 0.297, 0), Vec3(0, 0.297, 0)}),
                                        3));
  const Findings f = check(rig.scene());
  EXPECT_EQ(f.count("REDUNDANT_KEYS"), 1u) << dump(f);
  EXPECT_EQ(f.count("BONE_LENGTH_ANIMATED"), 1u) << dump(f);
  EXPECT_HAS(first_of(f, "BONE_LENGTH_ANIMATED").message,
             "key 0 (t=0.0000): bone length 0.2970 m against 0.3000 m at rest, off by 0.0030 m, "
             "above bone_length_tolerance_m 0.001 (4 of 4 keys)");
}

TEST(ValidateQuality, BoneLengthAtTheToleranceIsNoFinding) {
  Rig rig;
  SceneBuilder::channel(
      rig.walk(), rig.head, Path::translation,
      testing::linear(frame_times(2, 30), vec3_values({Vec3(0, 0.3, 0), Vec3(0, 0.301, 0)}), 3));
  EXPECT_TRUE(check(rig.scene()).empty()) << dump(check(rig.scene()));
  rig.sampler(2).values[4] = 0.3011;
  EXPECT_EQ(check(rig.scene()).count("BONE_LENGTH_ANIMATED"), 1u);
}

TEST(ValidateQuality, BoneLengthIsMeasuredInMetres) {
  // Centimetre joints under an armature scaled by 0.01: 0.05 cm is 0.5 mm, 0.2 cm is 2 mm.
  Rig rig(100);
  SceneBuilder::channel(
      rig.walk(), rig.head, Path::translation,
      testing::linear(frame_times(2, 30), vec3_values({Vec3(0, 30, 0), Vec3(0, 30.05, 0)}), 3));
  EXPECT_TRUE(check(rig.scene()).empty()) << dump(check(rig.scene()));
  rig.sampler(2).values[4] = 30.2;
  const Finding f = sole(check(rig.scene()), "BONE_LENGTH_ANIMATED", Severity::warning,
                         "animations[0].channels[2]");
  EXPECT_HAS(f.message, "bone length 0.3020 m against 0.3000 m at rest, off by 0.0020 m");
}

TEST(ValidateQuality, TheTopmostMovingJointCarriesTheMotion) {
  // hips is the skin root's child here (a static root bone above it, as Fox's b_Hip_01): its
  // translation moves the skeleton. Once a joint above it moves too, it is a stretch.
  SceneBuilder b;
  const NodeId root = b.node("root");
  const NodeId hips = b.node("hips", root, trs(Vec3(0, 1, 0)));
  const NodeId spine = b.node("spine", hips, trs(Vec3(0, 0.2, 0)));
  b.skin_at_rest("body", {root, hips, spine});
  Animation& a = b.animation("crouch");
  SceneBuilder::channel(a, root, Path::translation,
                        testing::linear(frame_times(2, 30), vec3_values({Vec3(0), Vec3(0)}), 3));
  SceneBuilder::channel(
      a, hips, Path::translation,
      testing::linear(frame_times(2, 30), vec3_values({Vec3(0, 1, 0), Vec3(0, 0.7, 0.1)}), 3));
  EXPECT_TRUE(check(b.build()).empty()) << dump(check(b.build()));
  b.scene().animations[0].samplers[0].values[3] = 0.5;  // the root moves: hips' offset stretches
  const Finding f = sole(check(b.build()), "BONE_LENGTH_ANIMATED", Severity::warning,
                         "animations[0].channels[1]");
  EXPECT_HAS(f.message, "\"hips\" (nodes[1]) translation: key 1 (t=0.0333)");
}

TEST(ValidateQuality, SkinRootTranslationIsNoBone) {
  Rig rig;
  rig.sampler(0).values =
      vec3_values({Vec3(0, 1, 0), Vec3(0, 0.5, 0), Vec3(2, 1, 0), Vec3(0, 1, 3)});
  EXPECT_TRUE(check(rig.scene()).empty()) << dump(check(rig.scene()));
}

// --- SKIN_IBM_REST_MISMATCH --------------------------------------------------------------------

TEST(ValidateQuality, InverseBindMatrixOffTheRestPose) {
  Rig rig;
  Skin& skin = rig.b.scene().skins[0];
  const Mat4 bent_head =
      rig.b.rest_world(rig.head) * compose_trs(Vec3(0.0), quat_about_z_deg(10), Vec3(1.0));
  skin.inverse_bind_matrices[2] = glm::inverse(bent_head);
  const Finding f =
      sole(check(rig.scene()), "SKIN_IBM_REST_MISMATCH", Severity::warning, "skins[0]");
  EXPECT_HAS(f.message,
             "skin \"body\": 1 of 2 joints' inverse bind matrices disagree with the rest "
             "pose (above ibm_tolerance_m 0.001 or ibm_tolerance_deg 0.5); the worst is "
             "\"head\" (nodes[3]): its bind pose relative to \"spine\" (nodes[2]) differs "
             "from the rest pose by 0.0000 m and 10.00 deg");
}

TEST(ValidateQuality, InverseBindTranslationToleranceIsInMetres) {
  for (double unit : {1.0, 100.0}) {
    SCOPED_TRACE(unit);
    Rig rig(unit);
    Skin& skin = rig.b.scene().skins[0];
    auto shifted = [&](double metres) {
      return glm::inverse(rig.b.rest_world(rig.head) *
                          compose_trs(Vec3(metres * unit, 0, 0), Quat(), Vec3(1.0)));
    };
    skin.inverse_bind_matrices[2] = shifted(0.0005);
    EXPECT_TRUE(check(rig.scene()).empty()) << dump(check(rig.scene()));
    skin.inverse_bind_matrices[2] = shifted(0.002);
    const Finding f =
        sole(check(rig.scene()), "SKIN_IBM_REST_MISMATCH", Severity::warning, "skins[0]");
    EXPECT_HAS(f.message, "by 0.0020 m and 0.00 deg");
  }
}

TEST(ValidateQuality, InverseBindMatricesAcrossANonJointNodeMatch) {
  // spine -> helper (not a joint, turned and scaled) -> head: the bind pose spans both.
  SceneBuilder b;
  const NodeId hips = b.node("hips", NodeId(), trs(Vec3(0, 1, 0)));
  const NodeId spine = b.node("spine", hips, trs(Vec3(0, 0.2, 0), quat_about_z_deg(30)));
  const NodeId helper =
      b.node("helper", spine, trs(Vec3(0.1, 0, 0), quat_about_z_deg(-50), Vec3(2.0)));
  const NodeId head =
      b.matrix_node("head", helper, compose_trs(Vec3(0, 0.15, 0), quat_about_z_deg(5), Vec3(0.5)));
  b.skin_at_rest("body", {head, spine, hips});  // any order
  EXPECT_TRUE(check(b.build()).empty()) << dump(check(b.build()));
  b.scene().nodes[static_cast<std::size_t>(helper.value)].rotation = quat_about_z_deg(-49);
  const Finding f = sole(check(b.build()), "SKIN_IBM_REST_MISMATCH", Severity::warning, "skins[0]");
  EXPECT_HAS(f.message, "1 of 2 joints");
  EXPECT_HAS(f.message, "\"head\" (nodes[3]): its bind pose relative to \"spine\" (nodes[1])");
  EXPECT_HAS(f.message, "1.00 deg");
}

// --- ANIMATION_TARGET_NOT_JOINT ----------------------------------------------------------------

TEST(ValidateQuality, ChannelOnANodeBetweenJoints) {
  SceneBuilder b;
  const NodeId armature = b.node("armature");
  const NodeId hips = b.node("hips", armature, trs(Vec3(0, 1, 0)));
  const NodeId pivot = b.node("pivot", hips, trs(Vec3(0, 0.1, 0)));
  const NodeId spine = b.node("spine", pivot, trs(Vec3(0, 0.1, 0)));
  const NodeId hand = b.node("hand", spine, trs(Vec3(0, 0.5, 0)));
  const NodeId socket = b.node("socket", hand, trs(Vec3(0, 0.1, 0)));
  b.skin_at_rest("body", {hips, spine, hand});
  Animation& a = b.animation("idle");
  for (NodeId n : {armature, socket, pivot})
    SceneBuilder::channel(a, n, Path::rotation, Rig::rotation({0, 10}));
  const Finding f = sole(check(b.build()), "ANIMATION_TARGET_NOT_JOINT", Severity::warning,
                         "animations[0].channels[2]");
  EXPECT_HAS(f.message,
             "animation \"idle\", \"pivot\" (nodes[2]) rotation: the node is not a joint "
             "of skin \"body\" (skins[0]) but lies between its joints \"hips\" (nodes[1]) "
             "and \"spine\" (nodes[3])");
}

TEST(ValidateQuality, ANodeBetweenTwoSkinsIsNotInsideEither) {
  // A sword with its own skin, held in a socket under the hand: the socket may move.
  SceneBuilder b;
  const NodeId hips = b.node("hips");
  const NodeId hand = b.node("hand", hips, trs(Vec3(0, 0.5, 0)));
  const NodeId socket = b.node("socket", hand, trs(Vec3(0, 0.1, 0)));
  const NodeId blade = b.node("blade", socket, trs(Vec3(0, 0.1, 0)));
  const NodeId tip = b.node("tip", blade, trs(Vec3(0, 0.8, 0)));
  b.skin_at_rest("body", {hips, hand});
  b.skin_at_rest("sword", {blade, tip});
  SceneBuilder::channel(b.animation("swing"), socket, Path::rotation, Rig::rotation({0, 10}));
  EXPECT_TRUE(check(b.build()).empty()) << dump(check(b.build()));
}

// --- policy ------------------------------------------------------------------------------------

TEST(ValidateQualityPolicy, AnimationTooShortOrLong) {
  Rig rig;  // "walk" ends at 0.1 s
  rig.walk().source_index = 2;
  ValidateRules rules;
  rules.min_duration_s = 0.5;
  Finding f =
      sole(check(rig.scene(), rules), "ANIMATION_TOO_SHORT", Severity::error, "animations[2]");
  EXPECT_HAS(f.message,
             "animation \"walk\" lasts 0.1000 s (last key time), below min_duration_s 0.5");
  rules.min_duration_s = 0.1;  // at the boundary
  EXPECT_TRUE(check(rig.scene(), rules).empty()) << dump(check(rig.scene(), rules));

  rules = {};
  rules.max_duration_s = 0.05;
  f = sole(check(rig.scene(), rules), "ANIMATION_TOO_LONG", Severity::error, "animations[2]");
  EXPECT_HAS(f.message,
             "animation \"walk\" lasts 0.1000 s (last key time), above max_duration_s 0.05");
  rules.max_duration_s = 0.1;
  EXPECT_TRUE(check(rig.scene(), rules).empty()) << dump(check(rig.scene(), rules));
}

TEST(ValidateQualityPolicy, DurationIsTheLastKeyTime) {
  Rig rig;
  for (int c = 0; c < 2; ++c) rig.sampler(c).times = frame_times(4, 30, 1.0);  // 1.0 .. 1.1 s
  ValidateRules rules;
  rules.max_duration_s = 1.0;
  const Finding f =
      sole(check(rig.scene(), rules), "ANIMATION_TOO_LONG", Severity::error, "animations[0]");
  EXPECT_HAS(f.message, "lasts 1.1000 s");
}

TEST(ValidateQualityPolicy, RequiredAnimationMissing) {
  Rig rig;
  ValidateRules rules;
  rules.required_animations = {"walk", "run"};
  const Finding f =
      sole(check(rig.scene(), rules), "ANIMATION_MISSING", Severity::error, "animations");
  EXPECT_HAS(f.message, "no animation named \"run\" (required_animations); the file has \"walk\"");
}

TEST(ValidateQualityPolicy, SkinWithTooManyJoints) {
  Rig rig;
  ValidateRules rules;
  rules.max_joints = 3;
  EXPECT_TRUE(check(rig.scene(), rules).empty());
  rules.max_joints = 2;
  const Finding f =
      sole(check(rig.scene(), rules), "SKIN_TOO_MANY_JOINTS", Severity::error, "skins[0]");
  EXPECT_HAS(f.message, "skin \"body\" has 3 joints, above max_joints 2");
}

TEST(ValidateQualityPolicy, JointNameMustMatchWhole) {
  Rig rig;
  rig.b.scene().nodes[2].name = "spine_01";
  rig.b.skin("copy", {rig.spine});  // in two skins: reported once
  ValidateRules rules;
  rules.joint_name_pattern = "[a-z]+";  // "spine" of "spine_01" matches, but not the whole name
  const Finding f =
      sole(check(rig.scene(), rules), "JOINT_NAME_MISMATCH", Severity::warning, "nodes[2]");
  EXPECT_HAS(f.message,
             "joint \"spine_01\" (nodes[2]) does not match joint_name_pattern \"[a-z]+\"");
  rules.joint_name_pattern = "[a-z]+(_[0-9]+)?";
  EXPECT_TRUE(check(rig.scene(), rules).empty());
}

TEST(ValidateQualityPolicy, AnimationNameMustMatch) {
  Rig rig;
  ValidateRules rules;
  rules.animation_name_pattern = "[A-Z][a-z]+";
  const Finding f = sole(check(rig.scene(), rules), "ANIMATION_NAME_MISMATCH", Severity::warning,
                         "animations[0]");
  EXPECT_HAS(f.message, "animation \"walk\" does not match animation_name_pattern \"[A-Z][a-z]+\"");
}

TEST(ValidateQualityPolicy, AnInvalidPatternSkipsItsCheck) {
  Rig rig;
  ValidateRules rules;
  rules.joint_name_pattern = "([a-z";
  rules.animation_name_pattern = "*walk";
  EXPECT_TRUE(check(rig.scene(), rules).empty()) << dump(check(rig.scene(), rules));
}

// --- rig size ----------------------------------------------------------------------------------

// The Rig's joints stand 0.5 m tall along +Y only (x = z = 0), so its height is 0.5 m however
// skeleton_height() measures it (the +Y extent or the box diagonal); the armature's scale makes
// the whole rig bigger or smaller.
Scene rig_scaled(double scale) {
  Rig rig;
  rig.b.scene().nodes[static_cast<std::size_t>(rig.armature.value)].scale = Vec3(scale);
  return rig.scene();
}

TEST(ValidateQuality, ARigInCentimetresIsImplausiblyTall) {
  const Finding f = sole(check(rig_scaled(100)), "RIG_SIZE_IMPLAUSIBLE", Severity::warning, "skins");
  EXPECT_HAS(f.message, "the rig is 50 units tall in its rest pose");
  EXPECT_HAS(f.message, "above max_rig_height_m 20");
  EXPECT_HAS(f.message, "likely in centimetres (0.5 m)");
  EXPECT_HAS(f.message, "100 times tighter");
}

TEST(ValidateQuality, ARigInMillimetresIsNamedSo) {
  const Finding f = sole(check(rig_scaled(3400)), "RIG_SIZE_IMPLAUSIBLE", Severity::warning, "skins");
  EXPECT_HAS(f.message, "1700 units tall");
  EXPECT_HAS(f.message, "likely in millimetres (1.7 m)");
}

TEST(ValidateQuality, ATinyRigIsImplausibleToo) {
  const Finding f = sole(check(rig_scaled(0.01)), "RIG_SIZE_IMPLAUSIBLE", Severity::warning, "skins");
  EXPECT_HAS(f.message, "0.005 units tall");
  EXPECT_HAS(f.message, "below min_rig_height_m 0.01");
  EXPECT_HAS(f.message, "likely scaled down by 100");
}

TEST(ValidateQuality, RigSizeThresholdsComeFromTheRulesAndZeroTurnsThemOff) {
  EXPECT_TRUE(check(rig_scaled(1)).empty());
  ValidateRules rules;
  rules.max_rig_height_m = 0.4;
  const Finding f = sole(check(rig_scaled(1), rules), "RIG_SIZE_IMPLAUSIBLE", Severity::warning, "skins");
  EXPECT_HAS(f.message, "above max_rig_height_m 0.4");
  rules.max_rig_height_m = 0.5;  // at the threshold: no finding
  EXPECT_TRUE(check(rig_scaled(1), rules).empty()) << dump(check(rig_scaled(1), rules));
  rules = {};
  rules.min_rig_height_m = 0.6;
  sole(check(rig_scaled(1), rules), "RIG_SIZE_IMPLAUSIBLE", Severity::warning, "skins");
  rules = {};
  rules.max_rig_height_m = 0;
  rules.min_rig_height_m = 0;
  EXPECT_TRUE(check(rig_scaled(100), rules).empty());
  EXPECT_TRUE(check(rig_scaled(0.01), rules).empty());
}

TEST(ValidateQuality, RigSizeNeedsASkin) {
  Rig rig;
  rig.b.scene().nodes[static_cast<std::size_t>(rig.armature.value)].scale = Vec3(1000);
  Scene scene = rig.scene();
  scene.skins.clear();
  for (Node& n : scene.nodes) n.skin = -1;
  EXPECT_EQ(check(scene).count("RIG_SIZE_IMPLAUSIBLE"), 0u);
}

// --- the corpus --------------------------------------------------------------------------------

const std::filesystem::path& kCorpus = skelpipe::testing::corpus_dir();

// Every asset's main file (tests/io/corpus_test.cc checks they are the corpus's files).
std::vector<std::filesystem::path> corpus_files() { return skelpipe::testing::corpus_main_files(); }

TEST(ValidateQualityCorpus, NoErrorsUnderTheDefaultRules) {
  const std::vector<std::filesystem::path> files = corpus_files();
  ASSERT_GE(files.size(), 28u) << kCorpus;
  for (const std::filesystem::path& file : files) {
    SCOPED_TRACE(file.string());
    auto asset = io::read_gltf(file);
    ASSERT_TRUE(asset) << asset.error().message();
    Findings findings(1000);
    check_quality(*asset, ValidateRules{}, findings);
    EXPECT_FALSE(findings.has_errors()) << dump(findings);
    // Judgement calls the defaults encode (see validate_quality.cc):
    const std::string name = file.parent_path().filename().string();
    // PAB_* bake a scale channel of 1 on every joint: that is no animated scale.
    EXPECT_EQ(findings.count("JOINT_SCALE_ANIMATED"), 0u) << dump(findings);
    // Fox is modelled in centimetres (60.7 "m" tall); every other rig is in metres.
    EXPECT_EQ(findings.count("RIG_SIZE_IMPLAUSIBLE"), name.starts_with("Fox") ? 1u : 0u) << dump(findings);
    if (name.starts_with("Fox")) {
      EXPECT_HAS(first_of(findings, "RIG_SIZE_IMPLAUSIBLE").message, "likely in centimetres");
    }
    // Fox's b_Hip_01 moves below a static root bone: it carries the motion, it is no bone.
    if (name.starts_with("Fox")) {
      EXPECT_EQ(findings.count("BONE_LENGTH_ANIMATED"), 0u) << dump(findings);
    }
    // These rigs are bound in their rest pose (centimetre joints under a 0.01 armature, SHORT-
    // quantised gltfpack data): a mismatch would be a false positive.
    if (name.starts_with("PAB") || name.starts_with("CMU") || name.starts_with("Fox")) {
      EXPECT_EQ(findings.count("SKIN_IBM_REST_MISMATCH"), 0u) << dump(findings);
    }
  }
}

}  // namespace
}  // namespace skelpipe
