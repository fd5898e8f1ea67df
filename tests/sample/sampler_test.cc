// Appendix C of glTF 2.0 checked against values derived by hand, not against the same formulas.
#include "skelpipe/sample/sampler.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::cubic;
using testing::linear;
using testing::quat_about_z;
using testing::step;

constexpr double kPi = std::numbers::pi;
constexpr double kTight = 1e-12;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> eval(const Sampler& s, double t, bool rotation = false) {
  std::vector<double> out(static_cast<std::size_t>(s.components), -999.0);
  evaluate(s, rotation, t, out);
  return out;
}

std::vector<double> q4(const Quat& q) { return {q.x, q.y, q.z, q.w}; }

// |a - b| <= tol component-wise, or |a + b| <= tol (q and -q are one rotation).
void expect_same_rotation(const std::vector<double>& got, const Quat& want, double tol) {
  ASSERT_EQ(got.size(), 4u);
  double plus = 0, minus = 0;
  const std::array<double, 4> w = {want.x, want.y, want.z, want.w};
  for (std::size_t i = 0; i < 4; ++i) {
    plus = std::max(plus, std::abs(got[i] - w[i]));
    minus = std::max(minus, std::abs(got[i] + w[i]));
  }
  EXPECT_LE(std::min(plus, minus), tol)
      << "got (" << got[0] << ", " << got[1] << ", " << got[2] << ", " << got[3] << "), want ("
      << w[0] << ", " << w[1] << ", " << w[2] << ", " << w[3] << ") up to sign";
}

void expect_values(const std::vector<double>& got, const std::vector<double>& want, double tol) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    EXPECT_NEAR(got[i], want[i], tol) << "component " << i;
}

double norm4(const std::vector<double>& q) {
  return std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

// ---------------------------------------------------------------------------------------------
// find_key

// The definition: the largest k with times[k] <= t, clamped to [0, n - 1].
std::size_t brute_force_key(const std::vector<double>& times, double t) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < times.size(); ++i)
    if (times[i] <= t) k = i;
  return k;
}

TEST(FindKey, ReturnsTheSegmentHoldingT) {
  const std::vector<double> times = {0.0, 0.5, 2.0, 3.0};
  EXPECT_EQ(find_key(times, 0.0), 0u);
  EXPECT_EQ(find_key(times, 0.25), 0u);
  EXPECT_EQ(find_key(times, 0.5), 1u);  // a key time starts its own segment
  EXPECT_EQ(find_key(times, 1.999), 1u);
  EXPECT_EQ(find_key(times, 2.0), 2u);
  EXPECT_EQ(find_key(times, 2.5), 2u);
  EXPECT_EQ(find_key(times, 3.0), 3u);
}

TEST(FindKey, ClampsOutsideTheKeys) {
  const std::vector<double> times = {1.0, 2.0, 4.0};
  EXPECT_EQ(find_key(times, -100.0), 0u);
  EXPECT_EQ(find_key(times, 0.999), 0u);
  EXPECT_EQ(find_key(times, 4.0), 2u);
  EXPECT_EQ(find_key(times, 1e9), 2u);
}

TEST(FindKey, HandlesOneAndZeroKeys) {
  const std::vector<double> one = {0.7};
  EXPECT_EQ(find_key(one, -1.0), 0u);
  EXPECT_EQ(find_key(one, 0.7), 0u);
  EXPECT_EQ(find_key(one, 9.0), 0u);
  EXPECT_EQ(find_key(std::vector<double>{}, 1.0), 0u);
}

TEST(FindKey, AnyHintGivesTheAnswerWithoutHintAcrossRandomTimes) {
  const unsigned seed = 20240611u;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> gap(0.001, 0.5);
  for (int round = 0; round < 20; ++round) {
    const std::size_t n = 1 + rng() % 40;
    std::vector<double> times;
    double t = std::uniform_real_distribution<double>(-2, 2)(rng);
    for (std::size_t i = 0; i < n; ++i) times.push_back(t += gap(rng));
    std::uniform_real_distribution<double> when(times.front() - 1, times.back() + 1);
    for (int q = 0; q < 200; ++q) {
      // Some queries land exactly on keys, the rest anywhere (including outside the keys).
      const double at = q % 5 == 0 ? times[rng() % n] : when(rng);
      const std::size_t want = brute_force_key(times, at);
      ASSERT_EQ(find_key(times, at), want) << "seed " << seed << " t=" << at;
      for (std::size_t hint :
           {std::size_t{0}, want, want + 1, want + 2, want - 1, n - 1, n, n + 7,
            static_cast<std::size_t>(rng() % (n + 3)), std::numeric_limits<std::size_t>::max()})
        ASSERT_EQ(find_key(times, at, hint), want)
            << "seed " << seed << " round " << round << " t=" << at << " hint=" << hint;
    }
  }
}

TEST(FindKey, SequentialHintsFollowAForwardAndBackwardSweep) {
  const std::vector<double> times = {0.0, 0.1, 0.15, 0.7, 0.71, 2.0};
  std::size_t hint = 0;
  for (int i = -10; i <= 230; ++i) {
    const double t = i * 0.01;
    hint = find_key(times, t, hint);
    ASSERT_EQ(hint, brute_force_key(times, t)) << "t=" << t;
  }
  for (int i = 230; i >= -10; --i) {
    const double t = i * 0.01;
    hint = find_key(times, t, hint);
    ASSERT_EQ(hint, brute_force_key(times, t)) << "t=" << t;
  }
}

// ---------------------------------------------------------------------------------------------
// STEP

TEST(EvaluateStep, HoldsTheKeyAtOrBeforeT) {
  Sampler s = step({0.0, 1.0, 3.0}, {1, 2, 3, 4, 5, 6, 7, 8, 9}, 3);
  EXPECT_EQ(eval(s, 0.0), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(eval(s, 0.999), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(eval(s, 1.0), (std::vector<double>{4, 5, 6}));
  EXPECT_EQ(eval(s, 2.999), (std::vector<double>{4, 5, 6}));
  EXPECT_EQ(eval(s, 3.0), (std::vector<double>{7, 8, 9}));
}

TEST(EvaluateStep, HoldsRotationsWithoutBlending) {
  const Quat a = quat_about_z(0.2), b = quat_about_z(1.2);
  std::vector<double> v = q4(a);
  for (double c : q4(b)) v.push_back(c);
  Sampler s = step({0.0, 1.0}, v, 4);
  expect_same_rotation(eval(s, 0.9, true), a, kTight);
  expect_same_rotation(eval(s, 1.0, true), b, kTight);
}

// ---------------------------------------------------------------------------------------------
// LINEAR

TEST(EvaluateLinear, LerpsTranslationsToTheMidpoint) {
  Sampler s = linear({0.0, 2.0}, {0, 0, 0, 2, 4, -6}, 3);
  expect_values(eval(s, 1.0), {1, 2, -3}, kTight);
  expect_values(eval(s, 0.5), {0.5, 1, -1.5}, kTight);
}

TEST(EvaluateLinear, UsesTheSegmentsOwnSpacing) {
  // Keys at 1, 1.5, 4: t = 2.75 is halfway through the second segment.
  Sampler s = linear({1.0, 1.5, 4.0}, {0, 10, 30}, 1);
  expect_values(eval(s, 1.25), {5}, kTight);
  expect_values(eval(s, 2.75), {20}, kTight);
  expect_values(eval(s, 3.5), {26}, kTight);
}

TEST(EvaluateLinear, LerpsEveryMorphWeight) {
  Sampler s = linear({0.0, 1.0}, {0, 1, 0.5, 1, 0, 0.5}, 3);
  expect_values(eval(s, 0.25), {0.25, 0.75, 0.5}, kTight);
}

TEST(EvaluateLinear, SlerpsFrom0To90DegreesAboutZTo45AtTheMiddle) {
  // (0, 0, sin(45/2 deg), cos(45/2 deg)) is the rotation by 45 degrees about +Z.
  const Quat q90 = Quat::xyzw(0, 0, std::sqrt(0.5), std::sqrt(0.5));
  std::vector<double> v = {0, 0, 0, 1, q90.x, q90.y, q90.z, q90.w};
  Sampler s = linear({0.0, 1.0}, v, 4);
  const Quat q45 = Quat::xyzw(0, 0, std::sin(kPi / 8), std::cos(kPi / 8));
  expect_same_rotation(eval(s, 0.5, true), q45, 1e-12);
}

TEST(EvaluateLinear, SlerpHasConstantAngularSpeed) {
  const Quat q90 = Quat::xyzw(0, 0, std::sqrt(0.5), std::sqrt(0.5));
  Sampler s = linear({2.0, 6.0}, {0, 0, 0, 1, q90.x, q90.y, q90.z, q90.w}, 4);
  // t = 3 is a quarter of the way: 22.5 degrees; t = 5.6 is 90% of it: 81 degrees.
  expect_same_rotation(eval(s, 3.0, true), Quat::xyzw(0, 0, std::sin(kPi / 16), std::cos(kPi / 16)),
                       1e-12);
  const double a = 0.9 * kPi / 2;
  expect_same_rotation(eval(s, 5.6, true), Quat::xyzw(0, 0, std::sin(a / 2), std::cos(a / 2)),
                       1e-12);
}

TEST(EvaluateLinear, SlerpTakesTheShortArcWhenTheSecondKeyIsStoredNegated) {
  // -q90 is the same 90-degree rotation. Interpolating towards -q90 without flipping it would go
  // the long way round (135 degrees about -Z at the middle); the short arc gives 45 about +Z.
  const double h = std::sqrt(0.5);
  Sampler s = linear({0.0, 1.0}, {0, 0, 0, 1, 0, 0, -h, -h}, 4);
  expect_same_rotation(eval(s, 0.5, true), Quat::xyzw(0, 0, std::sin(kPi / 8), std::cos(kPi / 8)),
                       1e-12);
  const double a = kPi / 2 * 0.25;
  expect_same_rotation(eval(s, 0.25, true), Quat::xyzw(0, 0, std::sin(a / 2), std::cos(a / 2)),
                       1e-12);
}

TEST(EvaluateLinear, SlerpResultIsUnitForQuantizedKeys) {
  // Keys as a normalized BYTE file gives them: off unit length by quantization.
  Sampler s = linear({0.0, 1.0}, {0, 0, 0, 127.0 / 127, 0, 0, 90.0 / 127, 90.0 / 127}, 4);
  std::vector<double> mid = eval(s, 0.5, true);
  EXPECT_NEAR(norm4(mid), 1.0, 1e-12);
  expect_same_rotation(mid, Quat::xyzw(0, 0, std::sin(kPi / 8), std::cos(kPi / 8)), 1e-12);
}

// ---------------------------------------------------------------------------------------------
// CUBICSPLINE

// Keys of the cubic p(t) = (t^3, 2 t^2 - t, 5 - t^3) at `times`, with in- and out-tangents equal to
// the derivative (3 t^2, 4 t - 1, -3 t^2). A cubic Hermite segment with these end values and
// end derivatives is that cubic, so the sampler must reproduce it exactly everywhere.
Sampler cubic_keys_of_known_polynomial(const std::vector<double>& times) {
  std::vector<double> v;
  for (double t : times) {
    const std::array<double, 3> d = {3 * t * t, 4 * t - 1, -3 * t * t};
    const std::array<double, 3> p = {t * t * t, 2 * t * t - t, 5 - t * t * t};
    v.insert(v.end(), d.begin(), d.end());  // in-tangent
    v.insert(v.end(), p.begin(), p.end());  // value
    v.insert(v.end(), d.begin(), d.end());  // out-tangent
  }
  return cubic(times, v, 3);
}

TEST(EvaluateCubicSpline, ReproducesACubicOnUnevenKeySpacing) {
  Sampler s = cubic_keys_of_known_polynomial({0.0, 0.5, 2.0, 3.0});
  // Hand values: t = 0.25: (1/64, -0.125, 5 - 1/64); t = 1: (1, 1, 4); t = 1.7: (4.913, 4.08,
  // 0.087); t = 2.5: (15.625, 10, -10.625).
  expect_values(eval(s, 0.25), {0.015625, -0.125, 4.984375}, 1e-12);
  expect_values(eval(s, 1.0), {1, 1, 4}, 1e-12);
  expect_values(eval(s, 1.7), {4.913, 4.08, 0.087}, 1e-12);
  expect_values(eval(s, 2.5), {15.625, 10, -10.625}, 1e-12);
  expect_values(eval(s, 2.0), {8, 6, -3}, 1e-12);
}

TEST(EvaluateCubicSpline, ReproducesACubicAtManyTimes) {
  Sampler s = cubic_keys_of_known_polynomial({-1.0, -0.2, 0.1, 1.4, 1.5, 3.0});
  for (int i = 0; i <= 400; ++i) {
    const double t = -1.0 + 4.0 * i / 400;
    const double p0 = t * t * t, p1 = 2 * t * t - t, p2 = 5 - t * t * t;
    expect_values(eval(s, t), {p0, p1, p2}, 1e-11);
  }
}

TEST(EvaluateCubicSpline, ScalesTangentsByTheKeySpacing) {
  // One segment over [0, 2]: p(0) = 0, p'(0) = 1, p(2) = 0, p'(2) = 0. The cubic with those ends
  // is p(t) = t (t - 2)^2 / 4, so p(1) = 0.25 and p(0.5) = 0.28125. Unscaled tangents give half.
  Sampler s = cubic({0.0, 2.0}, {0, 0, 1, 0, 0, 0}, 1);
  expect_values(eval(s, 1.0), {0.25}, 1e-12);
  expect_values(eval(s, 0.5), {0.28125}, 1e-12);
  expect_values(eval(s, 1.5), {0.09375}, 1e-12);
}

TEST(EvaluateCubicSpline, UsesTheInTangentOfTheSegmentsEndKey) {
  // p(0) = 0, p'(0) = 0, p(1) = 0, p'(1) = 1 (in-tangent of key 1): p(t) = t^2 (t - 1), p(0.5) =
  // -0.125. Key 1's out-tangent (7) belongs to the next segment.
  Sampler s = cubic({0.0, 1.0, 2.0}, {0, 0, 0, 1, 0, 7, 0, 5, 0}, 1);
  expect_values(eval(s, 0.5), {-0.125}, 1e-12);
}

TEST(EvaluateCubicSpline, IgnoresTheFirstInTangentAndTheLastOutTangent) {
  Sampler s = cubic_keys_of_known_polynomial({0.0, 0.5, 2.0, 3.0});
  // NaN would poison any result that used them, even with a zero weight.
  for (std::size_t c = 0; c < 3; ++c) {
    s.values[c] = kNaN;                  // key 0 in-tangent
    s.values[3 * 3 * 3 + 6 + c] = kNaN;  // key 3 out-tangent
  }
  for (double t : {-1.0, 0.0, 0.1, 0.5, 1.0, 2.2, 2.9, 3.0, 4.0}) {
    std::vector<double> v = eval(s, t);
    const double tc = std::clamp(t, 0.0, 3.0);
    expect_values(v, {tc * tc * tc, 2 * tc * tc - tc, 5 - tc * tc * tc}, 1e-12);
  }
}

TEST(EvaluateCubicSpline, NormalizesRotations) {
  // Values identity and 90 degrees about Z, zero tangents: at u = 1/2 the Hermite basis weights
  // both values 1/2, giving (q0 + q1) / 2 with norm cos(22.5 deg) < 1. Normalised, that is the
  // rotation halfway between: 45 degrees about Z.
  const double h = std::sqrt(0.5);
  Sampler s = cubic({0.0, 1.0},
                    {0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0,   // key 0: in-tangent, value, out-tangent
                     0, 0, 0, 0, 0, 0, h, h, 0, 0, 0, 0},  // key 1
                    4);
  std::vector<double> mid = eval(s, 0.5, true);
  EXPECT_NEAR(norm4(mid), 1.0, 1e-12);
  expect_same_rotation(mid, Quat::xyzw(0, 0, std::sin(kPi / 8), std::cos(kPi / 8)), 1e-12);
  // Without `rotation`, the raw Hermite value: (0, 0, h/2, (1 + h)/2).
  expect_values(eval(s, 0.5, false), {0, 0, h / 2, (1 + h) / 2}, 1e-12);
}

TEST(CubicSegment, BetweenKeysThatAreNotNeighboursIsTheCubicThroughBoth) {
  // Keys of one cubic polynomial carry its exact derivatives, so the segment from key 0 straight
  // to key 3 (keys 1 and 2 left out) is that cubic too: what `reduce --keep-cubic` relies on.
  const std::vector<double> times = {0.0, 0.5, 2.0, 3.0};
  const Sampler s = cubic_keys_of_known_polynomial(times);
  const double* key0 = s.values.data();
  const double* key3 = s.values.data() + 3 * s.stride();
  std::vector<double> out(3);
  for (int i = 0; i <= 30; ++i) {
    const double u = i / 30.0, t = 3.0 * u;
    cubic_segment(key0, key3, 3, 3.0, u, false, out);
    expect_values(out, {t * t * t, 2 * t * t - t, 5 - t * t * t}, 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// Every mode: ends and single keys

TEST(Evaluate, ClampsBeforeTheFirstAndAfterTheLastKey) {
  std::vector<Sampler> samplers = {
      step({1.0, 2.0}, {3, 4, 5, 6, 7, 8}, 3), linear({1.0, 2.0}, {3, 4, 5, 6, 7, 8}, 3),
      // CUBICSPLINE: the end values (not tangents) are held.
      cubic({1.0, 2.0}, {9, 9, 9, 3, 4, 5, 9, 9, 9, -9, -9, -9, 6, 7, 8, -9, -9, -9}, 3)};
  for (const Sampler& s : samplers) {
    SCOPED_TRACE(std::string(to_string(s.interpolation)));
    EXPECT_EQ(eval(s, -5.0), (std::vector<double>{3, 4, 5}));
    EXPECT_EQ(eval(s, 0.999), (std::vector<double>{3, 4, 5}));
    EXPECT_EQ(eval(s, 1.0), (std::vector<double>{3, 4, 5}));
    EXPECT_EQ(eval(s, 2.0), (std::vector<double>{6, 7, 8}));
    EXPECT_EQ(eval(s, 2.001), (std::vector<double>{6, 7, 8}));
    EXPECT_EQ(eval(s, 1e6), (std::vector<double>{6, 7, 8}));
  }
}

TEST(Evaluate, ClampsRotationsToTheEndKeys) {
  const Quat a = quat_about_z(0.3), b = quat_about_z(-0.7);
  std::vector<double> v = q4(a);
  for (double c : q4(b)) v.push_back(c);
  Sampler s = linear({0.5, 1.5}, v, 4);
  expect_same_rotation(eval(s, 0.0, true), a, kTight);
  expect_same_rotation(eval(s, 3.0, true), b, kTight);
}

TEST(Evaluate, ASingleKeyHoldsEverywhere) {
  std::vector<Sampler> samplers = {
      step({0.8}, {1.5, 0.5, 1.5}, 3), linear({0.8}, {1.5, 0.5, 1.5}, 3),
      cubic({0.8}, {kNaN, kNaN, kNaN, 1.5, 0.5, 1.5, kNaN, kNaN, kNaN}, 3)};
  for (const Sampler& s : samplers) {
    SCOPED_TRACE(std::string(to_string(s.interpolation)));
    for (double t : {-1.0, 0.0, 0.8, 0.81, 100.0})
      EXPECT_EQ(eval(s, t), (std::vector<double>{1.5, 0.5, 1.5})) << "t=" << t;
  }
}

TEST(Evaluate, ASingleRotationKeyIsNormalised) {
  Sampler s = linear({0.0}, {0, 0, 0, 2}, 4);
  expect_values(eval(s, 5.0, true), {0, 0, 0, 1}, kTight);
}

TEST(Evaluate, HitsKeyValuesExactlyAtKeyTimes) {
  Sampler s = linear({0.0, 0.3, 0.7, 1.0}, {0.1, 0.2, 0.4, 0.8}, 1);
  EXPECT_EQ(eval(s, 0.3)[0], 0.2);
  EXPECT_EQ(eval(s, 0.7)[0], 0.4);
  Sampler c = cubic_keys_of_known_polynomial({0.0, 0.5, 2.0, 3.0});
  expect_values(eval(c, 0.5), {0.125, 0.0, 4.875}, 1e-15);
  // A rotation at a key time is that key, bit for bit when it is unit (no slerp in between) ...
  const Quat k1 = quat_about_z(0.4), k2 = quat_about_z(1.1);
  Sampler r = linear({0.0, 0.3, 0.7}, {0, 0, 0, 1, k1.x, k1.y, k1.z, k1.w, k2.x, k2.y, k2.z, k2.w}, 4);
  EXPECT_EQ(eval(r, 0.3, true), q4(k1));
  EXPECT_EQ(eval(r, 0.7, true), q4(k2));
  // ... and normalised when it is not (quantised keys, callers' own samplers).
  Sampler long_keys = linear({0.0, 0.5, 1.0}, {0, 0, 0, 2, 0, 0, 3, 0, 0, 0, 0, 1}, 4);
  expect_values(eval(long_keys, 0.5, true), {0, 0, 1, 0}, kTight);
}

TEST(Evaluate, WithAHintGivesTheSameValuesAsWithout) {
  const unsigned seed = 7u;
  std::mt19937 rng(seed);
  Sampler s = cubic_keys_of_known_polynomial({0.0, 0.1, 0.5, 0.6, 1.2, 2.0, 2.1, 3.0});
  std::uniform_real_distribution<double> when(-0.5, 3.5);
  std::size_t hint = 0;
  for (int i = 0; i < 1000; ++i) {
    const double t = when(rng);
    std::vector<double> with(3), without(3);
    evaluate(s, false, t, with, &hint);
    evaluate(s, false, t, without);
    ASSERT_EQ(with, without) << "seed " << seed << " t=" << t;
    ASSERT_EQ(hint, brute_force_key(s.times, t)) << "seed " << seed << " t=" << t;
  }
}

}  // namespace
}  // namespace skelpipe
