// Stage `reduce`: the world-space bound holds (measured independently of the stage's figures),
// redundant keys go, kept keys are original ones, and each option broken alone.
#include "skelpipe/stages/reduce.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "skelpipe/sample/error_metric.h"
#include "skelpipe/sample/sampler.h"
#include "support/dense_error.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::cubic;
using testing::dense;
using testing::ease_in_out;
using testing::linear;
using testing::quat_about_x;
using testing::quat_about_z;
using testing::SceneBuilder;
using testing::step;
using testing::trs;

using Pairs = std::vector<std::pair<std::string, std::string>>;

double f32(double v) { return static_cast<double>(static_cast<float>(v)); }

// A chain of `joints` joints 0.2 m apart, each rotating with its own smooth wobble sampled at
// `rate` Hz for `seconds`, the root also translating: a small mocap-like clip (values float32).
Scene wobbling_chain(int joints, double rate, double seconds, unsigned seed = 7) {
  SceneBuilder b;
  std::vector<NodeId> ids;
  for (int j = 0; j < joints; ++j)
    ids.push_back(b.node("j" + std::to_string(j), j ? ids.back() : NodeId(), trs(Vec3(0, j ? 0.2 : 1.0, 0))));
  b.skin("chain", ids);
  Animation& a = b.animation("wobble");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.3, 2.0);
  const auto n = static_cast<std::size_t>(seconds * rate) + 1;
  std::vector<double> times(n);
  for (std::size_t k = 0; k < n; ++k) times[k] = f32(static_cast<double>(k) / rate);
  for (int j = 0; j < joints; ++j) {
    const double fa = u(rng), fb = u(rng), amp = 0.3 * u(rng);
    std::vector<double> v;
    for (double t : times) {
      // Some noise on top, as captured motion has.
      const double noise = 2e-4 * std::sin(37.0 * t + j);
      Quat q = quat_about_z(amp * std::sin(fa * t) + noise) * quat_about_x(0.5 * amp * std::sin(fb * t));
      v.insert(v.end(), {f32(q.x), f32(q.y), f32(q.z), f32(q.w)});
    }
    SceneBuilder::channel(a, ids[static_cast<std::size_t>(j)], Path::rotation, linear(times, v, 4));
  }
  std::vector<double> tv;
  for (double t : times) tv.insert(tv.end(), {f32(0.1 * std::sin(t)), 1.0, f32(0.05 * t)});
  SceneBuilder::channel(a, ids[0], Path::translation, linear(times, tv, 3));
  return b.build();
}

ReduceOptions tolerance(double m) {
  ReduceOptions o;
  o.tolerance_m = m;
  return o;
}

// The error measured here, with the meter over every key time and midpoint, not the stage's.
double measured(const Scene& scene, const Animation& ref, const Animation& cand, double shell) {
  return measure_clip_error(scene, ref, cand, keys_and_midpoints(ref), shell).max_m;
}

// Whether every key of `reduced` is a key of `original` (bit-identical time and value, and for
// CUBICSPLINE tangents: the whole stored key).
bool keys_are_original(const Sampler& original, const Sampler& reduced) {
  const std::size_t c = reduced.stride();
  if (original.stride() != c) return false;  // another layout: not the same keys
  std::size_t j = 0;
  for (std::size_t k = 0; k < reduced.key_count(); ++k) {
    while (j < original.key_count() && original.times[j] != reduced.times[k]) ++j;
    if (j == original.key_count()) return false;
    if (!std::equal(reduced.values.begin() + static_cast<std::ptrdiff_t>(k * c),
                    reduced.values.begin() + static_cast<std::ptrdiff_t>((k + 1) * c),
                    original.values.begin() + static_cast<std::ptrdiff_t>(j * c)))
      return false;
  }
  return true;
}

TEST(ReduceClip, StaysWithinTheToleranceMeasuredInWorldSpace) {
  const Scene scene = wobbling_chain(8, 120, 4);
  const Animation& clip = scene.animations[0];
  for (double tol : {1e-5, 1e-4, 1e-3, 1e-2}) {
    auto r = reduce_clip(scene, clip, tolerance(tol));
    ASSERT_TRUE(r) << r.error().message();
    EXPECT_LE(measured(scene, clip, r->animation, 0.03), tol) << "tolerance " << tol;
    EXPECT_LE(r->max_error_m, tol);
    EXPECT_NEAR(r->max_error_m, measured(scene, clip, r->animation, 0.03), 1e-15);
    EXPECT_LT(r->keys_after.total(), r->keys_before.total()) << tol;
    EXPECT_TRUE(r->within_tolerance);
  }
}

TEST(ReduceClip, KeepsFewerKeysAtALooserTolerance) {
  const Scene scene = wobbling_chain(6, 120, 3);
  std::size_t previous = scene.animations[0].samplers.size() * 361 + 1;
  for (double tol : {1e-5, 1e-4, 1e-3, 1e-2}) {
    auto r = reduce_clip(scene, scene.animations[0], tolerance(tol));
    ASSERT_TRUE(r);
    EXPECT_LT(r->keys_after.total(), previous) << tol;
    previous = r->keys_after.total();
  }
}

TEST(ReduceClip, KeptKeysAreOriginalKeysAndTheEndsStay) {
  const Scene scene = wobbling_chain(5, 60, 2);
  const Animation& clip = scene.animations[0];
  auto r = reduce_clip(scene, clip, tolerance(1e-3));
  ASSERT_TRUE(r);
  ASSERT_EQ(r->animation.samplers.size(), clip.samplers.size());
  for (std::size_t k = 0; k < clip.samplers.size(); ++k) {
    const Sampler& s = r->animation.samplers[k];
    EXPECT_TRUE(keys_are_original(clip.samplers[k], s)) << "sampler " << k;
    EXPECT_EQ(s.times.front(), clip.samplers[k].times.front());
    if (s.key_count() > 1) {
      EXPECT_EQ(s.times.back(), clip.samplers[k].times.back());
    }
  }
  EXPECT_EQ(r->animation.end_time(), clip.end_time());
  EXPECT_EQ(r->animation.channels, clip.channels);
}

TEST(ReduceClip, AStraightLineNeedsTwoKeysAndAConstantTrackOne) {
  SceneBuilder b;
  NodeId n = b.node("n", NodeId(), trs(Vec3(0, 0, 0)));
  NodeId m = b.node("m", n, trs(Vec3(0, 1, 0)));
  b.skin("s", {n, m});
  Animation& a = b.animation("line");
  std::vector<double> times, line, still;
  for (int k = 0; k <= 10; ++k) {
    times.push_back(k * 0.125);
    line.insert(line.end(), {k * 0.25, 0, 0});
    still.insert(still.end(), {0, 1, 0});
  }
  SceneBuilder::channel(a, n, Path::translation, linear(times, line, 3));
  SceneBuilder::channel(a, m, Path::translation, linear(times, still, 3));
  Scene scene = b.build();
  auto r = reduce_clip(scene, scene.animations[0], tolerance(1e-6));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.samplers[0].times, (std::vector<double>{0.0, 1.25}));
  EXPECT_EQ(r->animation.samplers[1].key_count(), 1u);
  EXPECT_EQ(r->constant_tracks, 1u);
  EXPECT_LE(r->max_error_m, 1e-12);
}

TEST(ReduceClip, AParentsErrorCountsInItsChildren) {
  // A long arm: a small rotation error at the shoulder is a large one at the hand. Per-track
  // tolerances alone would miss it; the bound must still hold at the hand.
  SceneBuilder b;
  NodeId shoulder = b.node("shoulder");
  NodeId hand = b.node("hand", shoulder, trs(Vec3(2.0, 0, 0)));
  b.skin("arm", {shoulder, hand});
  Animation& a = b.animation("swing");
  std::vector<double> times, v;
  for (int k = 0; k <= 240; ++k) {
    const double t = k / 120.0;
    times.push_back(f32(t));
    Quat q = quat_about_z(0.8 * std::sin(3 * t) + 1e-3 * std::sin(50 * t));
    v.insert(v.end(), {f32(q.x), f32(q.y), f32(q.z), f32(q.w)});
  }
  SceneBuilder::channel(a, shoulder, Path::rotation, linear(times, v, 4));
  SceneBuilder::channel(a, hand, Path::rotation, linear(times, v, 4));  // shared values, own sampler
  Scene scene = b.build();
  for (double tol : {1e-4, 1e-3}) {
    auto r = reduce_clip(scene, scene.animations[0], tolerance(tol));
    ASSERT_TRUE(r);
    EXPECT_LE(measured(scene, scene.animations[0], r->animation, 0.03), tol);
    // The shoulder drives 2 m of arm, the hand only its 3 cm shell: it needs more keys.
    EXPECT_GT(r->animation.samplers[0].key_count(), r->animation.samplers[1].key_count()) << tol;
  }
}

TEST(ReduceClip, ShellPointsCatchRotationOfAnEndJoint) {
  SceneBuilder b;
  NodeId root = b.node("root");
  NodeId end = b.node("end", root, trs(Vec3(0, 1, 0)));
  b.skin("s", {root, end});
  Animation& a = b.animation("twist");
  std::vector<double> times, v;
  for (int k = 0; k <= 100; ++k) {
    times.push_back(k * 0.01);
    Quat q = quat_about_x(0.2 * std::sin(6.0 * k * 0.01));
    v.insert(v.end(), {q.x, q.y, q.z, q.w});
  }
  SceneBuilder::channel(a, end, Path::rotation, linear(times, v, 4));
  Scene scene = b.build();
  ReduceOptions o = tolerance(1e-4);
  o.shell_m = 0;  // without the shell an end joint's own rotation moves nothing measured
  auto none = reduce_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(none);
  EXPECT_EQ(none->constant_tracks, 1u);  // one key, and the clip's end (its only track)
  EXPECT_EQ(none->animation.samplers[0].times, (std::vector<double>{0.0, times.back()}));
  o.shell_m = 0.03;
  auto shell = reduce_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(shell);
  EXPECT_GT(shell->animation.samplers[0].key_count(), 5u);
  EXPECT_LE(measured(scene, scene.animations[0], shell->animation, 0.03), 1e-4);
}

TEST(ReduceClip, MaxGapCapsTheSpacingOfKeptKeys) {
  SceneBuilder b;
  NodeId n = b.node("n");
  b.skin("s", {n});
  Animation& a = b.animation("line");
  std::vector<double> times, v;
  for (int k = 0; k <= 40; ++k) {
    times.push_back(k * 0.125);
    v.insert(v.end(), {k * 0.125, 0, 0});
  }
  SceneBuilder::channel(a, n, Path::translation, linear(times, v, 3));
  Scene scene = b.build();
  ReduceOptions o = tolerance(1e-4);
  o.max_gap_s = 1.0;
  auto r = reduce_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(r);
  const std::vector<double>& kept = r->animation.samplers[0].times;
  EXPECT_EQ(kept.size(), 6u);  // 0, 1, 2, 3, 4, 5
  for (std::size_t k = 1; k < kept.size(); ++k) EXPECT_LE(kept[k] - kept[k - 1], 1.0);
}

TEST(ReduceClip, StepTracksStayStepAndDropRepeatedValues) {
  SceneBuilder b;
  NodeId n = b.node("n");
  b.skin("s", {n});
  Animation& a = b.animation("steps");
  SceneBuilder::channel(a, n, Path::scale,
                        step({0, 1, 2, 3, 4}, {1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 1, 1, 1}, 3));
  Scene scene = b.build();
  auto r = reduce_clip(scene, scene.animations[0], tolerance(1e-4));
  ASSERT_TRUE(r);
  const Sampler& s = r->animation.samplers[0];
  EXPECT_EQ(s.interpolation, Interpolation::step);
  EXPECT_EQ(s.times, (std::vector<double>{0, 2, 4}));
  EXPECT_EQ(r->max_error_m, 0.0);
}

TEST(ReduceClip, FlattensCubicSplineWithinTolerance) {
  SceneBuilder b;
  NodeId root = b.node("root");
  NodeId tip = b.node("tip", root, trs(Vec3(0, 1, 0)));
  b.skin("s", {root, tip});
  Animation& a = b.animation("cubic");
  std::vector<double> times, v;
  for (int k = 0; k <= 30; ++k) {
    const double t = k / 10.0;
    times.push_back(t);
    const Quat q = quat_about_z(std::sin(t));
    // Tangents of the rotation angle's derivative, roughly: the curve is smooth either way.
    v.insert(v.end(), {0, 0, 0.5 * std::cos(t) * q.w, 0, q.x, q.y, q.z, q.w,
                       0, 0, 0.5 * std::cos(t) * q.w, 0});
  }
  SceneBuilder::channel(a, root, Path::rotation, cubic(times, v, 4));
  Scene scene = b.build();
  auto r = reduce_clip(scene, scene.animations[0], tolerance(1e-4));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.samplers[0].interpolation, Interpolation::linear);
  EXPECT_LE(measured(scene, scene.animations[0], r->animation, 0.03), 1e-4);
  EXPECT_TRUE(r->within_tolerance);
}

TEST(ReduceClip, TheBoundHoldsInsideAnEaseInOutCubicWhoseChordMatchesAtTheMidpoints) {
  const Scene scene = ease_in_out();
  const Animation& clip = scene.animations[0];
  // What measuring at the keys and midpoints alone would not see: the chord there is exact.
  Animation chord = clip;
  for (Sampler& s : chord.samplers) {
    Sampler lin;
    lin.interpolation = Interpolation::linear;
    lin.components = s.components;
    lin.times = s.times;
    for (std::size_t k = 0; k < s.key_count(); ++k) {
      const std::span<const double> v = s.value(k);
      lin.values.insert(lin.values.end(), v.begin(), v.end());
    }
    s = std::move(lin);
  }
  ASSERT_LT(measured(scene, clip, chord, 0.03), 1e-9);
  ASSERT_GT(dense(scene, clip, chord, 0.03), 9e-3);
  for (bool keep : {false, true}) {
    ReduceOptions o = tolerance(1e-4);
    o.keep_cubic = keep;
    auto r = reduce_clip(scene, clip, o);
    ASSERT_TRUE(r) << r.error().message();
    const double truth = dense(scene, clip, r->animation, 0.03);
    EXPECT_LE(truth, 1e-4) << "keep_cubic " << keep;
    EXPECT_LE(r->max_error_m, 1e-4);
    // The figure is the clip's maximum: within 1% (or 1e-9 m) of the dense measurement.
    EXPECT_NEAR(r->max_error_m, truth, std::max(1e-9, 0.01 * truth)) << "keep_cubic " << keep;
    EXPECT_TRUE(r->within_tolerance);
    EXPECT_EQ(r->animation.samplers[0].interpolation,
              keep ? Interpolation::cubic_spline : Interpolation::linear);
  }
}

TEST(ReduceClip, TheBoundHoldsJustBeforeAStepJump) {
  // A STEP rotation on the root and a LINEAR translation of the tip: the world error just before
  // a jump combines the held value with the tip's motion, which no key time shows.
  SceneBuilder b;
  NodeId root = b.node("root");
  NodeId tip = b.node("tip", root, trs(Vec3(0, 1, 0)));
  b.skin("s", {root, tip});
  Animation& a = b.animation("step");
  std::vector<double> times, rv, tv;
  for (int k = 0; k <= 40; ++k) {
    times.push_back(f32(k / 10.0));
    const Quat q = quat_about_z(f32(0.002 * k + 1e-5 * (k % 3)));
    rv.insert(rv.end(), {q.x, q.y, q.z, q.w});
    tv.insert(tv.end(), {f32(0.05 * std::sin(k)), 1, 0});
  }
  SceneBuilder::channel(a, root, Path::rotation, step(times, rv, 4));
  SceneBuilder::channel(a, tip, Path::translation, linear(times, tv, 3));
  const Scene scene = b.build();
  auto r = reduce_clip(scene, scene.animations[0], tolerance(1e-3));
  ASSERT_TRUE(r);
  const double truth = dense(scene, scene.animations[0], r->animation, 0.03);
  EXPECT_LE(truth, 1e-3);
  EXPECT_NEAR(r->max_error_m, truth, std::max(1e-9, 0.01 * truth));
}

TEST(ReduceClip, ToleranceOfHeightIsAFractionOfTheRigsHeight) {
  const Scene scene = wobbling_chain(8, 120, 2);  // joints from y = 1 to y = 2.4: height 1.4
  ReduceOptions o;
  o.tolerance_of_height = 1e-4;
  auto r = reduce_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->tolerance_m, 1.4e-4, 1e-12);
  EXPECT_LE(dense(scene, scene.animations[0], r->animation, 0.03), 1.4e-4);
  auto metres = reduce_clip(scene, scene.animations[0], tolerance(1e-4));
  ASSERT_TRUE(metres);
  EXPECT_LT(r->keys_after.total(), metres->keys_after.total());  // it uses the looser bound
}

// A root whose translation and rotation are CUBICSPLINE curves with their exact derivatives as
// tangents: x = 0.3 sin t, rotation by sin t about z, keys every 0.05 s for 3 s.
Scene smooth_cubic_root() {
  SceneBuilder b;
  NodeId root = b.node("root");
  NodeId tip = b.node("tip", root, trs(Vec3(0, 1, 0)));
  b.skin("s", {root, tip});
  Animation& a = b.animation("smooth");
  std::vector<double> times, tv, rv;
  for (int k = 0; k <= 60; ++k) {
    const double t = k / 20.0;
    times.push_back(t);
    const double dx = f32(0.3 * std::cos(t)), x = f32(0.3 * std::sin(t));
    tv.insert(tv.end(), {dx, 0, 0, x, 0, 0, dx, 0, 0});
    const double half = std::sin(t) / 2, dhalf = std::cos(t) / 2;  // half angle and its rate
    const double dz = f32(std::cos(half) * dhalf), dw = f32(-std::sin(half) * dhalf);
    rv.insert(rv.end(), {0, 0, dz, dw, 0, 0, f32(std::sin(half)), f32(std::cos(half)), 0, 0, dz, dw});
  }
  SceneBuilder::channel(a, root, Path::translation, cubic(times, tv, 3));
  SceneBuilder::channel(a, root, Path::rotation, cubic(times, rv, 4));
  return b.build();
}

ReduceOptions keep_cubic(double m) {
  ReduceOptions o = tolerance(m);
  o.keep_cubic = true;
  return o;
}

TEST(ReduceClip, KeepCubicKeepsFewerCubicKeysWithTheirTangents) {
  const Scene scene = smooth_cubic_root();
  const Animation& clip = scene.animations[0];
  for (double tol : {1e-5, 1e-4, 1e-3}) {
    SCOPED_TRACE("tolerance " + std::to_string(tol));
    auto kept = reduce_clip(scene, clip, keep_cubic(tol));
    auto flat = reduce_clip(scene, clip, tolerance(tol));
    ASSERT_TRUE(kept && flat);
    EXPECT_LE(measured(scene, clip, kept->animation, 0.03), tol);
    EXPECT_TRUE(kept->within_tolerance);
    for (std::size_t k = 0; k < clip.samplers.size(); ++k) {
      const Sampler& s = kept->animation.samplers[k];
      EXPECT_EQ(s.interpolation, Interpolation::cubic_spline);
      EXPECT_GT(s.key_count(), 1u);
      EXPECT_LT(s.key_count(), clip.samplers[k].key_count());
      EXPECT_TRUE(keys_are_original(clip.samplers[k], s)) << "sampler " << k;
      EXPECT_EQ(s.times.back(), clip.samplers[k].times.back());
    }
    // The curve between kept keys is the curve: far fewer keys than LINEAR pieces need.
    EXPECT_LT(2 * kept->keys_after.total(), flat->keys_after.total());
  }
}

TEST(ReduceClip, KeepCubicSeesTheCurveBulgeBetweenKeysThatAgree) {
  // Every key at x = 0, tangents alternating +-1 m/s: the curve is td/4 = 2.5 cm off halfway.
  SceneBuilder b;
  NodeId root = b.node("root");
  b.skin("s", {root});
  Animation& a = b.animation("bulge");
  std::vector<double> times, v;
  for (int k = 0; k <= 10; ++k) {
    times.push_back(k / 10.0);
    const double m = k % 2 ? -1.0 : 1.0;
    v.insert(v.end(), {m, 0, 0, 0, 0, 0, m, 0, 0});
  }
  SceneBuilder::channel(a, root, Path::translation, cubic(times, v, 3));
  Scene scene = b.build();
  auto r = reduce_clip(scene, scene.animations[0], keep_cubic(1e-4));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->constant_tracks, 0u);
  EXPECT_LE(measured(scene, scene.animations[0], r->animation, 0.03), 1e-4);
  EXPECT_EQ(r->animation.samplers[0].key_count(), 11u);  // no key can go
  EXPECT_EQ(r->keys_restored, 0u);  // the track's own check saw it, not only the measurement
}

TEST(ReduceClip, KeepCubicLeavesAConstantCurveOneLinearKey) {
  // Tangents of 1 um/s: the curve strays by 25 nm between keys, so it is constant at 0.1 mm.
  SceneBuilder b;
  NodeId root = b.node("root");
  NodeId tip = b.node("tip", root, trs(Vec3(0, 1, 0)));
  b.skin("s", {root, tip});
  Animation& a = b.animation("still");
  std::vector<double> times, v;
  for (int k = 0; k <= 10; ++k) {
    times.push_back(k / 10.0);
    const double m = k % 2 ? -1e-6 : 1e-6;
    v.insert(v.end(), {m, 0, 0, 0.5, 1, 0, m, 0, 0});
  }
  SceneBuilder::channel(a, root, Path::translation, cubic(times, v, 3));
  // The tip turns, so the clip's end is kept by another track.
  SceneBuilder::channel(a, tip, Path::rotation,
                        linear({0, 1}, {0, 0, 0, 1, 0, 0, f32(std::sin(0.5)), f32(std::cos(0.5))}, 4));
  Scene scene = b.build();
  auto r = reduce_clip(scene, scene.animations[0], keep_cubic(1e-4));
  ASSERT_TRUE(r);
  // glTF wants two keys or more of a CUBICSPLINE sampler; one key is one key in any interpolation.
  const Sampler& s = r->animation.samplers[0];
  EXPECT_EQ(s.interpolation, Interpolation::linear);
  ASSERT_EQ(s.key_count(), 1u);
  EXPECT_EQ(s.values, (std::vector<double>{0.5, 1, 0}));
  EXPECT_EQ(r->constant_tracks, 1u);
}

TEST(ReduceClip, ReducesMorphWeightsAgainstTheirOwnTolerance) {
  SceneBuilder b;
  NodeId face = b.node("face");
  b.scene().node(face).morph_target_count = 2;
  Animation& a = b.animation("talk");
  std::vector<double> times, w;
  for (int k = 0; k <= 100; ++k) {
    const double t = k / 50.0;
    times.push_back(t);
    w.insert(w.end(), {0.5 + 0.5 * std::sin(2 * t), t / 2});
  }
  SceneBuilder::channel(a, face, Path::weights, linear(times, w, 2));
  Scene scene = b.build();
  ReduceOptions o = tolerance(1e-4);
  o.weights_tolerance = 1e-3;
  auto r = reduce_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(r);
  EXPECT_LT(r->keys_after[Path::weights], 101u);
  EXPECT_LE(r->max_weight_error, 1e-3);
  std::vector<double> x(2), y(2);
  for (double t : keys_and_midpoints(scene.animations[0])) {
    evaluate(scene.animations[0].samplers[0], false, t, x);
    evaluate(r->animation.samplers[0], false, t, y);
    EXPECT_LE(std::max(std::abs(x[0] - y[0]), std::abs(x[1] - y[1])), 1e-3) << t;
  }
}

TEST(ReduceClip, DropRestRemovesChannelsThatRepeatTheRestPose) {
  SceneBuilder b;
  NodeId root = b.node("root", NodeId(), trs(Vec3(0, 1, 0)));
  NodeId tip = b.node("tip", root, trs(Vec3(0, 0.5, 0)));
  b.skin("s", {root, tip});
  Animation& a = b.animation("a");
  SceneBuilder::channel(a, root, Path::rotation,
                        linear({0, 1, 2}, {0, 0, 0, 1, 0, 0, 0.0998, 0.995, 0, 0, 0, 1}, 4));
  SceneBuilder::channel(a, tip, Path::translation, linear({0, 2}, {0, 0.5, 0, 0, 0.5, 0}, 3));
  SceneBuilder::channel(a, root, Path::translation, linear({0, 2}, {0, 2, 0, 0, 2, 0}, 3));
  Scene scene = b.build();
  ReduceOptions o = tolerance(1e-4);
  o.drop_rest = true;
  auto r = reduce_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->rest_tracks_dropped, 1u);
  ASSERT_EQ(r->animation.channels.size(), 2u);
  EXPECT_EQ(r->animation.samplers.size(), 2u);
  for (const Channel& c : r->animation.channels)
    EXPECT_FALSE(c.node == tip && c.path == Path::translation);
  EXPECT_LE(measured(scene, scene.animations[0], r->animation, 0.03), 1e-4);
  o.drop_rest = false;
  auto kept = reduce_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->animation.channels.size(), 3u);
}

TEST(ReduceClip, DropRestKeepsOneChannelWhenEveryOneIsRest) {
  SceneBuilder b;
  NodeId n = b.node("n", NodeId(), trs(Vec3(1, 0, 0)));
  b.skin("s", {n});
  Animation& a = b.animation("still");
  SceneBuilder::channel(a, n, Path::translation, linear({0, 1}, {1, 0, 0, 1, 0, 0}, 3));
  Scene scene = b.build();
  ReduceOptions o;
  o.drop_rest = true;
  auto r = reduce_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.channels.size(), 1u);  // glTF needs one
  EXPECT_EQ(r->animation.end_time(), 1.0);      // and the clip keeps its length
}

TEST(ReduceClip, AClipOfConstantTracksKeepsItsEnd) {
  SceneBuilder b;
  NodeId n = b.node("n");
  b.skin("s", {n});
  Animation& a = b.animation("still");
  SceneBuilder::channel(a, n, Path::translation, linear({0, 1, 2, 3}, std::vector<double>(12, 0.5), 3));
  Scene scene = b.build();
  auto r = reduce_clip(scene, scene.animations[0], ReduceOptions{});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.end_time(), 3.0);
  EXPECT_EQ(r->animation.samplers[0].key_count(), 2u);
}

TEST(ReduceClip, ASharedSamplerIsReducedOnceForTheStrictestChannel) {
  Scene scene = wobbling_chain(3, 60, 2);
  Animation& a = scene.animations[0];
  // joints 1 and 2 share joint 1's sampler.
  a.channels[2].sampler = a.channels[1].sampler;
  a.samplers.erase(a.samplers.begin() + 2);
  for (Channel& c : a.channels)
    if (c.sampler > 2) --c.sampler;
  auto r = reduce_clip(scene, a, tolerance(1e-4));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.samplers.size(), a.samplers.size());
  EXPECT_EQ(r->animation.channels[2].sampler, r->animation.channels[1].sampler);
  EXPECT_LE(measured(scene, a, r->animation, 0.03), 1e-4);
}

TEST(ReduceClip, AnAnimationWithoutChannelsComesBackUnchanged) {
  Scene scene = wobbling_chain(2, 30, 1);
  Animation empty;
  empty.name = "empty";
  auto r = reduce_clip(scene, empty, ReduceOptions{});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.name, "empty");
  EXPECT_TRUE(r->animation.channels.empty());
}

// ---------------------------------------------------------------------------------------------
// the stage and its options

Result<std::unique_ptr<Stage>> make(Pairs options) {
  MapOptionSource source(std::move(options), "test.yaml:4:5");
  OptionReader in(&source, "reduce");
  return reduce_stage_info().make(in);
}

void expect_rejected(Pairs options, const std::string& mention) {
  auto stage = make(options);
  ASSERT_FALSE(stage) << options.front().first << "=" << options.front().second;
  EXPECT_NE(stage.error().message().find(mention), std::string::npos) << stage.error().message();
}

TEST(ReduceOptions, DefaultsMakeAStage) { EXPECT_TRUE(make({})); }
TEST(ReduceOptions, RejectsZeroTolerance) { expect_rejected({{"tolerance_m", "0"}}, "'tolerance_m'"); }
TEST(ReduceOptions, RejectsNegativeTolerance) { expect_rejected({{"tolerance_m", "-1e-4"}}, "'tolerance_m'"); }
TEST(ReduceOptions, RejectsTextTolerance) { expect_rejected({{"tolerance_m", "tight"}}, "'tolerance_m'"); }
TEST(ReduceOptions, RejectsNegativeShell) { expect_rejected({{"shell_m", "-0.03"}}, "'shell_m'"); }
TEST(ReduceOptions, RejectsNegativeMaxGap) { expect_rejected({{"max_gap_s", "-1"}}, "'max_gap_s'"); }
TEST(ReduceOptions, RejectsZeroWeightsTolerance) {
  expect_rejected({{"weights_tolerance", "0"}}, "'weights_tolerance'");
}
TEST(ReduceOptions, RejectsZeroToleranceOfHeight) {
  expect_rejected({{"tolerance_of_height", "0"}}, "'tolerance_of_height'");
}
TEST(ReduceOptions, RejectsBothToleranceForms) {
  expect_rejected({{"tolerance_m", "1e-4"}, {"tolerance_of_height", "1e-4"}}, "not both");
}
TEST(ReduceOptions, AcceptsToleranceOfHeightAlone) { EXPECT_TRUE(make({{"tolerance_of_height", "1e-4"}})); }
TEST(ReduceOptions, RejectsNonBooleanDropRest) { expect_rejected({{"drop_rest", "2"}}, "'drop_rest'"); }
TEST(ReduceOptions, RejectsNonBooleanKeepCubic) {
  expect_rejected({{"keep_cubic", "sometimes"}}, "'keep_cubic'");
}
TEST(ReduceOptions, RejectsUnknownOptions) {
  expect_rejected({{"tolerance", "1e-4"}}, "did you mean 'tolerance_m'");
}

TEST(ReduceStage, ReducesTheJobAndReportsTheMeasuredError) {
  const Scene scene = wobbling_chain(4, 60, 2);
  auto stage = make({{"tolerance_m", "1e-3"}});
  ASSERT_TRUE(stage);
  Job job;
  job.input = "chain.glb";
  job.asset.emplace();
  job.asset->scene = scene;
  StageReport report;
  RunContext ctx{report, "."};
  ASSERT_TRUE((*stage)->run(job, ctx));
  auto figure = [&](const std::string& name) {
    for (const Figure& f : report.figures)
      if (f.name == name) return f.value;
    ADD_FAILURE() << "no figure " << name;
    return -1.0;
  };
  EXPECT_LT(figure("keys_after"), figure("keys_before"));
  EXPECT_LE(figure("max_error_m"), 1e-3);
  EXPECT_GT(figure("animations[0].rotation.keys_before"), figure("animations[0].rotation.keys_after"));
  EXPECT_LE(figure("animations[0].max_error_m"), 1e-3);
  EXPECT_GE(figure("animations[0].worst_node"), 0);
  // The worst node is named for people, as the scene names it.
  const auto worst = std::find_if(report.figures.begin(), report.figures.end(),
                                  [](const Figure& f) { return f.name == "animations[0].worst_node"; });
  ASSERT_NE(worst, report.figures.end());
  const std::string& name = scene.nodes[static_cast<std::size_t>(worst->value)].name;
  EXPECT_FALSE(name.empty());
  EXPECT_EQ(worst->label, name);
  EXPECT_NEAR(figure("animations[0].max_error_of_height"),
              figure("animations[0].max_error_m") / figure("skeleton_height_m"), 1e-15);
  EXPECT_TRUE(report.warnings.empty());
  EXPECT_LE(measured(scene, scene.animations[0], job.asset->scene.animations[0], 0.03), 1e-3);
}

TEST(ReduceStage, SaysWhenFlatteningACubicTakesMoreKeysThanItHad) {
  // The ease-in/out cubic has 7 keys; LINEAR keys within 0.1 mm need many more of them.
  for (bool keep : {false, true}) {
    auto stage = make({{"tolerance_m", "1e-4"}, {"keep_cubic", keep ? "true" : "false"}});
    ASSERT_TRUE(stage);
    Job job;
    job.input = "ease.glb";
    job.asset.emplace();
    job.asset->scene = testing::ease_in_out();
    StageReport report;
    RunContext ctx{report, "."};
    ASSERT_TRUE((*stage)->run(job, ctx));
    const bool warned = std::any_of(report.warnings.begin(), report.warnings.end(), [](const StageWarning& w) {
      return w.code == "REDUCE_CUBIC_TAKES_MORE_KEYS" && w.path == "animations[0]" &&
             w.message.find("flattening CUBICSPLINE to LINEAR") != std::string::npos &&
             w.message.find("--keep-cubic") != std::string::npos;
    });
    EXPECT_EQ(warned, !keep) << (report.warnings.empty() ? "" : report.warnings[0].text());
  }
}

TEST(ReduceStage, FailsWithoutAScene) {
  auto stage = make({});
  ASSERT_TRUE(stage);
  Job job;
  StageReport report;
  RunContext ctx{report, "."};
  EXPECT_FALSE((*stage)->run(job, ctx));
}

}  // namespace
}  // namespace skelpipe
