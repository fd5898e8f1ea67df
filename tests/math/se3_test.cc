#include "skelpipe/math/se3.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <gtest/gtest.h>

#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

using samples::kPi;

// Reference matrix exponential, independent of the closed forms: scaling and squaring of the
// Taylor series, exp(A) = (exp(A / 2^s))^(2^s) with |A / 2^s| < 1/2, 30 terms.
Mat4 expm(const Mat4& a) {
  double norm = 0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) norm = std::max(norm, std::abs(a[c][r]));
  int squarings = 0;
  while (norm * 4 > 0.5) {  // 4x4: the induced norm is at most 4 max|a_ij|
    norm /= 2;
    ++squarings;
  }
  const Mat4 scaled = a * std::ldexp(1.0, -squarings);
  Mat4 sum(1.0), term(1.0);
  for (int k = 1; k <= 30; ++k) {
    term = term * scaled / static_cast<double>(k);
    sum += term;
  }
  for (int s = 0; s < squarings; ++s) sum = sum * sum;
  return sum;
}

Vec4 homogeneous(const Vec3& p) { return Vec4(p, 1.0); }

TEST(Twist, VeeOfHatIsIdentity) {
  for (const auto& [label, xi] : samples::twists()) {
    SCOPED_TRACE(label);
    EXPECT_TWIST_NEAR(vee_twist(hat(xi)), xi, 0.0);
  }
}

TEST(Twist, HatIsTheVelocityOfAPoint) {
  // hat(xi) [p; 1] = [w x p + v; 0]: the velocity of the point p under the twist.
  for (const auto& [label, xi] : samples::twists()) {
    SCOPED_TRACE(label);
    for (const auto& p : samples::points()) {
      const Vec4 vel = hat(xi) * homogeneous(p.value);
      EXPECT_VEC3_NEAR(Vec3(vel), glm::cross(xi.w, p.value) + xi.v,
                       1e-12 * (1 + glm::length(p.value)));
      EXPECT_EQ(vel.w, 0.0);
    }
  }
}

TEST(Twist, ArithmeticIsComponentWise) {
  const Twist a{Vec3(1, 2, 3), Vec3(4, 5, 6)}, b{Vec3(-1, 0, 1), Vec3(0.5, 0.5, 0.5)};
  EXPECT_TWIST_NEAR(a + b, (Twist{Vec3(0, 2, 4), Vec3(4.5, 5.5, 6.5)}), 0.0);
  EXPECT_TWIST_NEAR(a - b, (Twist{Vec3(2, 2, 2), Vec3(3.5, 4.5, 5.5)}), 0.0);
  EXPECT_TWIST_NEAR(2.0 * a, a * 2.0, 0.0);
  EXPECT_TWIST_NEAR(-a, -1.0 * a, 0.0);
}

TEST(Se3, ExpMatchesTheNumericalMatrixExponential) {
  for (const auto& [label, xi] : samples::twists()) {
    SCOPED_TRACE(label);
    for (const double theta : {1.0, 0.5, -0.8}) {
      EXPECT_MAT4_NEAR(Se3::exp(theta * xi).matrix(), expm(hat(theta * xi)),
                       1e-13 * (1 + glm::length(xi.v)));
    }
  }
}

TEST(Se3, UnitAxisExpMatchesTheNumericalMatrixExponential) {
  // KINEMATICS.md's closed form for |w| = 1, and the prismatic case w = 0.
  const Vec3 n = samples::unit(Vec3(0.3, -0.5, 0.8));
  const Twist cases[] = {
      {Vec3(0.4, 0.2, -0.9), n},
      {Vec3(0.0), Vec3(1, 0, 0)},
      revolute_twist(Vec3(0, 1, 0), Vec3(1, 0, 2)),
      {Vec3(0.5, -1, 2), Vec3(0.0)},  // prismatic
  };
  for (const Twist& xi : cases) {
    SCOPED_TRACE(test::describe(xi));
    for (const double theta : {0.0, 1e-9, 0.3, 2.0, kPi - 1e-6, kPi, 5.0, -1.0}) {
      SCOPED_TRACE(theta);
      EXPECT_MAT4_NEAR(Se3::exp(xi, theta).matrix(), expm(hat(theta * xi)), 1e-13);
      EXPECT_MAT4_NEAR(Se3::exp(xi, theta).matrix(), Se3::exp(theta * xi).matrix(), 1e-14);
    }
  }
}

TEST(Se3, PureTranslationExpIsATranslation) {
  const Se3 t = Se3::exp(Twist{Vec3(1, 2, 3), Vec3(0.0)});
  EXPECT_ROT_NEAR(t.rotation, So3::identity(), 0.0);
  EXPECT_VEC3_NEAR(t.translation, Vec3(1, 2, 3), 0.0);
}

TEST(Se3, ExpOfLogIsIdentity) {
  for (const auto& [label, g] : samples::rigid_motions()) {
    SCOPED_TRACE(label);
    const Se3 back = Se3::exp(g.log());
    EXPECT_ROT_NEAR(back.rotation, g.rotation, 1e-15);
    EXPECT_VEC3_NEAR(back.translation, g.translation, 1e-14);
  }
}

TEST(Se3, LogOfExpIsIdentityBelowPi) {
  for (const auto& [label, xi] : samples::twists()) {
    SCOPED_TRACE(label);
    // Near pi, v = V^-1 t is conditioned like 1/(pi - |w|) in the w direction.
    const double scale = 1 + glm::length(xi.v);
    EXPECT_TWIST_NEAR(Se3::exp(xi).log(), xi,
                      1e-15 * scale / std::max(kPi - glm::length(xi.w), 1e-3));
  }
}

TEST(Se3, ExpIsAccurateOnBothSidesOfTheSeriesThreshold) {
  const Vec3 n = samples::unit(Vec3(0.3, -0.5, 0.8));
  for (const double t : {Se3::kSeriesBelow * (1 - 1e-9), Se3::kSeriesBelow * (1 + 1e-9)}) {
    SCOPED_TRACE(t);
    const Twist xi{Vec3(1, -2, 3), t * n};
    EXPECT_MAT4_NEAR(Se3::exp(xi).matrix(), expm(hat(xi)), 2e-15);
    EXPECT_TWIST_NEAR(Se3::exp(xi).log(), xi, 2e-15);
  }
}

TEST(Se3, TimesInverseIsIdentity) {
  for (const auto& [label, g] : samples::rigid_motions()) {
    SCOPED_TRACE(label);
    const double tol = 4e-15 * (1 + glm::length(g.translation));
    EXPECT_MAT4_NEAR((g * g.inverse()).matrix(), Mat4(1.0), tol);
    EXPECT_MAT4_NEAR((g.inverse() * g).matrix(), Mat4(1.0), tol);
    EXPECT_MAT4_NEAR(g.inverse().matrix(), glm::inverse(g.matrix()), 1e-14);
  }
}

TEST(Se3, CompositionIsAssociative) {
  const auto gs = samples::rigid_motions();
  for (std::size_t n = 0; n + 2 < gs.size(); ++n) {
    SCOPED_TRACE(gs[n].label);
    const Se3 &a = gs[n].value, &b = gs[n + 1].value, &c = gs[n + 2].value;
    EXPECT_MAT4_NEAR(((a * b) * c).matrix(), (a * (b * c)).matrix(), 1e-14);
  }
}

TEST(Se3, CompositionAndActionMatchTheMatrices) {
  const auto gs = samples::rigid_motions();
  for (std::size_t n = 0; n + 1 < gs.size(); ++n) {
    SCOPED_TRACE(gs[n].label + " * " + gs[n + 1].label);
    const Se3 &a = gs[n].value, &b = gs[n + 1].value;
    EXPECT_MAT4_NEAR((a * b).matrix(), a.matrix() * b.matrix(), 1e-14);
    for (const auto& p : samples::points())
      EXPECT_VEC3_NEAR(a * p.value, Vec3(a.matrix() * homogeneous(p.value)),
                       1e-13 * (1 + glm::length(p.value)));
  }
}

TEST(Se3, FromRigidMatrixRoundTrips) {
  for (const auto& [label, g] : samples::rigid_motions()) {
    SCOPED_TRACE(label);
    const auto back = Se3::from_rigid_matrix(g.matrix());
    ASSERT_TRUE(back.has_value());
    EXPECT_ROT_NEAR(back->rotation, g.rotation, 2e-15);
    EXPECT_VEC3_NEAR(back->translation, g.translation, 0.0);
  }
}

// Scale is split off explicitly or the matrix is refused; it is never dropped.
TEST(Se3, MatrixWithScaleIsSplitOrRefused) {
  const Se3 g(So3::exp(Vec3(0.3, -1.1, 0.4)), Vec3(1, 2, -3));
  for (const Vec3& scale : {Vec3(2, 2, 2), Vec3(1, 1, 1.001), Vec3(-1, 1, 1), Vec3(0.5, 3, 1)}) {
    SCOPED_TRACE(test::describe(scale));
    Mat4 s(1.0);
    s[0][0] = scale.x;
    s[1][1] = scale.y;
    s[2][2] = scale.z;
    const Mat4 m = g.matrix() * s;
    EXPECT_FALSE(Se3::from_rigid_matrix(m).has_value());
    const auto split = split_scale(m);
    ASSERT_TRUE(split.has_value());
    EXPECT_VEC3_NEAR(split->scale, scale, 1e-14);
    EXPECT_ROT_NEAR(split->motion.rotation, g.rotation, 1e-14);
    EXPECT_VEC3_NEAR(split->motion.translation, g.translation, 0.0);
    EXPECT_MAT4_NEAR(split->motion.matrix() * s, m, 1e-14);
  }
  Mat4 shear = g.matrix();
  shear[1][0] += 0.3;  // column 1 leans towards x: not T R S
  EXPECT_FALSE(split_scale(shear).has_value());
  EXPECT_FALSE(Se3::from_rigid_matrix(shear).has_value());
}

TEST(Se3, AdjointMatchesConjugation) {
  for (const auto& [label, g] : samples::rigid_motions()) {
    SCOPED_TRACE(label);
    for (const auto& xi : samples::twists()) {
      SCOPED_TRACE(xi.label);
      const double scale = (1 + glm::length(g.translation)) *
                           (1 + glm::length(xi.value.v) + glm::length(xi.value.w));
      EXPECT_TWIST_NEAR(g.adjoint(xi.value),
                        vee_twist(g.matrix() * hat(xi.value) * g.inverse().matrix()),
                        1e-14 * scale);
    }
  }
}

TEST(Se3, AdjointOfAProductIsTheProductOfAdjoints) {
  const auto gs = samples::rigid_motions();
  const auto xis = samples::twists();
  for (std::size_t n = 0; n + 1 < gs.size(); ++n) {
    SCOPED_TRACE(gs[n].label);
    const Se3 &a = gs[n].value, &b = gs[n + 1].value;
    const Twist& xi = xis[n % xis.size()].value;
    EXPECT_TWIST_NEAR((a * b).adjoint(xi), a.adjoint(b.adjoint(xi)), 1e-13);
  }
}

TEST(Se3, AdjointMovesExpAcrossFrames) {
  // g exp(xi) g^-1 = exp(Ad_g xi): what turns local joint twists into spatial ones.
  for (const auto& [label, g] : samples::rigid_motions()) {
    SCOPED_TRACE(label);
    const Twist xi{Vec3(0.3, -0.2, 0.5), Vec3(0.4, 0.1, -0.7)};
    EXPECT_MAT4_NEAR((g * Se3::exp(xi) * g.inverse()).matrix(), Se3::exp(g.adjoint(xi)).matrix(),
                     1e-13 * (1 + glm::length(g.translation)));
  }
}

TEST(Se3, RevoluteTwistExpIsRotationAboutTheAxisPoint) {
  // exp(theta xi) with xi = (-w x q, w) is [[R, (I - R) q], [0, 1]] (KINEMATICS.md).
  const Vec3 axes[] = {Vec3(0, 0, 1), samples::unit(Vec3(1, 1, 0)),
                       samples::unit(Vec3(0.3, -0.5, 0.8))};
  const Vec3 points[] = {Vec3(0.0), Vec3(1, 2, 3), Vec3(-0.5, 0.25, 4)};
  for (const Vec3& w : axes)
    for (const Vec3& q : points)
      for (const double theta : {1e-9, 0.7, kPi, -2.0}) {
        SCOPED_TRACE(test::describe(w) + " through " + test::describe(q));
        const Se3 g = Se3::exp(revolute_twist(w, q), theta);
        const So3 r = So3::exp(theta * w);
        EXPECT_ROT_NEAR(g.rotation, r, 1e-15);
        EXPECT_VEC3_NEAR(g.translation, q - r * q, 1e-14);
        EXPECT_VEC3_NEAR(g * q, q, 1e-14);                          // the axis point stays
        EXPECT_VEC3_NEAR(g * (q + 2.0 * w), q + 2.0 * w, 1e-14);  // and so does the whole axis
        if (std::abs(theta) < kPi) {
          const Twist xi = theta * revolute_twist(w, q);
          EXPECT_TWIST_NEAR(Se3::exp(xi).log(), xi, 1e-13);
        }
      }
}

TEST(Se3, RevoluteTwistIsMinusOmegaCrossQ) {
  const Twist xi = revolute_twist(Vec3(0, 0, 1), Vec3(1, 0, 0));
  EXPECT_VEC3_NEAR(xi.v, Vec3(0, -1, 0), 0.0);
  EXPECT_VEC3_NEAR(xi.w, Vec3(0, 0, 1), 0.0);
}

}  // namespace
}  // namespace skelpipe
