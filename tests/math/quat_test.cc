#include "skelpipe/math/quat.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <gtest/gtest.h>

#include "skelpipe/math/so3.h"
#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

TEST(Quat, XyzwStoresTheGltfOrder) {
  const Quat q = Quat::xyzw(1, 2, 3, 4);
  EXPECT_EQ(q.x, 1);
  EXPECT_EQ(q.y, 2);
  EXPECT_EQ(q.z, 3);
  EXPECT_EQ(q.w, 4);
}

TEST(Quat, DefaultIsIdentity) {
  EXPECT_EQ(Quat(), Quat::xyzw(0, 0, 0, 1));
  EXPECT_EQ(Quat::identity(), Quat::xyzw(0, 0, 0, 1));
}

TEST(Quat, HamiltonProductHasIJEqualsK) {
  const Quat i = Quat::xyzw(1, 0, 0, 0), j = Quat::xyzw(0, 1, 0, 0), k = Quat::xyzw(0, 0, 1, 0);
  const Quat minus_one = Quat::xyzw(0, 0, 0, -1);
  EXPECT_EQ(i * j, k);
  EXPECT_EQ(j * k, i);
  EXPECT_EQ(k * i, j);
  EXPECT_EQ(j * i, -k);
  EXPECT_EQ(i * i, minus_one);
  EXPECT_EQ(j * j, minus_one);
  EXPECT_EQ(k * k, minus_one);
  EXPECT_EQ(i * j * k, minus_one);  // Hamilton's i j k = -1
}

TEST(Quat, NinetyDegreesAboutZMovesXToY) {
  // Active rotation: the point moves, counter-clockwise seen from +z.
  const double h = std::sqrt(0.5);
  EXPECT_VEC3_NEAR(rotate(Quat::xyzw(0, 0, h, h), Vec3(1, 0, 0)), Vec3(0, 1, 0), 1e-15);
  EXPECT_VEC3_NEAR(rotate(Quat::xyzw(h, 0, 0, h), Vec3(0, 1, 0)), Vec3(0, 0, 1), 1e-15);
  EXPECT_VEC3_NEAR(rotate(Quat::xyzw(0, h, 0, h), Vec3(0, 0, 1)), Vec3(1, 0, 0), 1e-15);
}

TEST(Quat, ProductAppliesTheRightOperandFirst) {
  const auto qs = samples::quats();
  for (std::size_t n = 0; n + 1 < qs.size(); n += 3) {
    SCOPED_TRACE(qs[n].label + " * " + qs[n + 1].label);
    const Quat& a = qs[n].value;
    const Quat& b = qs[n + 1].value;
    for (const auto& p : samples::points())
      EXPECT_VEC3_NEAR(rotate(a * b, p.value), rotate(a, rotate(b, p.value)),
                       1e-12 * (1 + glm::length(p.value)));
  }
}

TEST(Quat, ProductIsAssociative) {
  const auto qs = samples::quats();
  for (std::size_t n = 0; n + 2 < qs.size(); ++n) {
    SCOPED_TRACE(qs[n].label);
    const Quat &a = qs[n].value, &b = qs[n + 1].value, &c = qs[n + 2].value;
    EXPECT_QUAT_NEAR((a * b) * c, a * (b * c), 1e-15);
  }
}

TEST(Quat, ConjugateIsTheInverse) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    EXPECT_QUAT_NEAR(q * q.conjugate(), Quat::identity(), 1e-15);
    EXPECT_QUAT_NEAR(q.conjugate() * q, Quat::identity(), 1e-15);
  }
}

TEST(Quat, RotateMatchesTheMatrix) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    for (const auto& p : samples::points())
      EXPECT_VEC3_NEAR(rotate(q, p.value), to_matrix(q) * p.value,
                       1e-13 * (1 + glm::length(p.value)));
  }
}

TEST(Quat, MatrixIsOrthonormalWithDeterminantOne) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    const Mat3 r = to_matrix(q);
    EXPECT_LE(orthonormality_error(r), 4e-15);
    EXPECT_NEAR(glm::determinant(r), 1.0, 4e-15);
  }
}

TEST(Quat, NegatedQuaternionGivesTheSameMatrix) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    EXPECT_MAT3_NEAR(to_matrix(q), to_matrix(-q), 0.0);
  }
}

TEST(Quat, MatrixOfANonUnitQuaternionActsAsNormalised) {
  const Quat q = Quat::xyzw(0.1, -0.4, 0.3, 0.8);
  EXPECT_MAT3_NEAR(to_matrix(Quat::xyzw(0.2, -0.8, 0.6, 1.6)), to_matrix(q.normalized()), 1e-15);
}

TEST(Quat, FromMatrixRoundTripsAsTheSameRotation) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    const Quat back = quat_from_matrix(to_matrix(q));
    EXPECT_ROT_NEAR(back, q, 2e-15);
    EXPECT_GE(back.w, 0.0);
    EXPECT_NEAR(back.norm(), 1.0, 1e-15);
  }
}

TEST(Quat, FromMatrixReadsHandWrittenMatrices) {
  // Rz(90 deg), written row by row: [0 -1 0; 1 0 0; 0 0 1]; columns are the images of x, y, z.
  Mat3 rz(Vec3(0, 1, 0), Vec3(-1, 0, 0), Vec3(0, 0, 1));  // glm takes columns
  const double h = std::sqrt(0.5);
  EXPECT_QUAT_NEAR(quat_from_matrix(rz), Quat::xyzw(0, 0, h, h), 2e-16);
  // 180 degrees about x: diag(1, -1, -1). Sign convention: first non-zero of x, y, z positive.
  EXPECT_QUAT_NEAR(quat_from_matrix(Mat3(Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, -1))),
                   Quat::xyzw(1, 0, 0, 0), 0.0);
  EXPECT_QUAT_NEAR(quat_from_matrix(Mat3(1.0)), Quat::identity(), 0.0);
}

TEST(Quat, SameRotationTreatsNegationAsEqual) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    EXPECT_TRUE(same_rotation(q, -q, 0.0));
    EXPECT_TRUE(same_rotation(q, q, 0.0));
    // A different rotation (1e-6 rad away) is told apart at tol 1e-7.
    const Quat other = (So3::from_quat(q) * So3::exp(Vec3(0, 1e-6, 0))).quat();
    EXPECT_FALSE(same_rotation(q, other, 1e-7));
    EXPECT_TRUE(same_rotation(q, other, 1e-6));
  }
}

TEST(Quat, CanonicalHasNonNegativeW) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    const Quat c = canonical(q);
    EXPECT_GE(c.w, 0.0);
    EXPECT_ROT_NEAR(c, q, 0.0);
    EXPECT_EQ(canonical(c), c);
  }
}

TEST(Quat, CanonicalBreaksTheTieAtWZeroOnTheFirstNonZeroComponent) {
  EXPECT_EQ(canonical(Quat::xyzw(-1, 0, 0, 0)), Quat::xyzw(1, 0, 0, 0));
  EXPECT_EQ(canonical(Quat::xyzw(0, -0.6, 0.8, 0)), Quat::xyzw(0, 0.6, -0.8, 0));
  EXPECT_EQ(canonical(Quat::xyzw(0, 0, -1, 0)), Quat::xyzw(0, 0, 1, 0));
  EXPECT_EQ(canonical(Quat::xyzw(0.6, -0.8, 0, 0)), Quat::xyzw(0.6, -0.8, 0, 0));
}

TEST(Quat, NormDoesNotUnderflowOrOverflow) {
  EXPECT_DOUBLE_EQ(Quat::xyzw(3e-200, 4e-200, 0, 0).norm(), 5e-200);
  EXPECT_DOUBLE_EQ(Quat::xyzw(0, 0, 3e200, 4e200).norm(), 5e200);
  EXPECT_QUAT_NEAR(Quat::xyzw(3e-200, 4e-200, 0, 0).normalized(), Quat::xyzw(0.6, 0.8, 0, 0),
                   1e-16);
}

}  // namespace
}  // namespace skelpipe
