// Stage `resample`: the time grid, exact values at the new times, interpolation, hemispheres,
// and each option broken alone.
#include "skelpipe/stages/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "skelpipe/sample/sampler.h"
#include "support/dense_error.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::cubic;
using testing::dense;
using testing::ease_in_out;
using testing::linear;
using testing::quat_about_z;
using testing::SceneBuilder;
using testing::step;
using testing::three_joints;
using testing::ThreeJoints;

using Pairs = std::vector<std::pair<std::string, std::string>>;

double f32(double v) { return static_cast<double>(static_cast<float>(v)); }

std::vector<double> eval(const Sampler& s, bool rotation, double t) {
  std::vector<double> out(static_cast<std::size_t>(s.components));
  evaluate(s, rotation, t, out);
  return out;
}

ResampleOptions at_fps(double fps) {
  ResampleOptions o;
  o.fps = fps;
  return o;
}

// Every sampler of `out` (all resampled) against `in` at out's own key times.
void expect_exact(const Animation& in, const Animation& out, double tol) {
  ASSERT_EQ(in.samplers.size(), out.samplers.size());
  for (const Channel& c : in.channels) {
    const Sampler& a = in.samplers[static_cast<std::size_t>(c.sampler)];
    const Sampler& b = out.samplers[static_cast<std::size_t>(c.sampler)];
    const bool rotation = c.path == Path::rotation;
    for (double t : b.times) {
      std::vector<double> va = eval(a, rotation, t), vb = eval(b, rotation, t);
      double plus = 0, minus = 0;
      for (std::size_t i = 0; i < va.size(); ++i) {
        plus = std::max(plus, std::abs(va[i] - vb[i]));
        minus = std::max(minus, std::abs(va[i] + vb[i]));
      }
      EXPECT_LE(rotation ? std::min(plus, minus) : plus, tol)
          << to_string(c.path) << " of node " << c.node.value << " at t=" << t;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// the grid

TEST(ResampleTimes, AreIOverFpsFromZeroThenTheEnd) {
  ThreeJoints t = three_joints();  // keys 0 .. 2 s
  auto times = resample_times(t.scene.animations[0], at_fps(3));
  ASSERT_TRUE(times) << times.error().message();
  std::vector<double> want;
  for (int i = 0; i <= 6; ++i) want.push_back(f32(i / 3.0));
  EXPECT_EQ(*times, want);  // 6/3 = 2 is the end: not doubled
}

TEST(ResampleTimes, AddTheExactEndWhenTheGridMissesIt) {
  ThreeJoints t = three_joints();
  auto times = resample_times(t.scene.animations[0], at_fps(0.8));  // 0, 1.25, then 2
  ASSERT_TRUE(times);
  EXPECT_EQ(*times, (std::vector<double>{0.0, 1.25, 2.0}));
}

TEST(ResampleTimes, AGridTimeWithinAThousandthOfAFrameOfTheEndIsTheEnd) {
  SceneBuilder b;
  NodeId n = b.node("n");
  Animation& a = b.animation("a");
  const double end = f32(1.0 + 1e-5);  // 1e-5 s past the 30 fps grid time 1.0
  SceneBuilder::channel(a, n, Path::translation, linear({0, end}, {0, 0, 0, 1, 0, 0}, 3));
  auto times = resample_times(a, at_fps(30));
  ASSERT_TRUE(times);
  ASSERT_EQ(times->size(), 31u);
  EXPECT_EQ(times->back(), end);
}

TEST(ResampleTimes, AreFloat32) {
  ThreeJoints t = three_joints();
  auto times = resample_times(t.scene.animations[0], at_fps(7));
  ASSERT_TRUE(times);
  for (double x : *times) EXPECT_EQ(x, f32(x));
  EXPECT_EQ((*times)[1], f32(1.0 / 7));
}

TEST(ResampleTimes, ExplicitTimesInsideTheRangeThenTheEnd) {
  ThreeJoints t = three_joints();
  ResampleOptions o;
  o.times = {0.1, 0.7, 1.9, 2.0, 2.5};
  auto times = resample_times(t.scene.animations[0], o);
  ASSERT_TRUE(times);
  EXPECT_EQ(*times, (std::vector<double>{f32(0.1), f32(0.7), f32(1.9), 2.0}));
}

TEST(ResampleTimes, StartAndEndTrimTheRange) {
  ThreeJoints t = three_joints();
  ResampleOptions o = at_fps(2);
  o.start_s = 0.5;
  o.end_s = 1.25;
  auto times = resample_times(t.scene.animations[0], o);
  ASSERT_TRUE(times);
  EXPECT_EQ(*times, (std::vector<double>{0.5, 1.0, 1.25}));
}

TEST(ResampleTimes, StartAfterTheClipIsAnError) {
  ThreeJoints t = three_joints();
  ResampleOptions o;
  o.start_s = 3;
  auto times = resample_times(t.scene.animations[0], o);
  ASSERT_FALSE(times);
  EXPECT_NE(times.error().message().find("after the clip's last key"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// values

TEST(ResampleClip, SamplesEqualTheInputAtTheOutputTimes) {
  ThreeJoints t = three_joints();
  for (double fps : {1.0, 7.0, 30.0, 119.0}) {
    auto r = resample_clip(t.scene, t.scene.animations[0], at_fps(fps));
    ASSERT_TRUE(r) << r.error().message();
    expect_exact(t.scene.animations[0], r->animation, 1e-7);  // float32 storage
  }
}

TEST(ResampleClip, KeepsTheLastKeyTimeAndTheChannels) {
  ThreeJoints t = three_joints();
  auto r = resample_clip(t.scene, t.scene.animations[0], at_fps(7));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.end_time(), t.scene.animations[0].end_time());
  EXPECT_EQ(r->animation.channels, t.scene.animations[0].channels);
  EXPECT_EQ(r->animation.name, "four_keys");
  for (const Sampler& s : r->animation.samplers) EXPECT_EQ(s.times, r->animation.samplers[0].times);
}

TEST(ResampleClip, ResampledSamplersShareOneArrayOfTimes) {
  ThreeJoints t = three_joints();
  auto r = resample_clip(t.scene, t.scene.animations[0], at_fps(30));
  ASSERT_TRUE(r);
  ASSERT_GT(r->animation.samplers.size(), 1u);
  for (const Sampler& s : r->animation.samplers)
    EXPECT_TRUE(s.times.shares_with(r->animation.samplers[0].times));
}

TEST(ResampleClip, OutputIsLinearByDefaultAndKeepLeavesStepChannelsStep) {
  ThreeJoints t = three_joints();  // tip scale is STEP
  auto lin = resample_clip(t.scene, t.scene.animations[0], at_fps(4));
  ASSERT_TRUE(lin);
  for (const Sampler& s : lin->animation.samplers) EXPECT_EQ(s.interpolation, Interpolation::linear);
  ResampleOptions o = at_fps(4);
  o.interpolation = ResampleInterpolation::keep;
  auto kept = resample_clip(t.scene, t.scene.animations[0], o);
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->animation.samplers[0].interpolation, Interpolation::linear);
  EXPECT_EQ(kept->animation.samplers[2].interpolation, Interpolation::step);
  expect_exact(t.scene.animations[0], kept->animation, 1e-7);
}

TEST(ResampleClip, CubicSplineIsSampledAndBecomesLinear) {
  SceneBuilder b;
  NodeId n = b.node("n");
  Animation& a = b.animation("cubic");
  // (in-tangent, value, out-tangent) per key.
  SceneBuilder::channel(a, n, Path::translation,
                        cubic({0, 1, 3}, {0, 0, 0, 0, 0, 0, 1, 2, 0,
                                          -1, 0, 0, 1, 1, 0, 0, 3, 0,
                                          2, 0, 1, -1, 0, 0, 0, 0, 0}, 3));
  Quat q0 = quat_about_z(0.3), q1 = quat_about_z(1.5);
  SceneBuilder::channel(a, n, Path::rotation,
                        cubic({0, 3}, {0, 0, 0, 0, q0.x, q0.y, q0.z, q0.w, 0, 0, 0.2, 0,
                                       0, 0, 0.1, 0, q1.x, q1.y, q1.z, q1.w, 0, 0, 0, 0}, 4));
  Scene scene = b.build();
  auto r = resample_clip(scene, scene.animations[0], at_fps(10));
  ASSERT_TRUE(r);
  for (const Sampler& s : r->animation.samplers) {
    EXPECT_EQ(s.interpolation, Interpolation::linear);
    EXPECT_EQ(s.key_count(), 31u);
  }
  expect_exact(scene.animations[0], r->animation, 1e-7);
}

TEST(ResampleClip, TheMeasuredErrorIsTheMaximumOverTheWholeClip) {
  // Keys every 0.5 s resampled at 3 Hz: the grid misses the keys, and between them the source
  // eases in and out where a chord would not.
  const Scene scene = ease_in_out();
  ResampleOptions o = at_fps(3);
  EXPECT_FALSE(resample_clip(scene, scene.animations[0], o)->error);  // only when asked
  o.measure_error = true;
  auto r = resample_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(r);
  ASSERT_TRUE(r->error);
  const double truth = dense(scene, scene.animations[0], r->animation, kDefaultShellM);
  EXPECT_GT(truth, 1e-2);
  EXPECT_NEAR(r->error->max_m, truth, 0.01 * truth);
}

TEST(ResampleClip, TheMeasuredErrorOfAStepSourceSeesTheJump) {
  // STEP input made LINEAR: the output ramps where the input jumps, and the largest error is
  // right before or at a jump, between grid times.
  SceneBuilder b;
  NodeId n = b.node("n");
  Animation& a = b.animation("step");
  SceneBuilder::channel(a, n, Path::translation,
                        step({0, 0.35, 0.8, 1}, {0, 0, 0, 1, 0, 0, 0, 0, 0, 0.5, 0, 0}, 3));
  Scene scene = b.build();
  ResampleOptions o = at_fps(4);
  o.measure_error = true;
  auto r = resample_clip(scene, scene.animations[0], o);
  ASSERT_TRUE(r);
  const double truth = dense(scene, scene.animations[0], r->animation, kDefaultShellM);
  EXPECT_NEAR(r->error->max_m, truth, 0.01 * truth);
  EXPECT_GT(truth, 0.5);
}

TEST(ResampleTimes, ACountBeyondTheLimitIsRefusedBeforeAllocating) {
  SceneBuilder b;
  NodeId n = b.node("n");
  Animation& a = b.animation("long");
  SceneBuilder::channel(a, n, Path::translation, linear({0, 2000}, {0, 0, 0, 1, 0, 0}, 3));
  Scene scene = b.build();
  auto r = resample_times(scene.animations[0], at_fps(10000));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("fps: 10000 Hz over 2000 s would make 20000002 key times"),
            std::string::npos)
      << r.error().message();
  EXPECT_TRUE(resample_times(scene.animations[0], at_fps(1000)));
  ResampleOptions o;
  o.start_s = std::nan("");
  EXPECT_FALSE(resample_times(scene.animations[0], o));
  o = at_fps(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(resample_times(scene.animations[0], o));
  o = ResampleOptions{};
  o.end_s = std::nan("");
  EXPECT_FALSE(resample_times(scene.animations[0], o));
}

TEST(ResampleClip, KeepsTheLastKeyTimeWhenTheFirstKeyIsLate) {
  // Keys from 0.4 s to 1.3 s: glTF plays from 0, so the output starts at 0 (holding the first
  // value) and ends at the same last key time: the duration is unchanged.
  SceneBuilder b;
  NodeId n = b.node("n");
  Animation& a = b.animation("late");
  SceneBuilder::channel(a, n, Path::translation, linear({f32(0.4), f32(1.3)}, {0, 0, 0, 1, 0, 0}, 3));
  Scene scene = b.build();
  auto r = resample_clip(scene, scene.animations[0], at_fps(10));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.samplers[0].times.front(), 0.0);
  EXPECT_EQ(r->animation.end_time(), scene.animations[0].end_time());
  expect_exact(scene.animations[0], r->animation, 1e-7);
}

TEST(ResampleClip, NeighbouringRotationKeysShareAHemisphere) {
  SceneBuilder b;
  NodeId n = b.node("n");
  Animation& a = b.animation("flips");
  std::vector<double> v;
  for (int k = 0; k < 5; ++k) {
    Quat q = quat_about_z(0.4 * k);
    const double s = k % 2 ? -1.0 : 1.0;  // the file stores every other key as -q
    v.insert(v.end(), {s * q.x, s * q.y, s * q.z, s * q.w});
  }
  SceneBuilder::channel(a, n, Path::rotation, linear({0, 1, 2, 3, 4}, v, 4));
  Scene scene = b.build();
  auto r = resample_clip(scene, scene.animations[0], at_fps(3));
  ASSERT_TRUE(r);
  const Sampler& s = r->animation.samplers[0];
  for (std::size_t k = 1; k < s.key_count(); ++k) {
    const double* p = s.values.data() + 4 * (k - 1);
    const double* q = s.values.data() + 4 * k;
    EXPECT_GE(p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3], 0.0) << "key " << k;
  }
  expect_exact(scene.animations[0], r->animation, 1e-7);
}

TEST(ResampleClip, ResamplesMorphWeights) {
  SceneBuilder b;
  NodeId n = b.node("face");
  b.scene().node(n).morph_target_count = 2;
  Animation& a = b.animation("blink");
  SceneBuilder::channel(a, n, Path::weights, linear({0, 0.5, 1}, {0, 1, 1, 0, 0, 0}, 2));
  Scene scene = b.build();
  auto r = resample_clip(scene, scene.animations[0], at_fps(8));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.samplers[0].key_count(), 9u);
  EXPECT_EQ(r->keys_after[Path::weights], 9u);
  expect_exact(scene.animations[0], r->animation, 1e-7);
}

TEST(ResampleClip, SkinsOnlyLeavesOtherNodesChannelsAsTheyAre) {
  ThreeJoints t = three_joints();  // prop is no joint
  Animation& a = t.scene.animations[0];
  SceneBuilder::channel(a, t.prop, Path::translation, linear({0, 2}, {3, 0, 0, 4, 0, 0}, 3));
  ResampleOptions o = at_fps(10);
  o.skins_only = true;
  auto r = resample_clip(t.scene, a, o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.samplers[3], a.samplers[3]);
  EXPECT_EQ(r->animation.samplers[0].key_count(), 21u);
  EXPECT_EQ(r->samplers_kept, 1u);
  o.skins_only = false;
  auto all = resample_clip(t.scene, a, o);
  ASSERT_TRUE(all);
  EXPECT_EQ(all->animation.samplers[3].key_count(), 21u);
}

TEST(ResampleClip, AOneKeySamplerStaysOneKey) {
  ThreeJoints t = three_joints();
  Animation& a = t.scene.animations[0];
  SceneBuilder::channel(a, t.prop, Path::scale, linear({0.5}, {2, 2, 2}, 3));
  auto r = resample_clip(t.scene, a, at_fps(10));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->animation.samplers[3], a.samplers[3]);
}

TEST(ResampleClip, ValuesAreFloat32) {
  ThreeJoints t = three_joints();
  auto r = resample_clip(t.scene, t.scene.animations[0], at_fps(7));
  ASSERT_TRUE(r);
  for (const Sampler& s : r->animation.samplers)
    for (double v : s.values) EXPECT_EQ(v, f32(v));
}

TEST(ResampleClip, CountsKeysPerPath) {
  ThreeJoints t = three_joints();
  auto r = resample_clip(t.scene, t.scene.animations[0], at_fps(2));  // 5 times
  ASSERT_TRUE(r);
  EXPECT_EQ(r->keys_before[Path::rotation], 4u);
  EXPECT_EQ(r->keys_before.total(), 12u);
  EXPECT_EQ(r->keys_after[Path::translation], 5u);
  EXPECT_EQ(r->keys_after.total(), 15u);
  EXPECT_EQ(r->times, 5u);
}

// ---------------------------------------------------------------------------------------------
// selection

TEST(SelectAnimations, AllByDefaultThenByNameOrIndex) {
  ThreeJoints t = three_joints();
  t.scene.animations.push_back(t.scene.animations[0]);
  t.scene.animations[1].name = "second";
  EXPECT_EQ(*select_animations(t.scene, {}), (std::vector<std::size_t>{0, 1}));
  const std::vector<std::string> by = {"second", "0", "second"};
  EXPECT_EQ(*select_animations(t.scene, by), (std::vector<std::size_t>{0, 1}));
}

TEST(SelectAnimations, AnUnknownSelectorListsTheAnimations) {
  ThreeJoints t = three_joints();
  const std::vector<std::string> by = {"walk"};
  auto r = select_animations(t.scene, by);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("no animation \"walk\""), std::string::npos);
  EXPECT_NE(r.error().message().find("0 \"four_keys\""), std::string::npos);
  const std::vector<std::string> out_of_range = {"1"};
  EXPECT_FALSE(select_animations(t.scene, out_of_range));
}

// ---------------------------------------------------------------------------------------------
// the stage and its options

Result<std::unique_ptr<Stage>> make(Pairs options) {
  MapOptionSource source(std::move(options), "test.yaml:3:5");
  OptionReader in(&source, "resample");
  return resample_stage_info().make(in);
}

void expect_rejected(Pairs options, const std::string& mention) {
  auto stage = make(options);
  ASSERT_FALSE(stage) << options.front().first << "=" << options.front().second;
  EXPECT_NE(stage.error().message().find(mention), std::string::npos) << stage.error().message();
}

TEST(ResampleOptions, DefaultsMakeAStage) { EXPECT_TRUE(make({})); }
TEST(ResampleOptions, RejectsZeroFps) { expect_rejected({{"fps", "0"}}, "'fps'"); }
TEST(ResampleOptions, RejectsNegativeFps) { expect_rejected({{"fps", "-30"}}, "'fps'"); }
TEST(ResampleOptions, RejectsAbsurdFps) { expect_rejected({{"fps", "20000"}}, "'fps'"); }
TEST(ResampleOptions, RejectsTextFps) { expect_rejected({{"fps", "fast"}}, "'fps'"); }
TEST(ResampleOptions, RejectsUnsortedTimes) { expect_rejected({{"times", "0,1,0.5"}}, "'times'"); }
TEST(ResampleOptions, RejectsNegativeTimes) { expect_rejected({{"times", "-1,0"}}, "'times'"); }
TEST(ResampleOptions, RejectsFpsAndTimesTogether) {
  expect_rejected({{"fps", "30"}, {"times", "0,1"}}, "not both");
}
TEST(ResampleOptions, RejectsNegativeStart) { expect_rejected({{"start", "-1"}}, "'start'"); }
TEST(ResampleOptions, RejectsEndBeforeStart) {
  expect_rejected({{"start", "1"}, {"end", "0.5"}}, "'end'");
}
TEST(ResampleOptions, RejectsUnknownInterpolation) {
  expect_rejected({{"interpolation", "cubic"}}, "'interpolation'");
}
TEST(ResampleOptions, RejectsNonBooleanSkinsOnly) {
  expect_rejected({{"skins_only", "maybe"}}, "'skins_only'");
}
TEST(ResampleOptions, RejectsUnknownOptions) { expect_rejected({{"fsp", "30"}}, "did you mean 'fps'"); }

TEST(ResampleStage, ResamplesTheJobAndReportsKeys) {
  ThreeJoints t = three_joints();
  auto stage = make({{"fps", "4"}});
  ASSERT_TRUE(stage);
  Job job;
  job.input = "arm.glb";
  job.asset.emplace();
  job.asset->scene = t.scene;
  StageReport report;
  RunContext ctx{report, "."};
  ASSERT_TRUE((*stage)->run(job, ctx));
  EXPECT_EQ(job.asset->scene.animations[0].samplers[0].key_count(), 9u);
  bool found = false;
  for (const Figure& f : report.figures)
    if (f.name == "keys_after") {
      found = true;
      EXPECT_EQ(f.value, 27.0);
    }
  EXPECT_TRUE(found);
}

TEST(ResampleStage, FailsWithoutAScene) {
  auto stage = make({});
  ASSERT_TRUE(stage);
  Job job;
  StageReport report;
  RunContext ctx{report, "."};
  EXPECT_FALSE((*stage)->run(job, ctx));
}

TEST(ResampleStage, AnUnknownAnimationIsAnErrorNamingTheFile) {
  ThreeJoints t = three_joints();
  auto stage = make({{"animations", "walk"}});
  ASSERT_TRUE(stage);
  Job job;
  job.input = "arm.glb";
  job.asset.emplace();
  job.asset->scene = t.scene;
  StageReport report;
  RunContext ctx{report, "."};
  Status s = (*stage)->run(job, ctx);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message().rfind("arm.glb: ", 0), 0u) << s.error().message();
}

}  // namespace
}  // namespace skelpipe
