#include "skelpipe/kin/exp_coords.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

using samples::kPi;

// Issue 12, acceptance 5: a track that turns about one axis through pi (and on, to 3.5 turns),
// stored with quaternions whose sign changes every key, gives a continuous rotation vector: each
// step is the rotation's own step, the last vector is the whole turn.
TEST(NearestRotationVector, TrackThroughPiWithFlippingSignsIsContinuous) {
  const Vec3 axis = samples::unit(Vec3(0.3, -0.5, 0.8));
  const double step = 0.05;  // rad per key
  const int keys = static_cast<int>(7 * kPi / step);
  Vec3 r(0.0);
  for (int i = 1; i <= keys; ++i) {
    const double angle = i * step;
    Quat q = So3::from_angle_axis(angle, axis).quat();
    if (i % 2) q = -q;  // the source's sign flips every key
    const Vec3 next = nearest_rotation_vector(So3::from_quat(q), r);
    SCOPED_TRACE("key " + std::to_string(i) + ", angle " + std::to_string(angle));
    EXPECT_NEAR(glm::length(next - r), step, 1e-12);
    EXPECT_VEC3_NEAR(next, angle * axis, 1e-12 * (1 + angle));
    r = next;
  }
  EXPECT_GT(glm::length(r), 6.9 * kPi);
}

// Any rotation, any previous vector: the result is a representative of the rotation (exp gives
// it back), and no other representative is nearer (checked against k - 1 and k + 1 along its axis
// and against the opposite axis).
TEST(NearestRotationVector, IsTheNearestRepresentative) {
  const auto rotations = samples::rotations();
  const auto previous = samples::rotvecs_below_pi();
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    for (double scale : {1.0, 2.5, -3.7}) {  // previous vectors beyond pi, too
      const Vec3 prev = scale * previous[i % previous.size()].value;
      SCOPED_TRACE(rotations[i].label + ", previous " + test::describe(prev));
      const Vec3 got = nearest_rotation_vector(rotations[i].value, prev);
      EXPECT_ROT_NEAR(So3::exp(got), rotations[i].value, 1e-13 * (1 + glm::length(got)));
      const double d = glm::length(got - prev);
      const double theta = glm::length(got);
      if (theta == 0) continue;
      const Vec3 n = got / theta;
      for (double other : {theta - 2 * kPi, theta + 2 * kPi})
        EXPECT_LE(d, glm::length(other * n - prev) + 1e-12);
    }
  }
}

TEST(NearestRotationVector, IdentityAfterWholeTurns) {
  const Vec3 axis(0, 0, 1);
  // Previous at 1.9 turns about z: the identity is nearest as two whole turns along z.
  EXPECT_VEC3_NEAR(nearest_rotation_vector(So3(), 1.9 * 2 * kPi * axis), 2 * 2 * kPi * axis, 1e-12);
  EXPECT_VEC3_NEAR(nearest_rotation_vector(So3(), Vec3(0.1, 0, 0)), Vec3(0.0), 0.0);
  EXPECT_VEC3_NEAR(nearest_rotation_vector(So3::exp(Vec3(0.2, 0, 0)), Vec3(0.0)), Vec3(0.2, 0, 0), 1e-15);
}

}  // namespace
}  // namespace skelpipe
