// The group properties of SO(3) and SE(3), written once and run for both (after the test suite
// of Sophus, github.com/strasdat/Sophus, test/core/tests.hpp): hat and vee, exp and log, the
// adjoint of products and of inverses, ad as the derivative of Ad, and every Jacobian against
// central differences, near theta = 0 and near pi included. The tangent vectors, matrices and
// adjoints are handled as Eigen objects through math/eigen.h, so the same test reads both groups;
// the matrix exponential they are checked against is Eigen's own (unsupported/MatrixFunctions:
// Pade approximation with scaling and squaring), independent of skelpipe's closed forms.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "skelpipe/math/eigen.h"
#include "skelpipe/math/se3.h"
#include "skelpipe/math/so3.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

using samples::kPi;

struct So3Group {
  static constexpr const char* kName = "SO(3)";
  static constexpr int kDof = 3;
  using Element = So3;
  using Tangent = Eigen::Vector3d;
  using Algebra = Eigen::Matrix3d;  // hat(x)
  using Adjoint = Eigen::Matrix3d;

  static Element exp(const Tangent& x) { return So3::exp(to_glm(x)); }
  static Tangent log(const Element& g) { return to_eigen(g.log()); }
  static Algebra hat(const Tangent& x) { return to_eigen(skelpipe::hat(to_glm(x))); }
  static Tangent vee(const Algebra& m) { return to_eigen(skelpipe::vee(to_glm(m))); }
  static Algebra matrix(const Element& g) { return to_eigen(g.matrix()); }
  static Adjoint adjoint(const Element& g) { return matrix(g); }  // Ad_R = R
  static Tangent apply_adjoint(const Element& g, const Tangent& x) { return to_eigen(g * to_glm(x)); }
  static Adjoint ad(const Tangent& x) { return hat(x); }  // [w, u] = w x u

  // Tangent vectors with |rotation| < pi, hard cases first.
  static std::vector<samples::Labeled<Tangent>> tangents() {
    std::vector<samples::Labeled<Tangent>> out;
    for (const auto& [label, w] : samples::rotvecs_below_pi()) out.push_back({label, to_eigen(w)});
    return out;
  }
  static std::vector<samples::Labeled<Element>> elements() { return samples::rotations(); }
};

struct Se3Group {
  static constexpr const char* kName = "SE(3)";
  static constexpr int kDof = 6;
  using Element = Se3;
  using Tangent = Vector6;
  using Algebra = Eigen::Matrix4d;
  using Adjoint = Mat6;

  static Element exp(const Tangent& x) { return Se3::exp(to_twist(x)); }
  static Tangent log(const Element& g) { return to_eigen(g.log()); }
  static Algebra hat(const Tangent& x) { return to_eigen(skelpipe::hat(to_twist(x))); }
  static Tangent vee(const Algebra& m) {
    Mat4 g;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) g[c][r] = m(r, c);
    return to_eigen(vee_twist(g));
  }
  static Algebra matrix(const Element& g) { return to_eigen(g.matrix()); }
  static Adjoint adjoint(const Element& g) { return adjoint_matrix(g); }
  static Tangent apply_adjoint(const Element& g, const Tangent& x) {
    return to_eigen(g.adjoint(to_twist(x)));
  }
  static Adjoint ad(const Tangent& x) { return skelpipe::ad(to_twist(x)); }

  static std::vector<samples::Labeled<Tangent>> tangents() {
    std::vector<samples::Labeled<Tangent>> out;
    for (const auto& [label, xi] : samples::twists()) out.push_back({label, to_eigen(xi)});
    return out;
  }
  static std::vector<samples::Labeled<Element>> elements() { return samples::rigid_motions(); }
};

template <typename G>
class LieGroup : public ::testing::Test {};
using Groups = ::testing::Types<So3Group, Se3Group>;
TYPED_TEST_SUITE(LieGroup, Groups);

template <typename M>
double max_abs(const M& m) {
  return m.cwiseAbs().maxCoeff();
}

TYPED_TEST(LieGroup, VeeInvertsHatAndHatIsLinear) {
  using G = TypeParam;
  const auto xs = G::tangents();
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    SCOPED_TRACE(xs[i].label);
    const auto& x = xs[i].value;
    const auto& y = xs[i + 1].value;
    EXPECT_EQ(max_abs(G::vee(G::hat(x)) - x), 0.0);
    EXPECT_LE(max_abs(G::hat(2.5 * x - 0.5 * y) - (2.5 * G::hat(x) - 0.5 * G::hat(y))),
              1e-15 * (1 + max_abs(x) + max_abs(y)));
  }
}

TYPED_TEST(LieGroup, ExpIsTheMatrixExponentialOfHat) {
  using G = TypeParam;
  for (const auto& [label, x] : G::tangents()) {
    SCOPED_TRACE(label);
    const typename G::Algebra reference = G::hat(x).exp();
    const typename G::Algebra got = G::matrix(G::exp(x));
    EXPECT_LE(max_abs(got - reference), 2e-14 * (1 + max_abs(x))) << G::kName;
  }
}

TYPED_TEST(LieGroup, LogInvertsExp) {
  using G = TypeParam;
  for (const auto& [label, x] : G::tangents()) {  // all below pi: log(exp(x)) is x itself
    SCOPED_TRACE(label);
    EXPECT_LE(max_abs(G::log(G::exp(x)) - x), 1e-12 * (1 + max_abs(x)));
  }
  for (const auto& [label, g] : G::elements()) {  // pi included: either sign of the log is g
    SCOPED_TRACE(label);
    EXPECT_LE(max_abs(G::matrix(G::exp(G::log(g))) - G::matrix(g)), 1e-13 * (1 + max_abs(G::matrix(g))));
  }
}

TYPED_TEST(LieGroup, AdjointOfProductsInversesAndConjugation) {
  using G = TypeParam;
  const auto gs = G::elements();
  const auto xs = G::tangents();
  for (std::size_t i = 0; i + 1 < gs.size(); ++i) {
    SCOPED_TRACE(gs[i].label);
    const auto& g = gs[i].value;
    const auto& h = gs[i + 1].value;
    const double scale = 1 + max_abs(G::adjoint(g)) * max_abs(G::adjoint(h));
    EXPECT_LE(max_abs(G::adjoint(g * h) - G::adjoint(g) * G::adjoint(h)), 1e-13 * scale);
    EXPECT_LE(max_abs(G::adjoint(g.inverse()) * G::adjoint(g) - G::Adjoint::Identity()), 1e-13 * scale);
    for (std::size_t k = 0; k < xs.size(); k += 5) {
      const auto& x = xs[k].value;
      // hat(Ad_g x) = g hat(x) g^-1
      const typename G::Tangent conjugated = G::vee(G::matrix(g) * G::hat(x) * G::matrix(g.inverse()));
      EXPECT_LE(max_abs(G::adjoint(g) * x - conjugated), 1e-13 * scale * (1 + max_abs(x)));
      EXPECT_LE(max_abs(G::apply_adjoint(g, x) - G::adjoint(g) * x), 1e-13 * scale * (1 + max_abs(x)));
    }
  }
}

// ad_x y = [x, y] = vee(hat(x) hat(y) - hat(y) hat(x)), and ad is the derivative of Ad along exp:
// d/ds Ad_{exp(s x)} at s = 0, by central differences.
TYPED_TEST(LieGroup, AdIsTheBracketAndTheDerivativeOfAd) {
  using G = TypeParam;
  const auto xs = G::tangents();
  const double h = 1e-6;
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    SCOPED_TRACE(xs[i].label);
    const auto& x = xs[i].value;
    const auto& y = xs[i + 1].value;
    const typename G::Tangent bracket = G::vee(G::hat(x) * G::hat(y) - G::hat(y) * G::hat(x));
    EXPECT_LE(max_abs(G::ad(x) * y - bracket), 1e-14 * (1 + max_abs(x)) * (1 + max_abs(y)));
    const typename G::Adjoint numeric =
        (G::adjoint(G::exp(h * x)) - G::adjoint(G::exp(-h * x))) / (2 * h);
    EXPECT_LE(max_abs(numeric - G::ad(x)), 1e-6 * (1 + max_abs(G::ad(x))));
  }
}

// ---------------------------------------------------------------------------------------------
// The SO(3) Jacobians (so3.h), against central differences.

// Rotation vectors for the Jacobians: those of the other tests, and beyond pi, where exponential
// coordinates made continuous over time go (J_l^-1 holds up to 2 pi).
std::vector<samples::Labeled<Vec3>> jacobian_points() {
  auto out = samples::rotvecs_below_pi();
  const Vec3 skew = samples::unit(Vec3(0.3, -0.5, 0.8));
  out.push_back({"just below the Jacobian series threshold", (1 - 1e-6) * kJacobianSeriesBelow * skew});
  out.push_back({"just above the Jacobian series threshold", (1 + 1e-6) * kJacobianSeriesBelow * skew});
  out.push_back({"pi exactly about a skew axis", kPi * skew});
  out.push_back({"pi + 0.5 about a skew axis", (kPi + 0.5) * skew});
  out.push_back({"2 pi - 0.1 about a skew axis", (2 * kPi - 0.1) * skew});
  return out;
}

// The change of the rotation, as a rotation vector, between exp(r - h e_k) and exp(r + h e_k),
// seen on the left (spatial) or on the right (body), per unit of h.
Eigen::Matrix3d numeric_jacobian(const Vec3& r, bool left, double h) {
  Eigen::Matrix3d j;
  for (int k = 0; k < 3; ++k) {
    Vec3 e(0.0);
    e[k] = h;
    const So3 plus = So3::exp(r + e), minus = So3::exp(r - e), at = So3::exp(r);
    const Vec3 d = left ? (plus * at.inverse()).log() - (minus * at.inverse()).log()
                        : (at.inverse() * plus).log() - (at.inverse() * minus).log();
    j.col(k) = to_eigen(d / (2 * h));
  }
  return j;
}

TEST(So3Jacobians, LeftAndRightMatchCentralDifferences) {
  const double h = 1e-6;
  for (const auto& [label, r] : jacobian_points()) {
    SCOPED_TRACE(label);
    const Eigen::Matrix3d jl = to_eigen(so3_left_jacobian(r)), jr = to_eigen(so3_right_jacobian(r));
    // Central differences: O(h^2) = 1e-12 truncation, ~eps / h = 1e-10 rounding; relative to the
    // Jacobian's size.
    EXPECT_LE(max_abs(numeric_jacobian(r, true, h) - jl), 1e-8 * max_abs(jl));
    EXPECT_LE(max_abs(numeric_jacobian(r, false, h) - jr), 1e-8 * max_abs(jr));
    EXPECT_LE(max_abs(jr - jl.transpose()), 1e-15);
  }
}

TEST(So3Jacobians, InversesInvert) {
  for (const auto& [label, r] : jacobian_points()) {
    SCOPED_TRACE(label);
    const Eigen::Matrix3d jl = to_eigen(so3_left_jacobian(r));
    const Eigen::Matrix3d jl_inv = to_eigen(so3_left_jacobian_inverse(r));
    const Eigen::Matrix3d jr_inv = to_eigen(so3_right_jacobian_inverse(r));
    const double cond = max_abs(jl) * max_abs(jl_inv);
    EXPECT_LE(max_abs(jl_inv * jl - Eigen::Matrix3d::Identity()), 1e-14 * cond);
    EXPECT_LE(max_abs(jr_inv * to_eigen(so3_right_jacobian(r)) - Eigen::Matrix3d::Identity()), 1e-14 * cond);
  }
}

// The derivative of exponential coordinates: a rotation turned on the left by a small spatial
// rotation d has exponential coordinates r + J_l(r)^-1 d (and on the right, r + J_r(r)^-1 d).
// Below pi only, where log() returns the same branch on both sides of r.
TEST(So3Jacobians, InverseIsTheDerivativeOfLog) {
  const double h = 1e-7;
  for (const auto& [label, r] : samples::rotvecs_below_pi()) {
    if (glm::length(r) > kPi - 1e-4) continue;  // r +- h may cross pi, where log() jumps
    SCOPED_TRACE(label);
    Eigen::Matrix3d left, right;
    for (int k = 0; k < 3; ++k) {
      Vec3 e(0.0);
      e[k] = h;
      const So3 at = So3::exp(r);
      left.col(k) = to_eigen(((So3::exp(e) * at).log() - (So3::exp(-e) * at).log()) / (2 * h));
      right.col(k) = to_eigen(((at * So3::exp(e)).log() - (at * So3::exp(-e)).log()) / (2 * h));
    }
    const Eigen::Matrix3d jl_inv = to_eigen(so3_left_jacobian_inverse(r));
    EXPECT_LE(max_abs(left - jl_inv), 1e-7 * max_abs(jl_inv));  // h = 1e-7: rounding ~eps / h
    EXPECT_LE(max_abs(right - to_eigen(so3_right_jacobian_inverse(r))), 1e-7 * max_abs(jl_inv));
  }
}

// The series and the closed forms of the coefficients meet at the threshold, to the precision the
// closed forms keep there: 1 - cos t is computed as 2 sin^2(t / 2) (no cancellation), t - sin t
// ~ t^3 / 6 loses 6 eps / t^2 relative, 1 - (t / 2) cot(t / 2) ~ t^2 / 12 loses 12 eps / t^2.
TEST(So3Jacobians, SeriesMeetsTheClosedFormAtTheThreshold) {
  const double t = kJacobianSeriesBelow, eps = std::numeric_limits<double>::epsilon();
  const double below = t * (1 - 1e-12), above = t * (1 + 1e-12);
  const auto lo = so3_left_jacobian_coefficients(below), hi = so3_left_jacobian_coefficients(above);
  EXPECT_NEAR(lo.a, hi.a, 8 * eps * lo.a);
  EXPECT_NEAR(lo.b, hi.b, 6 * eps / (t * t) * lo.b);
  const double c = so3_left_jacobian_inverse_coefficient(below);
  EXPECT_NEAR(c, so3_left_jacobian_inverse_coefficient(above), 12 * eps / (t * t) * c);
}

// Se3::exp's V and Se3::log's V^-1 are the SO(3) left Jacobian and its inverse.
TEST(So3Jacobians, AreSe3sTranslationMaps) {
  for (const auto& [label, xi] : samples::twists()) {
    SCOPED_TRACE(label);
    const Vec3 p = Se3::exp(xi).translation;
    EXPECT_LE(glm::length(p - so3_left_jacobian(xi.w) * xi.v), 1e-14 * (1 + glm::length(xi.v)));
    EXPECT_LE(glm::length(so3_left_jacobian_inverse(xi.w) * p - xi.v), 1e-13 * (1 + glm::length(xi.v)));
  }
}

}  // namespace
}  // namespace skelpipe
