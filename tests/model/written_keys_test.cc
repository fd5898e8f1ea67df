#include "skelpipe/model/written_keys.h"

#include <cmath>

#include <gtest/gtest.h>

#include "support/scene_builder.h"

namespace skelpipe {
namespace {

TEST(FinishKeys, RotationKeysFollowThePreviousHemisphereAndRoundToFloat) {
  // Three quarter turns about z, the middle one stored with the opposite sign, and a key that is
  // not a float.
  const double h = std::sqrt(0.5);
  std::vector<double> v = {0, 0, h, h,  0, 0, -1, -1e-9,  0, 0, h, -h,  0, 0, 0.1, 0.99498743710662};
  finish_keys(v, 4, true);
  // Key 1 faces away from key 0 (dot -h): negated, to (0, 0, 1, 1e-9). Key 2 then has dot
  // h (1 - 1e-9) > 0 with it: kept. Key 3 has dot 0.1 h - 0.995 h < 0 with key 2: negated.
  const std::vector<double> expected = {as_float(0), as_float(0), as_float(h), as_float(h),
                                        0, 0, 1, as_float(1e-9),
                                        0, 0, as_float(h), as_float(-h),
                                        -0.0, -0.0, as_float(-0.1), as_float(-0.99498743710662)};
  ASSERT_EQ(v.size(), expected.size());
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(v[i], expected[i]) << "value " << i;
  EXPECT_NE(v[15], -0.99498743710662);  // rounded: not the double it was
}

TEST(FinishKeys, OtherPathsAreOnlyRounded) {
  std::vector<double> v = {0.1, -0.2, 0.3, -0.1, 0.2, -0.3};  // opposite vectors: no flip
  finish_keys(v, 3, false);
  EXPECT_EQ(v, (std::vector<double>{as_float(0.1), as_float(-0.2), as_float(0.3), as_float(-0.1),
                                    as_float(0.2), as_float(-0.3)}));
}

Sampler constant(double x) { return testing::linear({0, 1}, {x, 0, 0, x, 0, 0}, 3); }

TEST(SetChannel, CreatesReplacesAndUnsharesChannels) {
  Animation a;
  const NodeId n0(0), n1(1);
  // New: a channel and a sampler appended.
  EXPECT_EQ(set_channel(a, n0, Path::translation, constant(1)), 0);
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_EQ(a.channels[0], (Channel{n0, Path::translation, 0}));
  // Same (node, path): the sampler replaced in place, no new channel.
  EXPECT_EQ(set_channel(a, n0, Path::translation, constant(2)), 0);
  ASSERT_EQ(a.samplers.size(), 1u);
  EXPECT_EQ(a.samplers[0].values[0], 2);
  // Another node shares sampler 0 (exporters share samplers): replacing n0's gives n0 a new
  // sampler and leaves n1 playing the old one.
  a.channels.push_back(Channel{n1, Path::translation, 0});
  EXPECT_EQ(set_channel(a, n0, Path::translation, constant(3)), 1);
  EXPECT_EQ(a.channels[0].sampler, 1);
  EXPECT_EQ(a.channels[1].sampler, 0);
  EXPECT_EQ(a.samplers[0].values[0], 2);
  EXPECT_EQ(a.samplers[1].values[0], 3);
  // Another path of the same node is another channel.
  EXPECT_EQ(set_channel(a, n0, Path::scale, constant(1)), 2);
  EXPECT_EQ(a.channels.size(), 3u);
}

}  // namespace
}  // namespace skelpipe
