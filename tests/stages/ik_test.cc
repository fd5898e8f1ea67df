// The `ik` stage on a small built scene: a pelvis with two two-bone legs, moved forward by a root
// translation that makes planted feet slide. Measured by sampling the output clip again
// (sample_clip), never from the stage's own figures, except where a figure is what is tested.
#include "skelpipe/stages/ik.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <yaml-cpp/yaml.h>

#include "skelpipe/math/euler.h"
#include "skelpipe/math/so3.h"
#include "skelpipe/model/written_keys.h"
#include "skelpipe/sample/clip_frames.h"
#include "skelpipe/sample/pose.h"
#include "stages/yaml_options.h"
#include "support/count_allocations.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::SceneBuilder;
using testing::trs;

constexpr double kFps = 30;
constexpr std::size_t kFrames = 61;  // 2 s
constexpr double kSlideM = 0.1;      // the pelvis moves this far forward (+X) over the clip

struct Legs {
  Scene scene;
  NodeId pelvis, spine, prop;
  NodeId up[2], leg[2], foot[2];  // left, right
};

Quat about_x(double rad) { return So3::from_angle_axis(rad, Vec3(1, 0, 0)).quat(); }

// Pelvis at 0.85 m (at x = `x`), legs of 2 x 0.45 m bent at the knee (hip -20 deg, knee +40 deg
// about X), so the feet stand at the floor; the pelvis slides `slide_m` forward with the legs'
// rotations still, so the feet slide with it. A spine with its own rotation keys. The nodes, a
// skin over them named `skin`, and their channels in `a`.
Legs add_rig(SceneBuilder& b, Animation& a, const std::string& skin, double x, double slide_m, std::size_t frames) {
  Legs out;
  out.pelvis = b.node("Pelvis", NodeId(), trs(Vec3(x, 0.85, 0)));
  out.spine = b.node("Spine", out.pelvis, trs(Vec3(0, 0.1, 0)));
  const char* side[2] = {"Left", "Right"};
  for (int s = 0; s < 2; ++s) {
    out.up[s] = b.node(std::string(side[s]) + "UpLeg", out.pelvis, trs(Vec3(s == 0 ? 0.1 : -0.1, 0, 0), about_x(-0.35)));
    out.leg[s] = b.node(std::string(side[s]) + "Leg", out.up[s], trs(Vec3(0, -0.45, 0), about_x(0.7)));
    out.foot[s] = b.node(std::string(side[s]) + "Foot", out.leg[s], trs(Vec3(0, -0.45, 0), about_x(-0.35)));
  }
  b.skin(skin, {out.pelvis, out.spine, out.up[0], out.leg[0], out.foot[0], out.up[1], out.leg[1], out.foot[1]});
  const std::vector<double> times = testing::frame_times(frames, kFps);
  std::vector<double> pelvis, spine;
  for (std::size_t f = 0; f < frames; ++f) {
    const double u = static_cast<double>(f) / static_cast<double>(frames - 1);
    pelvis.insert(pelvis.end(), {x + slide_m * u, 0.85, 0});
    const Quat q = So3::from_angle_axis(0.2 * std::sin(6 * u), Vec3(0, 1, 0)).quat();
    spine.insert(spine.end(), {q.x, q.y, q.z, q.w});
  }
  SceneBuilder::channel(a, out.pelvis, Path::translation, testing::linear(times, pelvis, 3));
  SceneBuilder::channel(a, out.spine, Path::rotation, testing::linear(times, spine, 4));
  return out;
}

// The rig of add_rig in animation "walk", skin "body", and an unrelated prop node.
Legs legs(double slide_m = kSlideM, std::size_t frames = kFrames) {
  SceneBuilder b;
  Animation& a = b.animation("walk");
  Legs out = add_rig(b, a, "body", 0, slide_m, frames);
  out.prop = b.node("Prop", NodeId(), trs(Vec3(0.3, 0.2, 0.4)));
  out.scene = b.build();
  return out;
}

IkConstraint lock(const std::string& foot, const std::string& root, std::vector<NumberRange> frames = {}) {
  IkConstraint c;
  c.kind = IkConstraintKind::lock_contacts;
  c.effector = foot;
  c.chain_root = root;
  c.orientation = true;
  c.contact_frames = std::move(frames);
  return c;
}

IkOptions two_feet(std::vector<NumberRange> left = {{15, 45}}, std::vector<NumberRange> right = {{10, 50}}) {
  IkOptions o;
  o.constraints = {lock("LeftFoot", "LeftUpLeg", std::move(left)), lock("RightFoot", "RightUpLeg", std::move(right))};
  return o;
}

ClipFrames sampled(const Scene& scene, std::vector<NodeId> nodes) {
  ClipFrames out;
  const std::vector<double> t = testing::frame_times(kFrames, kFps);
  sample_clip(scene, &scene.animations[0], t, nodes, out);
  return out;
}

double max_horizontal_slide(const ClipFrames& c, std::size_t node, std::size_t first, std::size_t last) {
  double worst = 0;
  const Vec3 start = c.world_position[c.at(first, node)];
  for (std::size_t f = first; f <= last; ++f) {
    const Vec3 d = c.world_position[c.at(f, node)] - start;
    worst = std::max(worst, std::hypot(d.x, d.z));
  }
  return worst;
}

const Channel* channel_of(const Animation& a, NodeId node, Path path) {
  for (const Channel& c : a.channels)
    if (c.node == node && c.path == path) return &c;
  return nullptr;
}

// The left foot reaching `target` (a joint's track, or its pose at one time).
IkConstraint left_foot_reach(IkTargetKind kind) {
  IkConstraint c;
  c.kind = IkConstraintKind::reach;
  c.effector = "LeftFoot";
  c.chain_root = "LeftUpLeg";
  c.target = kind;
  return c;
}

// `c` solved alone on `s` (the report into `report`), and the left foot of the result sampled.
ClipFrames left_foot_after(Legs& s, const IkConstraint& c, IkReport& report) {
  IkOptions o;
  o.constraints = {c};
  auto solved = apply_ik(s.scene, o);
  EXPECT_TRUE(solved) << solved.error().message();
  if (solved) report = std::move(*solved);
  return sampled(s.scene, {s.foot[0]});
}

TEST(Ik, LockingBothFeetHoldsThemWithinAMillimetreDuringTheirContacts) {
  Legs s = legs();
  const ClipFrames before = sampled(s.scene, {s.foot[0], s.foot[1]});
  ASSERT_GT(max_horizontal_slide(before, 0, 15, 45), 0.04) << "the source slides: the test means something";
  auto report = apply_ik(s.scene, two_feet());
  ASSERT_TRUE(report) << report.error().message();
  const ClipFrames after = sampled(s.scene, {s.foot[0], s.foot[1]});
  EXPECT_LE(max_horizontal_slide(after, 0, 15, 45), 1e-3);
  EXPECT_LE(max_horizontal_slide(after, 1, 10, 50), 1e-3);
  ASSERT_EQ(report->animations.size(), 1u);
  const IkAnimationReport& a = report->animations[0];
  ASSERT_EQ(a.constraints.size(), 2u);
  EXPECT_EQ(a.constraints[0].frames_constrained, 31u) << "the contact's frames, solved";
  EXPECT_EQ(a.constraints[0].frames_blended, 4u)
      << "2 blend frames on each side (the window's first frame, 0.1 s out, has w = 0)";
  EXPECT_GT(a.constraints[0].slide_before_m, 0.04);
  EXPECT_LE(a.constraints[0].slide_after_m, 1e-3);
  EXPECT_EQ(a.constraints[0].frames_out_of_reach, 0u);
  EXPECT_TRUE(report->warnings.empty());
}

TEST(Ik, JointsOutsideTheChainsKeepTheirChannelsByteForByte) {
  Legs s = legs();
  const Animation source = s.scene.animations[0];
  auto report = apply_ik(s.scene, two_feet());
  ASSERT_TRUE(report) << report.error().message();
  const Animation& out = s.scene.animations[0];
  for (NodeId n : {s.pelvis, s.spine})
    for (Path p : {Path::translation, Path::rotation}) {
      const Channel* was = channel_of(source, n, p);
      const Channel* is = channel_of(out, n, p);
      ASSERT_EQ(was == nullptr, is == nullptr);
      if (was) {
        EXPECT_EQ(source.samplers[static_cast<std::size_t>(was->sampler)], out.samplers[static_cast<std::size_t>(is->sampler)]);
      }
    }
  EXPECT_EQ(channel_of(out, s.prop, Path::rotation), nullptr);
  // The legs' joints turned and got channels.
  EXPECT_NE(channel_of(out, s.up[0], Path::rotation), nullptr);
  EXPECT_NE(channel_of(out, s.leg[0], Path::rotation), nullptr);
}

TEST(Ik, SolvingAllocatesNothingPerFrame) {
  // Two contacts (with their blend windows) ending 15 and 10 frames before the end of a clip of
  // 61 and of 601 frames: the heap allocations of apply_ik (per clip: sampling, tracks, keys)
  // must not grow with the frames solved.
  auto allocations = [](std::size_t frames) {
    Legs s = legs(kSlideM, frames);
    const double last = static_cast<double>(frames - 1);
    IkOptions o = two_feet({{15, last - 15}}, {{10, last - 10}});
    g_allocations = 0;
    g_counting = true;
    auto report = apply_ik(s.scene, o);
    g_counting = false;
    EXPECT_TRUE(report);
    EXPECT_GE(report->animations[0].frames_solved, frames - 24);
    return g_allocations.load();
  };
  const long short_clip = allocations(61), long_clip = allocations(601);
  EXPECT_EQ(long_clip, short_clip);
  EXPECT_GT(short_clip, 0) << "the counter counts";
}

TEST(Ik, OnlyJointsThatTurnGetNewChannels) {
  // Without orientation nothing asks the feet themselves to turn: hips and knees do.
  Legs s = legs();
  IkOptions o = two_feet();
  for (IkConstraint& c : o.constraints) c.orientation = false;
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  const Animation& out = s.scene.animations[0];
  for (int side = 0; side < 2; ++side) {
    EXPECT_NE(channel_of(out, s.up[side], Path::rotation), nullptr);
    EXPECT_NE(channel_of(out, s.leg[side], Path::rotation), nullptr);
    EXPECT_EQ(channel_of(out, s.foot[side], Path::rotation), nullptr);
  }
  std::vector<std::string> moved = report->animations[0].moved_joints;
  std::sort(moved.begin(), moved.end());
  EXPECT_EQ(moved, (std::vector<std::string>{"LeftLeg", "LeftUpLeg", "RightLeg", "RightUpLeg"}));
}

TEST(Ik, FramesOutsideContactsAndBlendWindowsAreLeftAsTheyWere) {
  Legs s = legs();
  const Scene source = s.scene;
  // Left foot only: contact frames 20..40, blend 0.1 s (3 frames) on each side.
  IkOptions o;
  o.constraints = {lock("LeftFoot", "LeftUpLeg", {{20, 40}})};
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  const std::vector<NodeId> nodes = {s.up[0], s.leg[0], s.foot[0], s.up[1], s.leg[1], s.foot[1]};
  const ClipFrames was = sampled(source, nodes), is = sampled(s.scene, nodes);
  double outside = 0, inside = 0;
  for (std::size_t f = 0; f < kFrames; ++f)
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const double d = glm::length(was.world_position[was.at(f, k)] - is.world_position[is.at(f, k)]);
      const bool constrained = f >= 17 && f <= 43 && k < 3;
      (constrained ? inside : outside) = std::max(constrained ? inside : outside, d);
    }
  EXPECT_LT(outside, 1e-6) << "float32 rounding of the keys at most";
  EXPECT_GT(inside, 0.01) << "the locked frames did move";
  EXPECT_EQ(channel_of(s.scene.animations[0], s.up[1], Path::rotation), nullptr) << "the right leg was not touched";
}

TEST(Ik, AReachTargetFromAnotherFrameConvergesToATenthOfAMillimetre) {
  Legs s = legs();
  const double t = 1.0;
  const ClipFrames before = sampled(s.scene, {s.foot[0]});
  const Vec3 goal = before.world_position[before.at(30, 0)];  // frame 30 is t = 1 s
  IkConstraint c = left_foot_reach(IkTargetKind::joint);
  c.target_name = "LeftFoot";
  c.target_time_s = t;
  IkReport report;
  const ClipFrames after = left_foot_after(s, c, report);
  double worst = 0, moved = 0;
  for (std::size_t f = 0; f < kFrames; ++f) {
    worst = std::max(worst, glm::length(after.world_position[after.at(f, 0)] - goal));
    moved = std::max(moved, glm::length(before.world_position[before.at(f, 0)] - goal));
  }
  EXPECT_GT(moved, 0.04);
  EXPECT_LE(worst, 1e-4);
  EXPECT_EQ(report.animations.at(0).constraints[0].frames_constrained, kFrames);
  EXPECT_TRUE(report.warnings.empty());
}

IkOptions unreachable(bool strict) {
  IkOptions o;
  IkConstraint c = left_foot_reach(IkTargetKind::position);
  c.target_position = Vec3(0.1, -2, 0);  // 2.85 m below the hip at rest; the leg is 0.9 m
  c.frames_s = {{0.5, 1.0}, {1.5, 1.6}};
  o.constraints = {c};
  o.strict = strict;
  return o;
}

TEST(Ik, AnUnreachableTargetEndsAtTheClosestPointAndIsReportedOncePerRunWithTheDistance) {
  Legs s = legs();
  auto report = apply_ik(s.scene, unreachable(false));
  ASSERT_TRUE(report) << report.error().message();
  ASSERT_EQ(report->warnings.size(), 2u) << "one per contiguous run";
  const IkWarning& w = report->warnings[0];
  EXPECT_EQ(w.code, "IK_UNREACHABLE");
  EXPECT_EQ(w.path, "animations[0]");
  ASSERT_TRUE(w.time_s);
  EXPECT_NEAR(*w.time_s, 0.5, 1e-9);
  // The straight leg points at the target: it ends 0.9 m from the hip, the rest is short.
  const ClipFrames after = sampled(s.scene, {s.up[0], s.foot[0]});
  const std::size_t f = 20;  // t = 0.667 s
  const Vec3 hip = after.world_position[after.at(f, 0)], foot = after.world_position[after.at(f, 1)];
  const Vec3 target(0.1, -2, 0);
  EXPECT_NEAR(glm::length(foot - hip), 0.9, 1e-4);
  EXPECT_NEAR(glm::dot(glm::normalize(foot - hip), glm::normalize(target - hip)), 1, 1e-6);
  // The first run (0.5 .. 1 s): its largest distance left, in the message.
  double short_by = 0;
  for (std::size_t g = 15; g <= 30; ++g)
    short_by = std::max(short_by, glm::length(target - after.world_position[after.at(g, 0)]) - 0.9);
  char expected[64];
  std::snprintf(expected, sizeof expected, "effector LeftFoot, %.3g m short", short_by);  // metres above 1 m
  EXPECT_EQ(w.message, expected);
  double worst = short_by;  // and the second run, 1.5 .. 1.6 s (frames 45 .. 48)
  for (std::size_t g = 45; g <= 48; ++g)
    worst = std::max(worst, glm::length(target - after.world_position[after.at(g, 0)]) - 0.9);
  EXPECT_NEAR(report->animations[0].constraints[0].residual_after_max_m, worst, 1e-4);
  EXPECT_EQ(report->animations[0].constraints[0].frames_out_of_reach,
            report->animations[0].constraints[0].frames_constrained);
}

TEST(Ik, StrictTurnsAnUnreachableTargetIntoAnErrorAndLeavesTheSceneAsItWas) {
  Legs s = legs();
  const Scene source = s.scene;
  auto report = apply_ik(s.scene, unreachable(true));
  ASSERT_FALSE(report);
  const std::string m = report.error().message();
  EXPECT_NE(m.find("IK_UNREACHABLE at t=0.5 s"), std::string::npos) << m;
  EXPECT_NE(m.find("effector LeftFoot"), std::string::npos) << m;
  EXPECT_EQ(s.scene.animations[0], source.animations[0]);
}

TEST(Ik, JointLimitsHoldAtEverySolvedFrame) {
  Legs s = legs();
  IkOptions o = two_feet({{0, 60}}, {{0, 60}});
  // The hip (at rest -20.05 deg about X) may swing about X only within [-19, -15] deg, and
  // hardly about Y and Z.
  IkJointLimit lim;
  lim.joint = "LeftUpLeg";
  lim.sequence = *EulerSequence::parse("XYZ");
  lim.min_deg = Vec3(-19, -0.5, -0.5);
  lim.max_deg = Vec3(-15, 0.5, 0.5);
  o.limits = {lim};
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  EXPECT_GE(report->animations[0].joints_at_limit, 1);
  const ClipFrames after = sampled(s.scene, {s.up[0]});
  const double eps = 1e-4;  // float32 keys
  double lowest = 1e9, highest = -1e9;
  for (std::size_t f = 0; f < kFrames; ++f) {
    const EulerDecomposition e = so3_to_euler(lim.sequence, So3::from_quat(after.rotation[after.at(f, 0)]));
    const Vec3 deg = e.angles * (180 / std::numbers::pi);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(deg[i], lim.min_deg[i] - eps) << "frame " << f << " angle " << i;
      EXPECT_LE(deg[i], lim.max_deg[i] + eps) << "frame " << f << " angle " << i;
    }
    lowest = std::min(lowest, deg[0]);
    highest = std::max(highest, deg[0]);
  }
  EXPECT_LT(lowest, -18.99) << "the limit was needed (the source pose is beyond it)";
}

TEST(Ik, JointLimitsHoldEvenWhereTheTargetNeedsNoStep) {
  // The foot reaching its own track: nothing to solve, but the source hip (-20.05 deg about X)
  // is beyond the limit, so the solved frames are still brought within it.
  Legs s = legs();
  IkOptions o;
  IkConstraint c = left_foot_reach(IkTargetKind::joint);
  c.target_name = "LeftFoot";
  c.frames_s = {{0.5, 1.0}};
  o.constraints = {c};
  IkJointLimit lim;
  lim.joint = "LeftUpLeg";
  lim.min_deg = Vec3(-19, -180, -180);
  lim.max_deg = Vec3(0, 180, 180);
  o.limits = {lim};
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  const ClipFrames after = sampled(s.scene, {s.up[0]});
  for (std::size_t f = 15; f <= 30; ++f) {
    const EulerDecomposition e = so3_to_euler(lim.sequence, So3::from_quat(after.rotation[after.at(f, 0)]));
    EXPECT_GE(e.angles[0] * 180 / std::numbers::pi, -19 - 1e-4) << "frame " << f;
  }
}

TEST(Ik, JointLimitsHoldAtFramesWhereNothingIsSolved) {
  // The left foot is locked over frames 20..40 only; the right leg's chain is in a reach
  // constraint that is never active (its times lie after the clip). The right hip's source pose
  // (-20.05 deg about X) is beyond its limit [-19, -15]: it is clamped at every frame, solved or
  // not, and the clamps of those start poses are counted and named.
  Legs s = legs();
  IkOptions o;
  IkConstraint never = left_foot_reach(IkTargetKind::position);
  never.effector = "RightFoot";
  never.chain_root = "RightUpLeg";
  never.frames_s = {{10, 11}};
  o.constraints = {lock("LeftFoot", "LeftUpLeg", {{20, 40}}), never};
  IkJointLimit lim;
  lim.joint = "RightUpLeg";
  lim.min_deg = Vec3(-19, -180, -180);
  lim.max_deg = Vec3(-15, 180, 180);
  o.limits = {lim};
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  const IkAnimationReport& a = report->animations[0];
  EXPECT_EQ(a.constraints[1].frames_constrained, 0u);
  EXPECT_EQ(a.joints_at_limit, 1);
  EXPECT_EQ(a.limited_joints, std::vector<std::string>{"RightUpLeg"});
  EXPECT_EQ(a.frames_clamped_unsolved, kFrames - a.constraints[0].frames_constrained);
  const ClipFrames after = sampled(s.scene, {s.up[1]});
  for (std::size_t f = 0; f < kFrames; ++f) {
    const EulerDecomposition e = so3_to_euler(lim.sequence, So3::from_quat(after.rotation[after.at(f, 0)]));
    EXPECT_GE(e.angles[0] * 180 / std::numbers::pi, -19 - 1e-4) << "frame " << f;
  }
}

// The weight w of a blend window at its frames from `far` (w = 0) to `edge` (w = 1), as the
// header's schedule puts it: water filling of the edge displacement's largest angle `angle` over
// the window's intervals, each moving at the source chain's fastest local angular speed there
// (measured on `src`, nodes 0 .. joints - 1, by the test). Indexed by frame.
std::vector<double> window_weights(const ClipFrames& src, std::size_t joints, std::size_t edge, std::size_t far,
                                   double angle) {
  const double dt = 1 / kFps;
  const std::size_t n = edge > far ? edge - far : far - edge;
  std::vector<double> step(n, dt), speed(n, 0.0), dw(n);
  for (std::size_t k = 0; k < n; ++k) {  // interval k: far end first
    const std::size_t f0 = edge > far ? far + k : far - k - 1;
    for (std::size_t j = 0; j < joints; ++j) {
      const So3 a = So3::from_quat(src.rotation[src.at(f0, j)]), b = So3::from_quat(src.rotation[src.at(f0 + 1, j)]);
      speed[k] = std::max(speed[k], (b * a.inverse()).angle() / dt);
    }
  }
  ik_release_schedule(step, speed, angle, dw);
  std::vector<double> w(std::max(edge, far) + 1, 0.0);
  double sum = 0;
  for (std::size_t k = 0; k < n; ++k) {
    sum += dw[k];
    w[edge > far ? far + k + 1 : far - k - 1] = sum;
  }
  return w;
}

// In the blend windows each chain joint eases the displacement solved at the contact's nearer
// edge e in the tangent space: q(f) = exp(sum_h w_h(f) log d_h) q_src(f), d_h = q(e_h) q_src(e_h)^-1
// (local rotations), summed where the windows of two contacts overlap. So a joint's turn from
// frame to frame is at most the source's plus |sum_h (w_h(f+1) - w_h(f)) log d_h|, whatever the
// leg's extension, and the windows meet the contacts continuously.
TEST(Ik, BlendWindowsEaseTheEdgesDisplacementsInJointSpace) {
  Legs s = legs(1.6);  // the feet slide 27 mm per frame
  const Scene source = s.scene;
  IkOptions o;
  o.constraints = {lock("LeftFoot", "LeftUpLeg", {{0, 8}, {14, 22}})};
  o.constraints[0].blend_s = 0.2;  // 6 frames: the windows overlap between the contacts
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  EXPECT_EQ(report->animations[0].constraints[0].frames_blended, 10u) << "9..13, 23..27";
  const std::vector<NodeId> chain = {s.up[0], s.leg[0], s.foot[0]};
  const ClipFrames was = sampled(source, chain), is = sampled(s.scene, chain);
  auto src = [&](std::size_t f, std::size_t j) { return So3::from_quat(was.rotation[was.at(f, j)]); };
  auto out = [&](std::size_t f, std::size_t j) { return So3::from_quat(is.rotation[is.at(f, j)]); };
  // The windows: after contact a (edge 8, far end 14), before contact b (edge 14, far end 8),
  // after b (edge 22, far end 28: 0.2 s on).
  const std::size_t edge[3] = {8, 14, 22}, far[3] = {14, 8, 28};
  Vec3 d[3][3];  // [window][joint]
  std::vector<double> weights[3];
  double largest_displacement = 0;
  for (int h = 0; h < 3; ++h) {
    double angle = 0;
    for (std::size_t j = 0; j < chain.size(); ++j) {
      d[h][j] = (out(edge[h], j) * src(edge[h], j).inverse()).log();
      angle = std::max(angle, glm::length(d[h][j]));
    }
    largest_displacement = std::max(largest_displacement, angle);
    weights[h] = window_weights(was, chain.size(), edge[h], far[h], angle);
  }
  auto weight = [&](int h, std::size_t f) {
    const std::size_t lo = std::min(edge[h], far[h]), hi = std::max(edge[h], far[h]);
    return f > lo && f < hi ? weights[h][f] : 0.0;
  };
  double worst_excess = -1, worst_mismatch = 0;
  for (std::size_t j = 0; j < chain.size(); ++j) {
    auto eased = [&](std::size_t f) {  // at a window's frame, or the edges' own displacement
      Vec3 a(0.0);
      for (int h = 0; h < 3; ++h) a += f == edge[h] ? d[h][j] : weight(h, f) * d[h][j];
      return a;
    };
    for (std::size_t f = 8; f + 1 < kFrames; ++f) {
      const bool held = f <= 8 || (f >= 14 && f <= 22);
      if (!held)  // the window's frames are the eased displacement, exactly (float32 keys)
        worst_mismatch = std::max(worst_mismatch, (out(f, j) * (So3::exp(eased(f)) * src(f, j)).inverse()).angle());
      const double source_step = (src(f + 1, j) * src(f, j).inverse()).angle();
      const double step = (out(f + 1, j) * out(f, j).inverse()).angle();
      // Held frames have their own solution; the bound is for the steps to, from and in a window.
      if (held && (f + 1 <= 8 || (f + 1 >= 14 && f + 1 <= 22))) continue;
      const double bound = source_step + glm::length(eased(f + 1) - eased(f));
      EXPECT_LE(step, bound + 1e-5) << "joint " << j << ", frames " << f << ".." << f + 1;
      worst_excess = std::max(worst_excess, step - bound);
    }
  }
  ASSERT_GT(largest_displacement, 0.05) << "the displacements are large: the test means something";
  EXPECT_LT(worst_mismatch, 1e-5);
  EXPECT_LT(worst_excess, 1e-5);
  const ClipFrames feet = sampled(s.scene, {s.foot[0]});
  EXPECT_LE(max_horizontal_slide(feet, 0, 14, 22), 1e-3) << "the second contact is held";
}

// The release goes where the source chain moves slowly. The left knee turns fast (0.25 rad in a
// frame, 7.5 rad/s) in the middle interval of the window after contact 0..8 (8..11 at 0.1 s) and
// in the last interval of the window before contact 20..28 (17..20), and is still elsewhere; the
// rest of the leg is still. So each window's two slow intervals take the whole edge turn D, at the
// water level L = D / (2 dt) (below 7.5 rad/s), and the fast one none: there every joint turns as
// the source does, and the chain's peak is the source's own. (An ease in time alone, smoothstep,
// releases 48% and 26% of the turn in those fast intervals.)
TEST(Ik, TheReleaseGoesIntoTheIntervalsWhereTheSourceChainIsSlow) {
  Legs s = legs(1.6);
  {
    std::vector<double> knee;
    for (std::size_t f = 0; f < kFrames; ++f) {
      const Quat q = about_x(0.7 + (f >= 10 ? 0.25 : 0.0) + (f >= 20 ? 0.25 : 0.0));
      knee.insert(knee.end(), {q.x, q.y, q.z, q.w});
    }
    SceneBuilder::channel(s.scene.animations[0], s.leg[0], Path::rotation,
                          testing::linear(testing::frame_times(kFrames, kFps), knee, 4));
  }
  const Scene source = s.scene;
  IkOptions o;
  o.constraints = {lock("LeftFoot", "LeftUpLeg", {{0, 8}, {20, 28}})};
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  const std::vector<NodeId> chain = {s.up[0], s.leg[0], s.foot[0]};
  const ClipFrames was = sampled(source, chain), is = sampled(s.scene, chain);
  auto turn = [](const ClipFrames& c, std::size_t f, std::size_t j) {  // joint j's local turn in f..f+1
    return (So3::from_quat(c.rotation[c.at(f + 1, j)]) * So3::from_quat(c.rotation[c.at(f, j)]).inverse()).angle();
  };
  const double dt = 1 / kFps;
  struct Window {
    std::size_t edge, fast, slow[2];
  };
  for (const Window& win : {Window{8, 9, {8, 10}}, Window{20, 19, {17, 18}}}) {
    double angle = 0;  // D
    for (std::size_t j = 0; j < chain.size(); ++j)
      angle = std::max(angle, (So3::from_quat(is.rotation[is.at(win.edge, j)]) *
                               So3::from_quat(was.rotation[was.at(win.edge, j)]).inverse()).angle());
    ASSERT_GT(angle, 0.05) << "a real turn to release at frame " << win.edge;
    const double level = angle / (2 * dt);
    ASSERT_LT(level, 0.25 / dt) << "the slow intervals can take it below the source's peak";
    double source_peak = 0, peak = 0;
    for (std::size_t j = 0; j < chain.size(); ++j) {
      EXPECT_NEAR(turn(is, win.fast, j), turn(was, win.fast, j), 1e-5)
          << "joint " << j << " releases nothing in the fast interval " << win.fast << ".." << win.fast + 1;
      for (std::size_t f : {win.slow[0], win.slow[1], win.fast}) {
        source_peak = std::max(source_peak, turn(was, f, j) / dt);
        peak = std::max(peak, turn(is, f, j) / dt);
      }
    }
    for (std::size_t f : win.slow) {
      double fastest = 0;  // the joint with the largest displacement turns at exactly L
      for (std::size_t j = 0; j < chain.size(); ++j) fastest = std::max(fastest, turn(is, f, j) / dt);
      EXPECT_NEAR(fastest, level, 1e-3 * level) << "the water level in " << f << ".." << f + 1;
    }
    EXPECT_LE(peak, source_peak + 1e-4) << "the chain's peak in the window is the source's";
  }
  const ClipFrames feet = sampled(s.scene, {s.foot[0]});
  EXPECT_LE(max_horizontal_slide(feet, 0, 0, 8), 1e-3);
  EXPECT_LE(max_horizontal_slide(feet, 0, 20, 28), 1e-3);
}

TEST(IkReleaseSchedule, FillsTheSlowIntervalsToOneLevelAndLeavesTheFastOne) {
  const std::vector<double> dt = {0.04, 0.02, 0.04, 0.03}, speed = {1, 10, 2, 0.5};
  std::vector<double> dw(4);
  const double angle = 0.1;
  const double level = ik_release_schedule(dt, speed, angle, dw);
  // By hand: the intervals below 10 rad/s filled together, (0.1 + 0.04 + 0.08 + 0.015) / 0.11.
  EXPECT_NEAR(level, 0.235 / 0.11, 1e-12);
  EXPECT_EQ(dw[1], 0) << "the fast interval releases nothing";
  double sum = 0, peak = 0;
  for (std::size_t k = 0; k < dt.size(); ++k) {
    sum += dw[k];
    const double v = speed[k] + angle * dw[k] / dt[k];
    peak = std::max(peak, v);
    if (dw[k] > 0) EXPECT_NEAR(v, level, 1e-12) << "interval " << k << " at the level";
    else EXPECT_GE(speed[k], level) << "interval " << k;
  }
  EXPECT_NEAR(sum, 1, 1e-15);
  EXPECT_EQ(peak, 10) << "the peak is the source's own";
}

TEST(IkReleaseSchedule, ALargeTurnFillsEveryIntervalToOneLevelAboveTheSourcesPeak) {
  const std::vector<double> dt = {0.04, 0.02, 0.04, 0.03}, speed = {1, 10, 2, 0.5};
  std::vector<double> dw(4);
  const double level = ik_release_schedule(dt, speed, 1.0, dw);
  EXPECT_NEAR(level, (1 + 0.04 + 0.2 + 0.08 + 0.015) / 0.13, 1e-12);
  double sum = 0;
  for (std::size_t k = 0; k < dt.size(); ++k) {
    sum += dw[k];
    EXPECT_NEAR(speed[k] + dw[k] / dt[k], level, 1e-12) << "interval " << k;
  }
  EXPECT_NEAR(sum, 1, 1e-15);
}

TEST(IkReleaseSchedule, NoOtherScheduleHasALowerPeak) {
  const std::vector<double> dt = {0.01, 0.03, 0.02, 0.02, 0.05}, speed = {4, 0.5, 9, 3, 6};
  std::vector<double> dw(5), other(5);
  for (double angle : {0.01, 0.1, 0.3, 1.0}) {
    const double level = ik_release_schedule(dt, speed, angle, dw);
    auto peak = [&](const std::vector<double>& part) {
      double p = 0;
      for (std::size_t k = 0; k < dt.size(); ++k) p = std::max(p, speed[k] + angle * part[k] / dt[k]);
      return p;
    };
    EXPECT_NEAR(peak(dw), std::max(level, 9.0), 1e-9) << "angle " << angle;
    unsigned seed = 7;  // a fixed linear congruential draw of schedules (parts summing to 1)
    for (int draw = 0; draw < 2000; ++draw) {
      double sum = 0;
      for (double& x : other) sum += x = static_cast<double>((seed = seed * 1103515245u + 12345u) >> 8);
      for (double& x : other) x /= sum;
      EXPECT_GE(peak(other), peak(dw) - 1e-12) << "angle " << angle << ", draw " << draw;
    }
  }
}

TEST(IkReleaseSchedule, AWindowOfOneIntervalReleasesEverythingThere) {
  std::vector<double> dw(1);
  EXPECT_NEAR(ik_release_schedule(std::vector<double>{0.05}, std::vector<double>{3}, 0.2, dw), 3 + 0.2 / 0.05, 1e-12);
  EXPECT_EQ(dw[0], 1);
}

TEST(IkReleaseSchedule, NothingToReleaseSpreadsEvenlyInTime) {
  const std::vector<double> dt = {0.01, 0.03}, speed = {2, 5};
  std::vector<double> dw(2);
  EXPECT_EQ(ik_release_schedule(dt, speed, 0.0, dw), 5) << "the peak, the source's";
  EXPECT_NEAR(dw[0], 0.25, 1e-15);
  EXPECT_NEAR(dw[1], 0.75, 1e-15);
  // Equal speeds and a turn below their rounding: still a schedule summing to 1.
  const std::vector<double> same = {3, 3};
  ik_release_schedule(dt, same, 1e-300, dw);
  EXPECT_NEAR(dw[0] + dw[1], 1, 1e-15);
  EXPECT_TRUE(std::isfinite(dw[0]) && std::isfinite(dw[1]));
}

TEST(Ik, WithFpsTheClipsEndKeyIsKeptAndSolved) {
  // 60 frames at 30 fps end at 59/30 s, off the 24 fps grid: the new keys end there too.
  Legs s = legs(kSlideM, 60);
  const double end = s.scene.animations[0].end_time();
  IkOptions o;
  o.fps = 24;
  o.constraints = {lock("LeftFoot", "LeftUpLeg", {{30, 48}})};  // 48: the end key (47 / 24 < end)
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  EXPECT_EQ(report->animations[0].frames, 49u);
  const Animation& a = s.scene.animations[0];
  const Channel* knee = channel_of(a, s.leg[0], Path::rotation);
  ASSERT_NE(knee, nullptr);
  EXPECT_NEAR(a.samplers[static_cast<std::size_t>(knee->sampler)].times.back(), end, 1e-6) << "float32 time";
  EXPECT_NEAR(a.end_time(), end, 1e-6);
  ClipFrames c;
  const std::vector<double> t = {30.0 / 24, end};
  sample_clip(s.scene, &a, t, std::vector<NodeId>{s.foot[0]}, c);
  const Vec3 d = c.world_position[c.at(1, 0)] - c.world_position[c.at(0, 0)];
  EXPECT_LE(std::hypot(d.x, d.z), 1e-3) << "the foot is held at the end key too";
}

// The largest angle between the local rotations of `node` in the two scenes at `times`.
double largest_turn(const Scene& a, const Scene& b, NodeId node, const std::vector<double>& times) {
  ClipFrames x, y;
  sample_clip(a, &a.animations[0], times, std::vector<NodeId>{node}, x);
  sample_clip(b, &b.animations[0], times, std::vector<NodeId>{node}, y);
  double worst = 0;
  for (std::size_t f = 0; f < times.size(); ++f)
    worst = std::max(worst, (So3::from_quat(x.rotation[x.at(f, 0)]) * So3::from_quat(y.rotation[y.at(f, 0)]).inverse()).angle());
  return worst;
}

// Times every 1/480 s within [t0, t1].
std::vector<double> dense_times(double t0, double t1) {
  std::vector<double> t;
  for (double u = t0; u <= t1 + 1e-12; u += 1.0 / 480) t.push_back(u);
  return t;
}

// A STEP source becomes LINEAR keys (warned about), but outside the contact and its windows it
// still holds each value up to its jump: a key with the held value just before each jump.
TEST(Ik, AStepSourceIsWarnedAboutAndKeepsItsStepsOutsideTheWindows) {
  Legs s = legs();
  Animation& a = s.scene.animations[0];
  const Quat q0 = about_x(-0.35), q1 = about_x(-0.30), q2 = about_x(-0.40);
  const std::vector<double> frames = testing::frame_times(kFrames, kFps);
  SceneBuilder::channel(a, s.up[0], Path::rotation,
                        testing::step({0, frames[9], frames[54]}, {q0.x, q0.y, q0.z, q0.w, q1.x, q1.y, q1.z, q1.w, q2.x, q2.y, q2.z, q2.w}, 4));
  const std::size_t channel = a.channels.size() - 1;
  const Scene source = s.scene;
  IkOptions o;
  o.constraints = {lock("LeftFoot", "LeftUpLeg", {{15, 45}})};  // windows 0.4 .. 1.6 s
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  std::vector<IkWarning> changed;
  for (const IkWarning& w : report->warnings)
    if (w.code == "IK_INTERPOLATION_CHANGED") changed.push_back(w);
  ASSERT_EQ(changed.size(), 1u);
  EXPECT_EQ(changed[0].path, "animations[0].channels[" + std::to_string(channel) + "]");
  EXPECT_NE(changed[0].message.find("\"LeftUpLeg\" rotation: STEP"), std::string::npos) << changed[0].message;
  ASSERT_NE(channel_of(s.scene.animations[0], s.up[0], Path::rotation), nullptr);
  // Up to 0.1 ms before each jump (the new key lies 1/30000 s before it) and after it.
  const double before = 1e-4;
  for (auto [t0, t1] : {std::pair{0.0, 0.3 - before}, std::pair{0.3, 0.4}, std::pair{1.6, 1.8 - before}, std::pair{1.8, 2.0}})
    EXPECT_LT(largest_turn(source, s.scene, s.up[0], dense_times(t0, t1)), 1e-6) << t0 << " .. " << t1 << " s";
}

// A CUBICSPLINE source (the knee swinging 0.3 rad on keys 0.2 s apart) becomes LINEAR keys,
// cut between the frames outside the contact and its windows as finely as the curve bends:
// there it stays within the chord tolerance of the source.
TEST(Ik, ACubicSplineSourceKeepsItsCurveOutsideTheWindows) {
  Legs s = legs();
  std::vector<double> times, values;
  const std::vector<double> frames = testing::frame_times(kFrames, kFps);
  for (std::size_t k = 0; k <= 10; ++k) {
    const double t = frames[6 * k], w = 2 * std::numbers::pi / 0.8;  // the frames' own times
    const double angle = 0.7 + 0.3 * std::sin(w * t), rate = 0.3 * w * std::cos(w * t);
    const double c = std::cos(angle / 2), sn = std::sin(angle / 2);
    times.push_back(t);
    // In-tangent, value, out-tangent: dq/dt = angle' / 2 (cos, 0, 0, -sin).
    const double tangent[4] = {rate / 2 * c, 0, 0, -rate / 2 * sn};
    for (int rep = 0; rep < 3; ++rep)
      if (rep == 1) values.insert(values.end(), {sn, 0, 0, c});
      else values.insert(values.end(), tangent, tangent + 4);
  }
  SceneBuilder::channel(s.scene.animations[0], s.leg[0], Path::rotation, testing::cubic(times, values, 4));
  // Key times in float32, as a file holds them: a window of 0.1 s then ends on a frame give or
  // take rounding (the frame outside it stays untouched).
  for (Sampler& sampler : s.scene.animations[0].samplers)
    for (std::size_t k = 0; k < sampler.times.size(); ++k) sampler.times.set(k, as_float(sampler.times[k]));
  const Scene source = s.scene;
  IkOptions o;
  o.constraints = {lock("LeftFoot", "LeftUpLeg", {{20, 40}})};  // windows 17/30 .. 43/30 s
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  ASSERT_NE(channel_of(s.scene.animations[0], s.leg[0], Path::rotation), nullptr);
  const double outside = std::max(largest_turn(source, s.scene, s.leg[0], dense_times(0, 17.0 / 30)),
                                  largest_turn(source, s.scene, s.leg[0], dense_times(43.0 / 30, 2)));
  EXPECT_LE(outside, kIkSourceChordRad + 1e-5) << "float32 keys";
  // Keys at the frames alone would miss the curve by (1/30 s)^2 / 8 x 18.5 rad/s^2 there.
  EXPECT_GT(largest_turn(source, s.scene, s.leg[0], dense_times(20.0 / 30, 40.0 / 30)), 1e-3)
      << "the contact moved the knee: the test means something";
}

// The knee's bend angle: fixed by the hip-foot distance (law of cosines), whatever the solver.
double knee_bend(const ClipFrames& c, std::size_t f) {
  const Vec3 hip = c.world_position[c.at(f, 0)], knee = c.world_position[c.at(f, 1)], foot = c.world_position[c.at(f, 2)];
  return std::acos(glm::dot(glm::normalize(knee - hip), glm::normalize(foot - knee)));
}

TEST(Ik, TwoBoneAndDlsAgreeOnTheFeetAndTheKneeBends) {
  Legs dls = legs(), two_bone = legs();
  IkOptions o = two_feet();
  o.solver.tolerance_m = 1e-6;
  o.solver.max_iterations = 100;
  ASSERT_TRUE(apply_ik(dls.scene, o));
  o.solver.method = IkMethod::two_bone;
  auto r = apply_ik(two_bone.scene, o);
  ASSERT_TRUE(r) << r.error().message();
  const ClipFrames a = sampled(dls.scene, {dls.up[0], dls.leg[0], dls.foot[0]});
  const ClipFrames b = sampled(two_bone.scene, {two_bone.up[0], two_bone.leg[0], two_bone.foot[0]});
  for (std::size_t f = 15; f <= 45; ++f) {
    EXPECT_LT(glm::length(a.world_position[a.at(f, 2)] - b.world_position[b.at(f, 2)]), 1e-5) << "frame " << f;
    EXPECT_NEAR(knee_bend(a, f), knee_bend(b, f), 1e-4) << "frame " << f;
  }
}

TEST(Ik, TwoBoneNeedsAThreeJointChain) {
  Legs s = legs();
  IkOptions o;
  o.solver.method = IkMethod::two_bone;
  o.constraints = {lock("LeftFoot", "Pelvis", {{0, 10}})};
  auto r = apply_ik(s.scene, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("needs a hip-knee-ankle chain of 3 joints"), std::string::npos)
      << r.error().message();
}

TEST(Ik, AJointThatIsNotInTheSkinIsNamedWithASuggestion) {
  Legs s = legs();
  IkOptions o;
  o.constraints = {lock("LeftFot", "LeftUpLeg")};
  auto r = apply_ik(s.scene, o);
  ASSERT_FALSE(r);
  const std::string m = r.error().message();
  EXPECT_NE(m.find("constraints[0].lock_contacts.effector: \"LeftFot\" is not a joint of skin 0 \"body\""),
            std::string::npos) << m;
  EXPECT_NE(m.find("did you mean \"LeftFoot\""), std::string::npos) << m;
  o.constraints = {lock("LeftFoot", "Prop")};
  r = apply_ik(s.scene, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("chain_root: \"Prop\" is not a joint"), std::string::npos) << r.error().message();
}

TEST(Ik, AChainRootThatIsNotAnAncestorOfTheEffectorIsRefused) {
  Legs s = legs();
  IkOptions o;
  o.constraints = {lock("LeftFoot", "RightUpLeg")};
  auto r = apply_ik(s.scene, o);
  ASSERT_FALSE(r);
  const std::string m = r.error().message();
  EXPECT_NE(m.find("constraints[0].lock_contacts.chain_root: \"RightUpLeg\" is not an ancestor of the effector "
                   "\"LeftFoot\""),
            std::string::npos) << m;
  EXPECT_NE(m.find("\"LeftLeg\", \"LeftUpLeg\", \"Pelvis\""), std::string::npos) << m;
}

TEST(Ik, JointsByNodeIndexWork) {
  Legs a = legs(), b = legs();
  ASSERT_TRUE(apply_ik(a.scene, two_feet()));
  IkOptions o = two_feet();
  o.constraints[0].effector = std::to_string(b.foot[0].value);
  o.constraints[0].chain_root = std::to_string(b.up[0].value);
  ASSERT_TRUE(apply_ik(b.scene, o));
  EXPECT_EQ(a.scene.animations[0], b.scene.animations[0]);
}

TEST(Ik, AdjustHeightLowersTheRootJustEnoughForPlantedFeetOutOfReach) {
  // The pelvis travels 0.8 m during the contact (frames 15..45): at its ends the held foot lies
  // 0.4 m behind / ahead of the hip, 0.8457 m below it: 0.9355 m away, beyond the 0.9 m leg.
  // Within reach (0.99 x 0.9 m) the hip must come down to sqrt(0.891^2 - 0.4^2) = 0.7962 m above
  // the foot: a drop of 0.0495 m.
  const double slide = 1.6;
  Legs s = legs(slide);
  IkOptions o;
  o.constraints = {lock("LeftFoot", "LeftUpLeg", {{15, 45}})};
  Scene plain = s.scene;
  auto without = apply_ik(plain, o);
  ASSERT_TRUE(without) << without.error().message();
  EXPECT_GT(without->animations[0].constraints[0].frames_out_of_reach, 0u);
  EXPECT_EQ(without->animations[0].root_drop_max_m, 0);
  o.adjust_height = true;
  auto adjusted = apply_ik(s.scene, o);
  ASSERT_TRUE(adjusted) << adjusted.error().message();
  EXPECT_EQ(adjusted->animations[0].constraints[0].frames_out_of_reach, 0u);
  const ClipFrames pelvis = sampled(s.scene, {s.pelvis});
  const double hip_height = 0.9 * std::cos(0.35);  // the bent leg's hip-foot height
  const double needed = hip_height - std::sqrt(0.891 * 0.891 - 0.4 * 0.4);
  double lowest = 1e9;
  for (std::size_t f = 0; f < kFrames; ++f) lowest = std::min(lowest, pelvis.world_position[pelvis.at(f, 0)].y);
  EXPECT_NEAR(0.85 - lowest, needed, 2e-3) << "as little as needed";
  EXPECT_NEAR(adjusted->animations[0].root_drop_max_m, 0.85 - lowest, 1e-6);
  EXPECT_EQ(pelvis.world_position[pelvis.at(0, 0)].y, as_float(0.85)) << "far from the contact the root stays";
  EXPECT_NEAR(pelvis.world_position[pelvis.at(0, 0)].x, 0, 1e-7) << "only the height changes";
  const ClipFrames foot = sampled(s.scene, {s.foot[0]});
  EXPECT_LE(max_horizontal_slide(foot, 0, 15, 45), 1e-3);
}

TEST(Ik, ADetectedContactIsTrimmedToWhereTheLegReachesTheHeldPoint) {
  // The feet slide at 0.8 m/s all clip long, below a 1 m/s threshold: one contact of 61 frames
  // whose mean lies 0.8 m from the hip at either end, where no 0.9 m leg reaches it. The lock
  // holds where the held point is within reach of the hip (|dx| <= 0.28 m, frames 20..40) and
  // eases out from there; nothing is left out of reach and the far ends keep the source pose.
  Legs s = legs(1.6);
  const Scene source = s.scene;
  IkOptions o;
  IkConstraint c = lock("LeftFoot", "LeftUpLeg");
  c.detect.max_speed_mps = 1.0;
  c.detect.max_height_m = 0.1;
  o.constraints = {c};
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  const IkConstraintReport& r = report->animations[0].constraints[0];
  EXPECT_EQ(r.contacts, 1u);
  EXPECT_EQ(r.frames_out_of_reach, 0u);
  // The trimming is reported: the frames left out, and one warning at the detected contact's
  // start naming the effector, the frames and how far beyond the reach the held point was.
  EXPECT_EQ(r.contacts_dropped, 0u);
  EXPECT_GE(r.contact_frames_trimmed, 61u - 21u - 2u);
  EXPECT_LE(r.contact_frames_trimmed, 61u - 21u + 2u);
  ASSERT_EQ(report->warnings.size(), 1u);
  const IkWarning& w = report->warnings[0];
  EXPECT_EQ(w.code, "IK_CONTACT_TRIMMED");
  ASSERT_TRUE(w.time_s.has_value());
  EXPECT_DOUBLE_EQ(*w.time_s, 0.0);
  EXPECT_NE(w.message.find("LeftFoot"), std::string::npos) << w.message;
  EXPECT_NE(w.message.find("frames 0..60 trimmed to"), std::string::npos) << w.message;
  EXPECT_NE(w.message.find("cm beyond"), std::string::npos) << w.message;
  const ClipFrames after = sampled(s.scene, {s.foot[0]}), before = sampled(source, {s.foot[0]});
  EXPECT_LE(max_horizontal_slide(after, 0, 23, 37), 1e-3) << "held in the middle";
  // Easing in and out, the leg never stretches beyond 0.99 of its length.
  const ClipFrames hip = sampled(s.scene, {s.up[0]});
  for (std::size_t f = 0; f < kFrames; ++f)
    EXPECT_LE(glm::length(after.world_position[after.at(f, 0)] - hip.world_position[hip.at(f, 0)]), 0.891 + 1e-5)
        << "frame " << f;
  for (std::size_t f : {std::size_t{0}, std::size_t{5}, std::size_t{55}, std::size_t{60}})
    EXPECT_LT(glm::length(after.world_position[after.at(f, 0)] - before.world_position[before.at(f, 0)]), 1e-6)
        << "frame " << f << " is far from the held frames";
}

TEST(Ik, ALockSplitsWhereBothSidesAreJointsOfTheFile) {
  // Joint names with ':' (mixamo's "mixamorig:"): the split is where both sides are joints.
  SceneBuilder b;
  const NodeId hip = b.node("rig:UpLeg", NodeId(), trs(Vec3(0, 1, 0)));
  const NodeId knee = b.node("rig:Leg", hip, trs(Vec3(0, -0.5, 0)));
  const NodeId foot = b.node("rig:Foot", knee, trs(Vec3(0, -0.5, 0)));
  b.skin("body", {hip, knee, foot});
  const Scene scene = b.build();
  auto s = split_ik_lock(scene, "rig:Foot:rig:UpLeg");
  ASSERT_TRUE(s) << s.error().message();
  EXPECT_EQ(s->first, "rig:Foot");
  EXPECT_EQ(s->second, "rig:UpLeg");
  auto by_index = split_ik_lock(scene, "2:0");
  ASSERT_TRUE(by_index) << by_index.error().message();
  EXPECT_EQ(*by_index, (std::pair<std::string, std::string>{"2", "0"}));
  // One ':' and no joints: split there (apply_ik then names the unknown joint).
  auto plain = split_ik_lock(scene, "Foot:UpLeg");
  ASSERT_TRUE(plain) << plain.error().message();
  EXPECT_EQ(plain->first, "Foot");
  // Several ':' and no split naming two joints: refused, the candidates listed.
  auto none = split_ik_lock(scene, "rig:Fot:rig:UpLeg");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message().find("\"rig:Fot\" : \"rig:UpLeg\""), std::string::npos) << none.error().message();
}

TEST(Ik, ARangeBuiltInCodeWithFirstAfterLastIsRefused) {
  Legs s = legs();
  const Scene source = s.scene;
  auto report = apply_ik(s.scene, two_feet({{30, 20}}));
  ASSERT_FALSE(report);
  EXPECT_NE(report.error().message().find("constraints[0].lock_contacts.frames: [30, 20]"), std::string::npos)
      << report.error().message();
  EXPECT_EQ(s.scene.animations[0], source.animations[0]);
}

TEST(Ik, GivenContactFramesReportNoThresholds) {
  Legs s = legs();
  IkOptions o = two_feet();
  o.constraints[1].contact_frames.clear();  // the right foot's contacts detected
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  StageReport figures;
  ik_report_figures(*report, figures);
  auto has = [&](const std::string& name) {
    return std::any_of(figures.figures.begin(), figures.figures.end(), [&](const Figure& f) { return f.name == name; });
  };
  EXPECT_FALSE(has("animations[0].constraints[0].max_speed_mps"));
  EXPECT_FALSE(has("animations[0].constraints[0].max_height_m"));
  EXPECT_TRUE(has("animations[0].constraints[1].max_speed_mps"));
  EXPECT_TRUE(has("animations[0].constraints[1].max_height_m"));
}

// Two constraints on the same joints, one least-squares problem: with position targets t1, t2
// of weights w1, w2 on one effector the cost w1 |p - t1|^2 + w2 |p - t2|^2 is least at the
// weighted mean (w1 t1 + w2 t2) / (w1 + w2), which the two-bone leg reaches.
TEST(Ik, TwoTargetsOnOneChainMeetAtTheirWeightedMean) {
  Legs s = legs();
  const ClipFrames before = sampled(s.scene, {s.foot[0]});
  const Vec3 p = before.world_position[before.at(0, 0)];
  const Vec3 t1 = p + Vec3(0.06, 0.04, 0.0), t2 = p + Vec3(-0.04, 0.06, 0.05);
  IkOptions o;
  IkConstraint a = left_foot_reach(IkTargetKind::position), b = a;
  a.target_position = t1, a.weight = 1;
  b.target_position = t2, b.weight = 3;
  a.frames_s = b.frames_s = {{0, 0}};  // frame 0, where p was measured
  o.constraints = {a, b};
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  const ClipFrames after = sampled(s.scene, {s.foot[0]});
  const Vec3 foot = after.world_position[after.at(0, 0)];
  const Vec3 expected = (1.0 * t1 + 3.0 * t2) / 4.0;
  EXPECT_LE(glm::length(foot - expected), 1e-4) << "the weighted mean";
  EXPECT_LT(glm::length(foot - t2), glm::length(foot - t1)) << "closer to the heavier target";
  EXPECT_EQ(report->animations[0].frames_solved, 1u) << "the two solve together, at frame 0 only";
}

// A node target is followed frame by frame: a prop circling in front of the left foot.
TEST(Ik, AReachForANodeFollowsTheNodesTrack) {
  Legs s = legs();
  const ClipFrames source = sampled(s.scene, {s.foot[0]});
  const std::vector<double> times = testing::frame_times(kFrames, kFps);
  std::vector<double> path;
  std::vector<Vec3> expected;
  for (std::size_t f = 0; f < kFrames; ++f) {
    const double angle = 2 * std::numbers::pi * static_cast<double>(f) / static_cast<double>(kFrames - 1);
    const Vec3 p = source.world_position[source.at(f, 0)] + Vec3(0.03 * std::cos(angle), 0.05 + 0.03 * std::sin(angle), 0.02);
    expected.push_back(Vec3(glm::vec3(p)));  // as the float32 keys hold it
    path.insert(path.end(), {p.x, p.y, p.z});
  }
  SceneBuilder::channel(s.scene.animations[0], s.prop, Path::translation, testing::linear(times, path, 3));
  IkConstraint c = left_foot_reach(IkTargetKind::node);
  c.target_name = "Prop";
  IkReport report;
  const ClipFrames after = left_foot_after(s, c, report);
  double worst = 0, moved = 0;
  for (std::size_t f = 0; f < kFrames; ++f) {
    worst = std::max(worst, glm::length(after.world_position[after.at(f, 0)] - expected[f]));
    moved = std::max(moved, glm::length(after.world_position[after.at(f, 0)] - expected[0]));
  }
  EXPECT_LE(worst, 1e-4);
  EXPECT_GT(moved, 0.05) << "the target moved, and the foot with it";
  EXPECT_EQ(report.animations.at(0).constraints[0].frames_constrained, kFrames);
}

// Two rigs with the same joint names in one clip, skins "first" and "second".
struct TwoRigs {
  Scene scene;
  Legs first, second;
};

TwoRigs two_rigs() {
  SceneBuilder b;
  Animation& a = b.animation("walk");
  TwoRigs out;
  out.first = add_rig(b, a, "first", 0, kSlideM, kFrames);
  out.second = add_rig(b, a, "second", 2, kSlideM, kFrames);
  out.scene = b.build();
  return out;
}

// The channels of `a` that drive one of `nodes`, as (node, path) -> sampler.
std::vector<std::pair<Channel, Sampler>> channels_of(const Animation& a, const Legs& rig) {
  const NodeId nodes[] = {rig.pelvis, rig.spine, rig.up[0], rig.leg[0], rig.foot[0], rig.up[1], rig.leg[1], rig.foot[1]};
  std::vector<std::pair<Channel, Sampler>> out;
  for (const Channel& c : a.channels)
    if (std::find(std::begin(nodes), std::end(nodes), c.node) != std::end(nodes))
      out.push_back({c, a.samplers[static_cast<std::size_t>(c.sampler)]});
  std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) {
    return std::pair(x.first.node.value, int(x.first.path)) < std::pair(y.first.node.value, int(y.first.path));
  });
  return out;
}

TEST(Ik, OnlyTheSelectedSkinChanges) {
  for (const char* skin : {"second", "1", ""}) {  // by name, by index, and the default (the first)
    TwoRigs s = two_rigs();
    const Scene source = s.scene;
    IkOptions o = two_feet();
    o.skin = skin;
    auto report = apply_ik(s.scene, o);
    ASSERT_TRUE(report) << report.error().message();
    const bool second = std::string(skin) != "";
    const Legs& chosen = second ? s.second : s.first;
    const Legs& other = second ? s.first : s.second;
    EXPECT_EQ(channels_of(s.scene.animations[0], other), channels_of(source.animations[0], other))
        << "skin \"" << skin << "\": the other rig's channels are bit-identical, and it has no new ones";
    EXPECT_NE(channel_of(s.scene.animations[0], chosen.leg[0], Path::rotation), nullptr) << skin;
    const ClipFrames after = sampled(s.scene, {chosen.foot[0]});
    EXPECT_LE(max_horizontal_slide(after, 0, 15, 45), 1e-3) << skin;
  }
}

TEST(Ik, OnlyTheSelectedAnimationsChange) {
  for (const char* animation : {"walk_copy", "1"}) {
    Legs s = legs();
    s.scene.animations.push_back(s.scene.animations[0]);
    s.scene.animations[1].name = "walk_copy";
    const Scene source = s.scene;
    IkOptions o = two_feet();
    o.animations = {animation};
    auto report = apply_ik(s.scene, o);
    ASSERT_TRUE(report) << report.error().message();
    ASSERT_EQ(report->animations.size(), 1u);
    EXPECT_EQ(report->animations[0].animation, 1u);
    EXPECT_EQ(s.scene.animations[0], source.animations[0]) << animation << ": the other animation is bit-identical";
    EXPECT_NE(s.scene.animations[1], source.animations[1]) << animation;
    EXPECT_NE(channel_of(s.scene.animations[1], s.leg[0], Path::rotation), nullptr) << animation;
  }
}

// The skating ratio (ik.h): the fraction of the clip's frames at which the effector is below
// 5 cm x H / 1.8 m above the floor (its lowest source height) and moves horizontally faster than
// 0.5 m/s x H / 1.8 m (central differences, one-sided at the ends), computed here from the
// sampled source and output tracks.
TEST(Ik, TheSkatingRatioIsTheShareOfFramesWhereALowFootMovesFast) {
  Legs s = legs(1.6);  // 0.8 m/s forward
  // The pelvis bobs: the feet rise 4 cm, above the 2.6 cm threshold of this 0.95 m rig, at
  // some frames, so that the height test decides there. From frame 40 on it stops moving forward
  // but bobs on: near the floor the feet then move fast, but vertically (not skating).
  Animation& a = s.scene.animations[0];
  Sampler& pelvis = a.samplers[static_cast<std::size_t>(channel_of(a, s.pelvis, Path::translation)->sampler)];
  for (std::size_t f = 0; f < kFrames; ++f) {
    pelvis.values[3 * f] = 1.6 * static_cast<double>(std::min<std::size_t>(f, 40)) / static_cast<double>(kFrames - 1);
    pelvis.values[3 * f + 1] = 0.85 + 0.04 * std::max(0.0, std::sin(2 * std::numbers::pi * static_cast<double>(f) / 20));
  }
  const Scene source = s.scene;
  IkOptions o = two_feet({{10, 16}}, {{30, 36}});
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  const double scale = skeleton_height(source) / 1.8;
  ASSERT_GT(scale, 0.5);
  ASSERT_LT(scale, 0.55);
  const std::vector<double> t = testing::frame_times(kFrames, kFps);
  int rising_fast = 0;  // low frames fast in 3D but not horizontally
  auto ratio = [&](const Scene& scene, std::size_t side, double floor, int& low_but_slow, int& fast_but_high) {
    const ClipFrames c = sampled(scene, {s.foot[side]});
    int skating = 0;
    for (std::size_t f = 0; f < kFrames; ++f) {
      const std::size_t i = f == 0 ? 0 : f - 1, j = f + 1 == kFrames ? f : f + 1;
      const Vec3 d = c.world_position[c.at(j, 0)] - c.world_position[c.at(i, 0)];
      const double speed = std::hypot(d.x, d.z) / (t[j] - t[i]);
      const bool low = c.world_position[c.at(f, 0)].y - floor < 0.05 * scale, fast = speed > 0.5 * scale;
      skating += low && fast;
      low_but_slow += low && !fast;
      fast_but_high += fast && !low;
      if (f > 40 && low && !fast) rising_fast += glm::length(d) / (t[j] - t[i]) > 0.5 * scale;
    }
    return static_cast<double>(skating) / static_cast<double>(kFrames);
  };
  for (std::size_t side = 0; side < 2; ++side) {
    const ClipFrames src = sampled(source, {s.foot[side]});
    double floor = 1e9;
    for (std::size_t f = 0; f < kFrames; ++f) floor = std::min(floor, src.world_position[src.at(f, 0)].y);
    int slow_before = 0, high_before = 0, slow_after = 0, high_after = 0;
    const double before = ratio(source, side, floor, slow_before, high_before);
    const double after = ratio(s.scene, side, floor, slow_after, high_after);
    const IkConstraintReport& r = report->animations[0].constraints[side];
    EXPECT_DOUBLE_EQ(r.skating_ratio_before, before) << "side " << side;
    EXPECT_DOUBLE_EQ(r.skating_ratio_after, after) << "side " << side;
    EXPECT_GT(high_before, 0) << "the height test decides at some frames";
    EXPECT_GT(slow_after, 0) << "the speed test decides at some frames (the held ones)";
    EXPECT_GT(before, after) << "locking lowers it";
    EXPECT_GT(after, 0);
  }
  EXPECT_GT(rising_fast, 0) << "the speed is horizontal: the test tells";
}

// A lock and a reach sharing the pelvis: in the lock's blend windows the pelvis and the left leg
// ease the lock's displacements, and the reach is solved on top of that pose, so the right foot
// reaches its target at every frame, windows included.
TEST(Ik, AReachIsSolvedOnTopOfAnotherConstraintsBlendWindow) {
  Legs s = legs();
  IkOptions o;
  IkConstraint left = lock("LeftFoot", "Pelvis", {{20, 40}});
  IkConstraint right = left_foot_reach(IkTargetKind::joint);
  right.effector = right.target_name = "RightFoot";
  right.chain_root = "Pelvis";
  right.target_time_s = 0;  // where the right foot stands at t = 0
  o.constraints = {left, right};
  const ClipFrames before = sampled(s.scene, {s.foot[1], s.pelvis});
  const Vec3 goal = before.world_position[before.at(0, 0)];
  auto report = apply_ik(s.scene, o);
  ASSERT_TRUE(report) << report.error().message();
  EXPECT_EQ(report->animations[0].constraints[0].frames_blended, 4u);
  const ClipFrames after = sampled(s.scene, {s.foot[1], s.pelvis});
  double worst = 0, pelvis_turn = 0;
  for (std::size_t f = 0; f < kFrames; ++f) {
    worst = std::max(worst, glm::length(after.world_position[after.at(f, 0)] - goal));
    const So3 turn = So3::from_quat(after.rotation[after.at(f, 1)]) * So3::from_quat(before.rotation[before.at(f, 1)]).inverse();
    if (f >= 17 && f <= 43) pelvis_turn = std::max(pelvis_turn, turn.angle());
  }
  EXPECT_GT(pelvis_turn, 1e-3) << "the shared pelvis turned for the lock";
  EXPECT_LE(worst, 1e-4);
}

// The stage records, per lock_contacts constraint, the foot's height above the contacts' floor
// and its horizontal speed at every frame, before (the source) and after, for the report stage's
// charts: measured here from the clips sampled again.
TEST(Ik, TheStageRecordsEachFootsHeightAndSpeedBeforeAndAfter) {
  Legs s = legs(1.6);  // the source feet slide at 0.8 m/s
  const Scene source = s.scene;
  Job job;
  job.input = "legs.gltf";
  job.asset = io::Asset{"legs.gltf", s.scene, nullptr, {}};
  StageReport report;
  RunContext ctx{report, {}};
  ASSERT_TRUE(make_ik_stage(two_feet({{20, 28}}, {{16, 26}}))->run(job, ctx));  // 0.27 m of slide each: in reach
  const std::vector<double> t = testing::frame_times(kFrames, kFps);
  const ClipFrames was = sampled(source, {s.foot[0], s.foot[1]}), is = sampled(job.asset->scene, {s.foot[0], s.foot[1]});
  auto series = [&](const std::string& name) -> const Series* {
    for (const Series& x : report.series)
      if (x.name == name) return &x;
    ADD_FAILURE() << "no series " << name;
    return nullptr;
  };
  const std::size_t contact[2][2] = {{20, 28}, {16, 26}};
  for (std::size_t c = 0; c < 2; ++c) {
    const std::string at = "animations[0].constraints[" + std::to_string(c) + "].";
    const std::string foot = c == 0 ? "LeftFoot" : "RightFoot";
    const Series* h0 = series(at + "foot_height_before_m");
    const Series* h1 = series(at + "foot_height_after_m");
    const Series* v0 = series(at + "foot_speed_before_mps");
    const Series* v1 = series(at + "foot_speed_after_mps");
    ASSERT_TRUE(h0 && h1 && v0 && v1);
    EXPECT_EQ(h0->label, foot + " height before");
    EXPECT_EQ(v1->label, foot + " speed after");
    EXPECT_EQ(h1->unit, "m");
    EXPECT_EQ(v0->unit, "m/s");
    double floor = 1e9;
    for (std::size_t f = 0; f < kFrames; ++f) floor = std::min(floor, was.world_position[was.at(f, c)].y);
    for (const Series* x : {h0, h1, v0, v1}) {
      EXPECT_EQ(x->t, t) << x->name << ": the clip's frames";
      EXPECT_EQ(x->y.size(), kFrames) << x->name;
    }
    if (h1->y.size() != kFrames || v1->y.size() != kFrames || v0->y.size() != kFrames) continue;
    double worst_height = 0, fastest_after = 0, slowest_before = 1e9;
    for (std::size_t f = 0; f < kFrames; ++f) {
      worst_height = std::max(worst_height, std::abs(h0->y[f] - (was.world_position[was.at(f, c)].y - floor)));
      worst_height = std::max(worst_height, std::abs(h1->y[f] - (is.world_position[is.at(f, c)].y - floor)));
      // Inside the contact (its end frames' central differences reach outside it).
      if (f > contact[c][0] && f < contact[c][1]) {
        fastest_after = std::max(fastest_after, v1->y[f]);
        slowest_before = std::min(slowest_before, v0->y[f]);
        const Vec3 d = is.world_position[is.at(f + 1, c)] - is.world_position[is.at(f - 1, c)];
        EXPECT_NEAR(v1->y[f], std::hypot(d.x, d.z) / (t[f + 1] - t[f - 1]), 1e-9) << foot << " frame " << f;
      }
    }
    EXPECT_LT(worst_height, 1e-9) << foot << ": height above the source's lowest point";
    EXPECT_GT(slowest_before, 0.7) << foot << " slides in the source";
    EXPECT_LT(fastest_after, 1e-3) << foot << " stands still after";
  }
  for (const Figure& f : report.figures)
    EXPECT_EQ(f.name.find("vertex_error"), std::string::npos) << "no skinned mesh, no vertex error: " << f.name;
}

TEST(IkOptions, AnUnknownKeyInsideAConstraintIsNamedAtItsPositionWithASuggestion) {
  YamlOptionSource source("p.yaml",
                          YAML::Load("constraints:\n"
                                     "  - lock_contacts:\n"
                                     "      effector: LeftFoot\n"
                                     "      chain_root: LeftUpLeg\n"
                                     "      blend: 0.2\n"),
                          "p.yaml:1:1");
  OptionReader in(&source, "ik");
  auto o = read_ik_options(in);
  ASSERT_FALSE(o);
  const std::string m = o.error().message();
  EXPECT_EQ(m.rfind("p.yaml:5:7: ", 0), 0u) << m;
  EXPECT_NE(m.find("constraints[0].lock_contacts.blend"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'blend_s'"), std::string::npos) << m;
}

TEST(IkOptions, TheIssuesExampleReads) {
  YamlOptionSource source(
      "p.yaml",
      YAML::Load("solver: { method: dls, max_iterations: 30, tolerance_m: 1.0e-4, max_step_deg: 45 }\n"
                 "constraints:\n"
                 "  - lock_contacts:\n"
                 "      effector: LeftFoot\n"
                 "      chain_root: LeftUpLeg\n"
                 "      detect: { max_speed_mps: auto, max_height_m: 0.07, min_duration_s: 0.1 }\n"
                 "      orientation: true\n"
                 "      blend_s: 0.1\n"
                 "  - reach:\n"
                 "      effector: RightHand\n"
                 "      chain_root: RightShoulder\n"
                 "      target: { node: Prop }\n"
                 "      frames: all\n"
                 "      weight: 1.0\n"
                 "limits:\n"
                 "  - { joint: LeftLeg, sequence: XYZ, min_deg: [0, -5, -5], max_deg: [150, 5, 5] }\n"
                 "root: { adjust_height: false }\n"
                 "strict: false\n"),
      "p.yaml:1:1");
  OptionReader in(&source, "ik");
  auto o = read_ik_options(in);
  ASSERT_TRUE(o) << o.error().message();
  ASSERT_EQ(o->constraints.size(), 2u);
  EXPECT_EQ(o->constraints[0].kind, IkConstraintKind::lock_contacts);
  EXPECT_FALSE(o->constraints[0].detect.max_speed_mps);
  ASSERT_TRUE(o->constraints[0].detect.max_height_m);
  EXPECT_DOUBLE_EQ(*o->constraints[0].detect.max_height_m, 0.07);
  EXPECT_EQ(o->constraints[1].kind, IkConstraintKind::reach);
  EXPECT_EQ(o->constraints[1].target, IkTargetKind::node);
  EXPECT_EQ(o->constraints[1].target_name, "Prop");
  EXPECT_FALSE(o->constraints[1].orientation);
  ASSERT_EQ(o->limits.size(), 1u);
  EXPECT_EQ(o->limits[0].max_deg, Vec3(150, 5, 5));
}

TEST(IkOptions, AThresholdThatIsNeitherAutoNorANumberIsRefused) {
  YamlOptionSource source("p.yaml",
                          YAML::Load("constraints:\n"
                                     "  - lock_contacts: { effector: A, chain_root: B, detect: { max_speed_mps: fast } }\n"),
                          "p.yaml:1:1");
  OptionReader in(&source, "ik");
  auto o = read_ik_options(in);
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message().find("constraints[0].lock_contacts.detect.max_speed_mps"), std::string::npos)
      << o.error().message();
  EXPECT_NE(o.error().message().find("expected auto or a number"), std::string::npos) << o.error().message();
}

}  // namespace
}  // namespace skelpipe
