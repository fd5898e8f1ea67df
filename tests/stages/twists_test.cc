// Stage `twists`: its figures, frame times, export plan and options (stages/twists.h).
#include "skelpipe/stages/twists.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "skelpipe/sample/clip_frames.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::quat_about_z_deg;

// An arm whose forearm turns about z by 0, 30, 100, 110 degrees at t = 0, 1, 1.5, 2.5 s, its
// quaternions stored with alternating signs (every key flips hemisphere; the rotation does not).
Scene arm_scene() {
  testing::SceneBuilder b;
  const NodeId upper = b.node("upper arm", NodeId(), testing::trs(Vec3(0, 1, 0)));
  const NodeId fore = b.node("fore/arm", upper, testing::trs(Vec3(0.3, 0, 0)));
  const NodeId prop = b.node("prop", NodeId(), testing::trs(Vec3(2, 0, 0)));
  b.skin_at_rest("arm", {upper, fore});
  Animation& a = b.animation("wave/1");
  const Quat k1 = quat_about_z_deg(30), k3 = quat_about_z_deg(110);
  b.channel(a, fore, Path::rotation,
            testing::linear({0, 1, 1.5, 2.5},
                            testing::quat_values({quat_about_z_deg(0), -k1, quat_about_z_deg(100), -k3}), 4));
  b.channel(a, prop, Path::translation,  // moves no joint: its key time 3 is not a frame
            testing::linear({0, 3}, testing::vec3_values({Vec3(2, 0, 0), Vec3(3, 0, 0)}), 3));
  b.animation("");
  return b.build();
}

TEST(TwistsStage, FiguresAreAngleRangeSpeedFlipsAndLargeSteps) {
  const Scene scene = arm_scene();
  auto k = make_skeleton(scene, 0);
  ASSERT_TRUE(k);
  auto times = twists_times(scene, scene.animations[0], *k, 0);
  ASSERT_TRUE(times);
  EXPECT_EQ(*times, (std::vector<double>{0, 1, 1.5, 2.5}));
  ClipFrames frames;
  sample_clip(scene, &scene.animations[0], *times, k->nodes, frames);
  PoseCoordinates coords;
  pose_coordinates(*k, frames, PoseReference::rest, 1.0, coords);
  const std::vector<JointMotion> m = joint_motion(scene.animations[0], *k, coords, *times, 45);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].hemisphere_flips, 0u);  // no channel
  EXPECT_EQ(m[0].max_speed_deg_s, 0.0);
  EXPECT_NEAR(m[1].angle_min_deg, 0, 1e-12);
  EXPECT_NEAR(m[1].angle_max_deg, 110, 1e-9);
  EXPECT_NEAR(m[1].angle_range_deg(), 110, 1e-9);
  EXPECT_NEAR(m[1].max_speed_deg_s, 140, 1e-9);  // 70 deg in 0.5 s
  EXPECT_EQ(m[1].hemisphere_flips, 3u);
  EXPECT_EQ(m[1].steps_over_max_step, 1u);       // only the 70-degree step is above 45
  EXPECT_EQ(joint_motion(scene.animations[0], *k, coords, *times, 5)[1].steps_over_max_step, 3u);

  auto grid = twists_times(scene, scene.animations[0], *k, 2);
  ASSERT_TRUE(grid);
  EXPECT_EQ(*grid, (std::vector<double>{0, 0.5, 1, 1.5, 2, 2.5, 3}));  // the clip's end, 3 s, is on it
  auto still = twists_times(scene, scene.animations[1], *k, 0);  // no channel at all
  ASSERT_TRUE(still);
  EXPECT_EQ(*still, (std::vector<double>{0}));
  auto off = twists_times(scene, scene.animations[0], *k, 0.8);
  ASSERT_TRUE(off);
  EXPECT_EQ(*off, (std::vector<double>{0, 1.25, 2.5}));  // 3 s is off the grid: left out, uniform
}

TEST(TwistsStage, ExportTemplateNamesOneFilePerAnimationAndSkin) {
  const Scene scene = arm_scene();
  const std::vector<std::size_t> both = {0, 1};
  const std::vector<int> skin0 = {0};
  auto plan = plan_twists_exports("out/{stem}_{animation}_{skin}.npz", scene, both, skin0, "clips/a/walk.glb",
                                  "clips", "/base", {}, {});
  ASSERT_TRUE(plan) << plan.error().message();
  ASSERT_EQ(plan->size(), 2u);
  EXPECT_EQ((*plan)[0].path, std::filesystem::path("/base/out/walk_wave_1_arm.npz"));  // '/' made '_'
  EXPECT_EQ((*plan)[1].path, std::filesystem::path("/base/out/walk_1_arm.npz"));       // unnamed: index
  auto dir = plan_twists_exports("{dir}/{stem}.json", scene, std::vector<std::size_t>{0}, skin0,
                                 "clips/a/walk.glb", "clips", "/base", {}, {});
  ASSERT_TRUE(dir) << dir.error().message();
  EXPECT_EQ((*dir)[0].path, std::filesystem::path("/base/a/walk.json"));

  auto one = plan_twists_exports("x.npz", scene, both, skin0, "walk.glb", {}, "/base", {}, {});
  ASSERT_FALSE(one);
  EXPECT_NE(one.error().message().find("2 animations are selected (0 \"wave/1\", 1 \"\")"), std::string::npos)
      << one.error().message();
  const std::vector<NamedFile> reads = {{"/base/x.npz", "input x.npz"}};
  auto clash = plan_twists_exports("x.npz", scene, std::vector<std::size_t>{0}, skin0, "walk.glb", {}, "/base",
                                   reads, {});
  ASSERT_FALSE(clash);
  EXPECT_NE(clash.error().message().find("would replace /base/x.npz (input x.npz)"), std::string::npos)
      << clash.error().message();
  EXPECT_FALSE(check_twists_template("x.glb"));
  EXPECT_FALSE(check_twists_template("{take}.npz"));
  EXPECT_TRUE(check_twists_template("{dir}/{stem}_{animation}_{skin}.json"));
}

Result<TwistsOptions> options(std::vector<std::pair<std::string, std::string>> values) {
  MapOptionSource source(std::move(values), "test.yaml:4:5");
  OptionReader in(&source, "twists");
  return read_twists_options(in);
}

TEST(TwistsOptions, DefaultsAndRefusals) {
  auto d = options({});
  ASSERT_TRUE(d);
  EXPECT_EQ(d->reference, PoseReference::world_aligned);
  EXPECT_EQ(d->up, UpAxis::y);
  EXPECT_EQ(d->fps, 0.0);
  EXPECT_EQ(d->max_step_deg, 45.0);
  auto z = options({{"up", "z"}, {"reference", "identity"}, {"animations", "a,b"}});
  ASSERT_TRUE(z);
  EXPECT_EQ(z->up, UpAxis::z);
  EXPECT_EQ(z->reference, PoseReference::identity);
  EXPECT_EQ(z->animations, (std::vector<std::string>{"a", "b"}));
  for (auto [name, value] : std::vector<std::pair<std::string, std::string>>{
           {"reference", "bind"}, {"up", "x"}, {"fps", "-1"}, {"max_step_deg", "0"}, {"export", "a.txt"}}) {
    auto bad = options({{name, value}});
    ASSERT_FALSE(bad) << name;
    EXPECT_NE(bad.error().message().find("'" + name + "'"), std::string::npos) << bad.error().message();
  }
}

}  // namespace
}  // namespace skelpipe
