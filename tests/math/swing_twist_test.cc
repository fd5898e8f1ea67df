#include "skelpipe/math/swing_twist.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

using samples::kPi;

std::vector<samples::Labeled<Vec3>> axes() {
  std::vector<samples::Labeled<Vec3>> out = {{"x", Vec3(1, 0, 0)},
                                             {"y", Vec3(0, 1, 0)},
                                             {"-z", Vec3(0, 0, -1)},
                                             {"unnormalised skew", Vec3(0.3, -2.0, 0.7)}};
  auto g = samples::rng(11);
  for (int i = 0; i < 4; ++i) out.push_back({samples::random_label("axis", i), samples::random_unit_vector(g)});
  return out;
}

// The defining properties, on every sample rotation and axis: the product gives r back, the
// twist turns about the axis by twist_angle, the swing's axis is perpendicular to it and it takes
// the axis where r takes it.
TEST(SwingTwist, SplitsEveryRotation) {
  for (const auto& [alabel, axis] : axes()) {
    const Vec3 a = glm::normalize(axis);
    for (const auto& [label, r] : samples::rotations()) {
      SCOPED_TRACE(label + ", axis " + alabel);
      const SwingTwist st = swing_twist(r, axis);
      EXPECT_ROT_NEAR(st.swing * st.twist, r, 1e-15 * 4);
      if (st.degenerate) continue;
      EXPECT_GT(st.twist_angle, -kPi);
      EXPECT_LE(st.twist_angle, kPi);
      EXPECT_ROT_NEAR(st.twist, So3::from_angle_axis(st.twist_angle, a), 1e-15 * 4);
      EXPECT_LE(std::abs(glm::dot(st.swing.log(), a)), 1e-14);
      EXPECT_VEC3_NEAR(st.swing * a, r * a, 1e-14);
    }
  }
}

// The twist angle does not depend on the quaternion's sign.
TEST(SwingTwist, SignOfTheQuaternionDoesNotMatter) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    const SwingTwist a = swing_twist(So3::from_quat(q), Vec3(0, 1, 0));
    const SwingTwist b = swing_twist(So3::from_quat(-q), Vec3(0, 1, 0));
    EXPECT_EQ(a.degenerate, b.degenerate);
    if (a.degenerate) continue;
    EXPECT_NEAR(std::remainder(a.twist_angle - b.twist_angle, 2 * kPi), 0.0, 1e-15 * 8);
    EXPECT_ROT_NEAR(a.swing, b.swing, 1e-15 * 4);
  }
}

TEST(SwingTwist, PureTwistAndPureSwing) {
  const Vec3 a = glm::normalize(Vec3(0.3, -2.0, 0.7));
  for (double angle : {0.0, 1e-9, 0.7, -2.5, kPi - 1e-9}) {
    SCOPED_TRACE(angle);
    const SwingTwist twist_only = swing_twist(So3::from_angle_axis(angle, a), a);
    EXPECT_NEAR(twist_only.twist_angle, angle, 1e-15 * 4);
    EXPECT_ROT_NEAR(twist_only.swing, So3(), 1e-15 * 4);
    const Vec3 perpendicular = glm::normalize(glm::cross(a, Vec3(1, 0, 0)));
    const SwingTwist swing_only = swing_twist(So3::from_angle_axis(angle, perpendicular), a);
    EXPECT_NEAR(swing_only.twist_angle, 0.0, 1e-15 * 4);
    EXPECT_ROT_NEAR(swing_only.twist, So3(), 1e-15 * 4);
  }
}

// A half turn about an axis perpendicular to the twist axis has no twist direction: the whole
// rotation is swing, and the result says so.
TEST(SwingTwist, HalfTurnAboutAPerpendicularAxisIsAllSwing) {
  const So3 r = So3::from_angle_axis(kPi, Vec3(0, 0, 1));
  const SwingTwist st = swing_twist(r, Vec3(1, 0, 0));
  EXPECT_TRUE(st.degenerate);
  EXPECT_ROT_NEAR(st.swing, r, 0.0);
  EXPECT_ROT_NEAR(st.twist, So3(), 0.0);
  EXPECT_EQ(st.twist_angle, 0.0);
}

}  // namespace
}  // namespace skelpipe
