#include "skelpipe/math/so3.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <gtest/gtest.h>

#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

using samples::kPi;

TEST(So3Hat, VeeOfHatIsIdentity) {
  for (const auto& [label, w] : samples::points()) {
    SCOPED_TRACE(label);
    EXPECT_VEC3_NEAR(vee(hat(w)), w, 0.0);
  }
}

TEST(So3Hat, HatTimesPointIsTheCrossProduct) {
  for (const auto& w : samples::points())
    for (const auto& p : samples::points()) {
      SCOPED_TRACE(w.label + " x " + p.label);
      EXPECT_VEC3_NEAR(hat(w.value) * p.value, glm::cross(w.value, p.value),
                       1e-15 * (1 + glm::length(w.value) * glm::length(p.value)));
    }
}

TEST(So3Hat, HatIsSkewSymmetric) {
  const Mat3 h = hat(Vec3(1, 2, 3));
  EXPECT_MAT3_NEAR(glm::transpose(h), -h, 0.0);
  // Row by row: [0 -3 2; 3 0 -1; -2 1 0].
  EXPECT_MAT3_NEAR(h, Mat3(Vec3(0, 3, -2), Vec3(-3, 0, 1), Vec3(2, -1, 0)), 0.0);
}

TEST(So3Hat, VeeReadsTheSkewPartOfANoisyMatrix) {
  Mat3 m = hat(Vec3(1, 2, 3));
  m += Mat3(Vec3(0.1, 0.2, 0.3), Vec3(0.2, 0.5, 0.4), Vec3(0.3, 0.4, 0.9));  // symmetric
  EXPECT_VEC3_NEAR(vee(m), Vec3(1, 2, 3), 1e-15);
}

TEST(So3, ExpOfLogIsIdentity) {
  for (const auto& [label, r] : samples::rotations()) {
    SCOPED_TRACE(label);
    EXPECT_ROT_NEAR(So3::exp(r.log()), r, 1e-15);
  }
}

TEST(So3, LogOfExpIsIdentityBelowPi) {
  for (const auto& [label, w] : samples::rotvecs_below_pi()) {
    SCOPED_TRACE(label);
    // Relative: 1e-9 rad must come back to ~1e-24, not just to 1e-16.
    EXPECT_VEC3_NEAR(So3::exp(w).log(), w, 1e-15 * glm::length(w));
  }
}

TEST(So3, LogHasNormAtMostPi) {
  for (const auto& [label, r] : samples::rotations()) {
    SCOPED_TRACE(label);
    EXPECT_LE(glm::length(r.log()), kPi + 1e-15);
    EXPECT_NEAR(glm::length(r.log()), r.angle(), 1e-15);
  }
}

TEST(So3, ExpMatchesRodriguesFormula) {
  // exp(theta hat(n)) = I + sin(theta) hat(n) + (1 - cos(theta)) hat(n)^2 (KINEMATICS.md).
  for (const auto& [label, w] : samples::rotvecs_below_pi()) {
    const double theta = glm::length(w);
    if (theta < 1e-3) continue;  // the explicit formula itself loses digits there
    SCOPED_TRACE(label);
    const Mat3 k = hat(w / theta);
    const Mat3 rodrigues = Mat3(1.0) + std::sin(theta) * k + (1 - std::cos(theta)) * k * k;
    EXPECT_MAT3_NEAR(So3::exp(w).matrix(), rodrigues, 4e-15);
  }
}

TEST(So3, ExpOfATinyVectorMatchesTheSecondOrderSeries) {
  for (const Vec3 w : {Vec3(1e-9, 0, 0), Vec3(3e-7, -2e-7, 5e-8), Vec3(0.9e-4, 0, 0)}) {
    SCOPED_TRACE(test::describe(w));
    const Mat3 k = hat(w);
    // Third-order remainder is |w|^3/6 < 2e-13 for the largest one.
    EXPECT_MAT3_NEAR(So3::exp(w).matrix(), Mat3(1.0) + k + 0.5 * k * k,
                     std::pow(glm::length(w), 3) + 1e-16);
  }
}

TEST(So3, ExpIsAccurateOnBothSidesOfTheSeriesThreshold) {
  // Reference: the closed form in long double (64-bit mantissa), far from its own cancellation.
  const Vec3 n = samples::unit(Vec3(0.3, -0.5, 0.8));
  for (const double theta : {So3::kExpSeriesBelow * (1 - 1e-9), So3::kExpSeriesBelow * (1 + 1e-9),
                             1e-9, 1e-6}) {
    SCOPED_TRACE(theta);
    const Vec3 w = theta * n;
    const long double lt = static_cast<long double>(theta);
    const long double k = std::sin(lt / 2) / lt;
    const Quat expected =
        Quat::xyzw(static_cast<double>(k * w.x), static_cast<double>(k * w.y),
                   static_cast<double>(k * w.z), static_cast<double>(std::cos(lt / 2)));
    EXPECT_QUAT_NEAR(So3::exp(w).quat(), expected, 2e-16);
    EXPECT_VEC3_NEAR(So3::exp(w).log(), w, 1e-15 * theta);
  }
}

TEST(So3, LogNearPiFromAMatrixKeepsFullAccuracy) {
  // The hard case for matrix log maps: trace ~ -1. Shepperd + atan2 must keep the angle and axis.
  const Vec3 n = samples::unit(Vec3(0.3, -0.5, 0.8));
  for (const double theta : {kPi - 1e-6, kPi - 1e-9, kPi - 1e-12, kPi}) {
    SCOPED_TRACE(theta);
    const Mat3 rm = So3::exp(theta * n).matrix();
    const Vec3 w = So3::from_matrix(rm).log();
    EXPECT_NEAR(glm::length(w), theta, 4e-15);
    EXPECT_VEC3_NEAR(w / glm::length(w), n, 1e-14);
  }
}

TEST(So3, CompositionIsAssociative) {
  const auto rs = samples::rotations();
  for (std::size_t n = 0; n + 2 < rs.size(); ++n) {
    SCOPED_TRACE(rs[n].label);
    const So3 &a = rs[n].value, &b = rs[n + 1].value, &c = rs[n + 2].value;
    EXPECT_ROT_NEAR((a * b) * c, a * (b * c), 1e-15);
  }
}

TEST(So3, CompositionMatchesTheMatrixProduct) {
  const auto rs = samples::rotations();
  for (std::size_t n = 0; n + 1 < rs.size(); ++n) {
    SCOPED_TRACE(rs[n].label + " * " + rs[n + 1].label);
    EXPECT_MAT3_NEAR((rs[n].value * rs[n + 1].value).matrix(),
                     rs[n].value.matrix() * rs[n + 1].value.matrix(), 4e-15);
  }
}

TEST(So3, TimesInverseIsIdentity) {
  for (const auto& [label, r] : samples::rotations()) {
    SCOPED_TRACE(label);
    EXPECT_ROT_NEAR(r * r.inverse(), So3::identity(), 1e-15);
    EXPECT_ROT_NEAR(r.inverse() * r, So3::identity(), 1e-15);
    EXPECT_MAT3_NEAR(r.inverse().matrix(), glm::transpose(r.matrix()), 1e-15);
  }
}

TEST(So3, RotatesPointsAsTheMatrixDoes) {
  for (const auto& [label, r] : samples::rotations()) {
    SCOPED_TRACE(label);
    for (const auto& p : samples::points())
      EXPECT_VEC3_NEAR(r * p.value, r.matrix() * p.value, 1e-13 * (1 + glm::length(p.value)));
  }
}

TEST(So3, FromMatrixRoundTrips) {
  for (const auto& [label, r] : samples::rotations()) {
    SCOPED_TRACE(label);
    EXPECT_ROT_NEAR(So3::from_matrix(r.matrix()), r, 2e-15);
  }
}

TEST(So3, FromQuatNormalises) {
  const So3 r = So3::from_quat(Quat::xyzw(0, 0, 0.0005, 1.0));  // |q| - 1 ~ 1.25e-7
  EXPECT_NEAR(r.quat().norm(), 1.0, 1e-16);
}

TEST(So3, FromAngleAxisMatchesExp) {
  const Vec3 n = samples::unit(Vec3(1, 2, 2));
  EXPECT_ROT_NEAR(So3::from_angle_axis(0.7, n), So3::exp(0.7 * n), 1e-16);
}

TEST(So3, NearestRotationOfRTimesSymmetricPositiveIsR) {
  // Polar decomposition m = Q S with S symmetric positive definite: Q must come back exactly.
  const Mat3 s(Vec3(2.0, 0.3, -0.1), Vec3(0.3, 1.5, 0.2), Vec3(-0.1, 0.2, 0.8));
  for (const auto& [label, r] : samples::rotations()) {
    SCOPED_TRACE(label);
    const std::optional<Mat3> q = nearest_rotation(r.matrix() * s);
    ASSERT_TRUE(q.has_value());
    EXPECT_MAT3_NEAR(*q, r.matrix(), 1e-14);
    EXPECT_LE(orthonormality_error(*q), 4e-15);
  }
}

TEST(So3, FromMatrixReorthonormalisesANoisyMatrix) {
  const So3 r = So3::exp(Vec3(0.4, -1.1, 0.6));
  Mat3 noisy = r.matrix();
  noisy[0][1] += 2e-4;
  noisy[2][2] -= 1e-4;
  EXPECT_GT(orthonormality_error(noisy), 1e-5);
  const So3 fixed = So3::from_matrix(noisy);
  EXPECT_LE(orthonormality_error(fixed.matrix()), 4e-15);
  EXPECT_ROT_NEAR(fixed, r, 2e-4);
  // Nearest in the Frobenius norm: no rotation close by is nearer to the noisy matrix.
  auto frob = [](const Mat3& a) {
    double s = 0;
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) s += a[c][k] * a[c][k];
    return std::sqrt(s);
  };
  const double best = frob(fixed.matrix() - noisy);
  for (const Vec3 d : {Vec3(1e-5, 0, 0), Vec3(0, -1e-5, 0), Vec3(0, 0, 1e-5), Vec3(-1e-5, 1e-5, 0)})
    EXPECT_LT(best, frob((So3::exp(d) * fixed).matrix() - noisy));
}

TEST(So3, NearestRotationRejectsReflectionsAndSingularMatrices) {
  EXPECT_FALSE(nearest_rotation(Mat3(Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, -1))).has_value());
  EXPECT_FALSE(nearest_rotation(Mat3(0.0)).has_value());
  EXPECT_FALSE(nearest_rotation(Mat3(Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0))).has_value());
  Mat3 with_nan(1.0);
  with_nan[1][1] = std::nan("");
  EXPECT_FALSE(nearest_rotation(with_nan).has_value());
  EXPECT_TRUE(nearest_rotation(2.0 * Mat3(1.0)).has_value());
}

TEST(So3, AngleAxisOfTheIdentityIsXByConvention) {
  const AngleAxis aa = angle_axis(So3::identity());
  EXPECT_EQ(aa.angle, 0.0);
  EXPECT_VEC3_NEAR(aa.axis, Vec3(1, 0, 0), 0.0);
}

TEST(So3, AngleAxisRebuildsTheRotation) {
  for (const auto& [label, r] : samples::rotations()) {
    SCOPED_TRACE(label);
    const AngleAxis aa = angle_axis(r);
    EXPECT_GE(aa.angle, 0.0);
    EXPECT_LE(aa.angle, kPi);
    EXPECT_NEAR(glm::length(aa.axis), 1.0, 1e-15);
    EXPECT_ROT_NEAR(So3::from_angle_axis(aa.angle, aa.axis), r, 1e-15);
  }
}

TEST(So3, AngleAxisAtPiHasTheFirstNonZeroComponentPositive) {
  const AngleAxis aa = angle_axis(So3::from_quat(Quat::xyzw(0, -0.6, 0.8, 0)));
  EXPECT_DOUBLE_EQ(aa.angle, kPi);
  EXPECT_VEC3_NEAR(aa.axis, Vec3(0, 0.6, -0.8), 1e-16);
}

TEST(So3, RotationBetweenTurnsOneDirectionOntoTheOtherByTheAngleBetweenThem) {
  const Vec3 from(0.3, -1.2, 0.5), to(-2, 0.4, 0.9);
  const So3 r = rotation_between(from, to);
  EXPECT_VEC3_NEAR(r * glm::normalize(from), glm::normalize(to), 1e-15);
  EXPECT_NEAR(r.angle(), std::acos(glm::dot(glm::normalize(from), glm::normalize(to))), 1e-14);
  // The smallest turn: about the common normal, which it leaves where it is.
  const Vec3 n = glm::normalize(glm::cross(from, to));
  EXPECT_VEC3_NEAR(r * n, n, 1e-15);
}

TEST(So3, RotationBetweenEqualAndOppositeDirections) {
  EXPECT_NEAR(rotation_between(Vec3(0, 2, 0), Vec3(0, 5, 0)).angle(), 0, 1e-15);
  for (const Vec3 a : {Vec3(1, 0, 0), Vec3(0, 0, -3), Vec3(0.2, 0.9, -0.4)}) {
    const So3 r = rotation_between(a, -a);
    EXPECT_NEAR(r.angle(), kPi, 1e-12);
    EXPECT_VEC3_NEAR(r * glm::normalize(a), -glm::normalize(a), 1e-12);
  }
}

}  // namespace
}  // namespace skelpipe
