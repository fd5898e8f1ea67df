#include "skelpipe/math/slerp.h"

#include <cmath>

#include <gtest/gtest.h>

#include "skelpipe/math/so3.h"
#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

using samples::kPi;

// Pairs (a, b) covering the hard cases: equal, 1e-9 apart, around the nlerp threshold, 90 deg,
// almost 180 deg, across hemispheres (dot < 0), and random.
std::vector<samples::Labeled<std::pair<Quat, Quat>>> pairs() {
  const auto qs = samples::quats();
  std::vector<samples::Labeled<std::pair<Quat, Quat>>> out;
  const Quat a = So3::exp(Vec3(0.3, -0.2, 0.5)).quat();
  const Vec3 n = samples::unit(Vec3(0.1, 0.7, -0.2));
  auto rotated = [&](double angle) { return (So3::from_quat(a) * So3::exp(angle * n)).quat(); };
  out.push_back({"equal", {a, a}});
  out.push_back({"1e-9 rad apart", {a, rotated(1e-9)}});
  // The threshold is on the S^3 angle, half the rotation angle.
  out.push_back({"just below the nlerp threshold", {a, rotated(2 * kSlerpNlerpBelow * 0.999)}});
  out.push_back({"just above the nlerp threshold", {a, rotated(2 * kSlerpNlerpBelow * 1.001)}});
  out.push_back({"90 deg apart", {a, rotated(kPi / 2)}});
  out.push_back({"pi - 1e-6 apart", {a, rotated(kPi - 1e-6)}});
  out.push_back({"across hemispheres", {a, -rotated(1.0)}});
  for (std::size_t i = 0; i + 1 < qs.size(); i += 5)
    out.push_back({qs[i].label + " -> " + qs[i + 1].label, {qs[i].value, qs[i + 1].value}});
  return out;
}

// Rotation angle between two rotations, in [0, pi].
double rotation_angle(const Quat& a, const Quat& b) {
  return (So3::from_quat(a).inverse() * So3::from_quat(b)).angle();
}

TEST(Slerp, HitsTheEndpoints) {
  for (const auto& [label, ab] : pairs()) {
    SCOPED_TRACE(label);
    EXPECT_ROT_NEAR(slerp(ab.first, ab.second, 0.0), ab.first, 1e-15);
    EXPECT_ROT_NEAR(slerp(ab.first, ab.second, 1.0), ab.second, 1e-15);
  }
}

TEST(Slerp, ReturnsUnitQuaternions) {
  for (const auto& [label, ab] : pairs()) {
    SCOPED_TRACE(label);
    for (double t = -0.5; t <= 1.5; t += 0.125)
      EXPECT_NEAR(slerp(ab.first, ab.second, t).norm(), 1.0, 1e-15);
  }
}

TEST(Slerp, MatchesTheExpLogDefinition) {
  // slerp(a, b, t) = a (a^-1 b)^t = a exp(t log(a^-1 b)) on the shortest arc (KINEMATICS.md).
  for (const auto& [label, ab] : pairs()) {
    SCOPED_TRACE(label);
    const So3 a = So3::from_quat(ab.first);
    const Vec3 rel = (a.inverse() * So3::from_quat(ab.second)).log();
    for (double t = 0; t <= 1.0; t += 0.1)
      EXPECT_ROT_NEAR(slerp(ab.first, ab.second, t), (a * So3::exp(t * rel)).quat(), 1e-14);
  }
}

TEST(Slerp, HasConstantAngularSpeed) {
  for (const auto& [label, ab] : pairs()) {
    SCOPED_TRACE(label);
    const double total = rotation_angle(ab.first, ab.second);
    constexpr int kSteps = 8;
    for (int k = 0; k < kSteps; ++k) {
      const Quat p = slerp(ab.first, ab.second, double(k) / kSteps);
      const Quat q = slerp(ab.first, ab.second, double(k + 1) / kSteps);
      EXPECT_NEAR(rotation_angle(p, q), total / kSteps, 1e-14);
    }
  }
}

TEST(Slerp, TakesTheShortestPathAcrossHemispheres) {
  for (const auto& [label, ab] : pairs()) {
    SCOPED_TRACE(label);
    const Quat& a = ab.first;
    const Quat& b = ab.second;
    // At exactly 180 degrees apart (dot = 0) both arcs are shortest; the choice is arbitrary.
    const bool ambiguous = std::abs(dot(a, b)) < 1e-12;
    for (double t = 0; t <= 1.0; t += 0.25) {
      // -b is the same rotation, so the path must not change...
      if (!ambiguous) {
        EXPECT_ROT_NEAR(slerp(a, -b, t), slerp(a, b, t), 1e-15);
      }
      // ...and it turns by t times the (at most pi) rotation angle, never the long way round.
      EXPECT_NEAR(rotation_angle(a, slerp(a, b, t)), t * rotation_angle(a, b), 1e-14);
    }
  }
}

TEST(Slerp, OfAQuaternionAndItsNegationIsConstant) {
  for (const auto& [label, q] : samples::quats()) {
    SCOPED_TRACE(label);
    EXPECT_ROT_NEAR(slerp(q, -q, 0.37), q, 1e-15);
  }
}

TEST(Slerp, NlerpBranchAgreesWithTheExactSlerp) {
  // Just below the threshold slerp() is nlerp; the true slerp is a exp(t log(a^-1 b)).
  const Quat a = So3::exp(Vec3(0.3, -0.2, 0.5)).quat();
  const Vec3 rel = 2 * kSlerpNlerpBelow * 0.999 * samples::unit(Vec3(0.1, 0.7, -0.2));
  const Quat b = (So3::from_quat(a) * So3::exp(rel)).quat();
  for (double t = 0; t <= 1.0; t += 0.05)
    EXPECT_ROT_NEAR(slerp(a, b, t), (So3::from_quat(a) * So3::exp(t * rel)).quat(), 3e-16);
}

TEST(Nlerp, HitsTheEndpointsOnTheShortestPathAndStaysUnit) {
  for (const auto& [label, ab] : pairs()) {
    SCOPED_TRACE(label);
    EXPECT_ROT_NEAR(nlerp(ab.first, ab.second, 0.0), ab.first, 1e-15);
    EXPECT_ROT_NEAR(nlerp(ab.first, ab.second, 1.0), ab.second, 1e-15);
    const bool ambiguous = std::abs(dot(ab.first, ab.second)) < 1e-12;  // 180 deg apart
    for (double t = 0; t <= 1.0; t += 0.25) {
      EXPECT_NEAR(nlerp(ab.first, ab.second, t).norm(), 1.0, 1e-15);
      if (!ambiguous) {
        EXPECT_ROT_NEAR(nlerp(ab.first, -ab.second, t), nlerp(ab.first, ab.second, t), 1e-15);
      }
      EXPECT_LE(rotation_angle(ab.first, nlerp(ab.first, ab.second, t)),
                rotation_angle(ab.first, ab.second) + 1e-15);
    }
  }
}

}  // namespace
}  // namespace skelpipe
