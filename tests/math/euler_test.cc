#include "skelpipe/math/euler.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

using samples::kPi;

// Matrices written row by row, as on paper.
Mat3 rows(const Vec3& r0, const Vec3& r1, const Vec3& r2) {
  return glm::transpose(Mat3(r0, r1, r2));  // glm's constructor takes columns
}

// Elementary active rotations, written out (not through the library).
Mat3 rx(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return rows(Vec3(1, 0, 0), Vec3(0, c, -s), Vec3(0, s, c));
}
Mat3 ry(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return rows(Vec3(c, 0, s), Vec3(0, 1, 0), Vec3(-s, 0, c));
}
Mat3 rz(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return rows(Vec3(c, -s, 0), Vec3(s, c, 0), Vec3(0, 0, 1));
}
Mat3 elementary(int axis, double a) { return axis == 0 ? rx(a) : axis == 1 ? ry(a) : rz(a); }

// 90 degrees about each axis, by hand: Rx90 maps y -> z, Ry90 maps z -> x, Rz90 maps x -> y.
const Mat3 kRx90 = rows(Vec3(1, 0, 0), Vec3(0, 0, -1), Vec3(0, 1, 0));
const Mat3 kRy90 = rows(Vec3(0, 0, 1), Vec3(0, 1, 0), Vec3(-1, 0, 0));
const Mat3 kRz90 = rows(Vec3(0, -1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1));

const EulerSequence& seq_named(std::string_view name) {
  for (const EulerSequence& s : EulerSequence::all())
    if (s.name() == name) return s;
  throw std::invalid_argument(std::string(name));
}

// a - b folded into (-pi, pi]: angles are compared on the circle.
double angle_diff(double a, double b) { return std::remainder(a - b, 2 * kPi); }

// The middle angle(s) at which `seq` locks.
std::vector<double> lock_values(const EulerSequence& seq) {
  return seq.proper() ? std::vector<double>{0.0, kPi} : std::vector<double>{kPi / 2, -kPi / 2};
}

TEST(EulerSequence, ParsesEveryNameThatAllListsAndPrintsItBack) {
  for (const EulerSequence& seq : EulerSequence::all()) {
    SCOPED_TRACE(seq.name());
    const std::optional<EulerSequence> parsed = EulerSequence::parse(seq.name());
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(*parsed, seq);
  }
}

TEST(EulerSequence, UpperCaseIsIntrinsicAndLowerCaseExtrinsic) {
  const auto upper = EulerSequence::parse("XYZ");
  ASSERT_TRUE(upper.has_value());
  EXPECT_TRUE(upper->intrinsic);
  EXPECT_EQ(upper->axes, (std::array<int, 3>{0, 1, 2}));
  const auto lower = EulerSequence::parse("zxz");
  ASSERT_TRUE(lower.has_value());
  EXPECT_FALSE(lower->intrinsic);
  EXPECT_EQ(lower->axes, (std::array<int, 3>{2, 0, 2}));
  EXPECT_EQ(lower->name(), "zxz");
}

TEST(EulerSequence, RejectsMalformedNames) {
  for (const char* bad : {"", "X", "XY", "XYZX", "XXY", "XYY", "xxy", "XyZ", "xYZ", "ABC", "xyw",
                          "X Y", "123"}) {
    SCOPED_TRACE(bad);
    EXPECT_FALSE(EulerSequence::parse(bad).has_value());
  }
}

TEST(EulerSequence, AllListsTwelveIntrinsicThenTheSameTwelveExtrinsic) {
  const auto& all = EulerSequence::all();
  const char* names[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX",
                         "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"};
  for (std::size_t n = 0; n < 12; ++n) {
    EXPECT_EQ(all[n].name(), names[n]);
    EXPECT_TRUE(all[n].intrinsic);
    EXPECT_FALSE(all[n + 12].intrinsic);
    EXPECT_EQ(all[n + 12].axes, all[n].axes);
    EXPECT_EQ(all[n].proper(), n >= 6);
  }
}

TEST(EulerToSo3, NinetyDegreesInOneSlotIsTheHandWrittenMatrix) {
  const Mat3 by_axis[] = {kRx90, kRy90, kRz90};
  for (const EulerSequence& seq : EulerSequence::all())
    for (int slot = 0; slot < 3; ++slot) {
      SCOPED_TRACE(seq.name() + " slot " + std::to_string(slot));
      Vec3 angles(0.0);
      angles[slot] = kPi / 2;
      EXPECT_MAT3_NEAR(euler_to_so3(seq, angles).matrix(), by_axis[seq.axes[slot]], 1e-15);
    }
}

TEST(EulerToSo3, HandDerivedCompositions) {
  // Intrinsic XYZ (90, 90, 0) = Rx90 Ry90: x -> y, y -> z, z -> x.
  EXPECT_MAT3_NEAR(euler_to_so3(seq_named("XYZ"), Vec3(kPi / 2, kPi / 2, 0)).matrix(),
                   rows(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0)), 1e-15);
  // Extrinsic xyz (90, 90, 0) = Ry90 Rx90: first about fixed x, then fixed y; x -> -z.
  EXPECT_MAT3_NEAR(euler_to_so3(seq_named("xyz"), Vec3(kPi / 2, kPi / 2, 0)).matrix(),
                   rows(Vec3(0, 1, 0), Vec3(0, 0, -1), Vec3(-1, 0, 0)), 1e-15);
  // Intrinsic ZXZ (90, 90, 0) = Rz90 Rx90.
  EXPECT_MAT3_NEAR(euler_to_so3(seq_named("ZXZ"), Vec3(kPi / 2, kPi / 2, 0)).matrix(),
                   rows(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0)), 1e-15);
  // Extrinsic zyx (90, 0, 90) = Rx90 Rz90: x -> y -> z.
  EXPECT_VEC3_NEAR(euler_to_so3(seq_named("zyx"), Vec3(kPi / 2, 0, kPi / 2)) * Vec3(1, 0, 0),
                   Vec3(0, 0, 1), 1e-15);
}

TEST(EulerToSo3, GeneralTripleMatchesExplicitElementaryProducts) {
  const Vec3 triples[] = {Vec3(0.3, -0.7, 1.1), Vec3(-2.9, 1.4, 0.05), Vec3(3.0, 2.5, -3.1)};
  for (const Vec3& a : triples)
    for (const EulerSequence& seq : EulerSequence::all()) {
      SCOPED_TRACE(seq.name() + " " + test::describe(a));
      const Mat3 m0 = elementary(seq.axes[0], a[0]);
      const Mat3 m1 = elementary(seq.axes[1], a[1]);
      const Mat3 m2 = elementary(seq.axes[2], a[2]);
      // Intrinsic: R = R0 R1 R2. Extrinsic: the first rotation is about the fixed axes, so it is
      // applied first, i.e. rightmost: R = R2 R1 R0.
      const Mat3 expected = seq.intrinsic ? m0 * m1 * m2 : m2 * m1 * m0;
      EXPECT_MAT3_NEAR(euler_to_so3(seq, a).matrix(), expected, 2e-15);
    }
}

TEST(EulerToSo3, IntrinsicEqualsExtrinsicWithReversedAxesAndAngles) {
  const Vec3 a(0.3, -0.7, 1.1);
  for (std::size_t n = 0; n < 12; ++n) {
    const EulerSequence& intrinsic = EulerSequence::all()[n];
    const EulerSequence reversed{{intrinsic.axes[2], intrinsic.axes[1], intrinsic.axes[0]}, false};
    SCOPED_TRACE(intrinsic.name() + " vs " + reversed.name());
    EXPECT_ROT_NEAR(euler_to_so3(intrinsic, a), euler_to_so3(reversed, Vec3(a.z, a.y, a.x)), 1e-15);
  }
}

TEST(So3ToEuler, RebuildsEveryRotationWithinTheDocumentedRanges) {
  for (const auto& [label, r] : samples::rotations())
    for (const EulerSequence& seq : EulerSequence::all()) {
      SCOPED_TRACE(label + ", " + seq.name());
      const EulerDecomposition d = so3_to_euler(seq, r);
      EXPECT_ROT_NEAR(euler_to_so3(seq, d.angles), r, d.gimbal_lock ? 1e-7 : 1e-14);
      EXPECT_GT(d.angles[0], -kPi);
      EXPECT_LE(d.angles[0], kPi);
      EXPECT_GT(d.angles[2], -kPi);
      EXPECT_LE(d.angles[2], kPi);
      if (seq.proper()) {
        EXPECT_GE(d.angles[1], 0.0);
        EXPECT_LE(d.angles[1], kPi);
      } else {
        EXPECT_GE(d.angles[1], -kPi / 2);
        EXPECT_LE(d.angles[1], kPi / 2);
      }
    }
}

TEST(So3ToEuler, RoundTripsAnglesAwayFromGimbalLock) {
  auto g = samples::rng(10);
  std::uniform_real_distribution<double> outer(-kPi, kPi);
  for (const EulerSequence& seq : EulerSequence::all()) {
    const double lo = seq.proper() ? 1e-3 : -kPi / 2 + 1e-3;
    const double hi = seq.proper() ? kPi - 1e-3 : kPi / 2 - 1e-3;
    std::uniform_real_distribution<double> middle(lo, hi);
    for (int i = 0; i < samples::kRandomDraws; ++i) {
      const Vec3 a(outer(g), middle(g), outer(g));
      SCOPED_TRACE(seq.name() + " " + test::describe(a) + " " + samples::random_label("angles", i));
      const EulerDecomposition d = so3_to_euler(seq, euler_to_so3(seq, a));
      EXPECT_FALSE(d.gimbal_lock);
      // Conditioning ~ 1 / sin(distance to lock) = 1e3 at worst.
      EXPECT_NEAR(angle_diff(d.angles[0], a[0]), 0.0, 1e-11);
      EXPECT_NEAR(d.angles[1], a[1], 1e-11);
      EXPECT_NEAR(angle_diff(d.angles[2], a[2]), 0.0, 1e-11);
    }
  }
}

TEST(So3ToEuler, DetectsGimbalLockAndRebuildsTheRotationExactly) {
  auto g = samples::rng(11);
  std::uniform_real_distribution<double> outer(-kPi, kPi);
  for (const EulerSequence& seq : EulerSequence::all())
    for (const double lock : lock_values(seq))
      for (int i = 0; i < 8; ++i) {
        const Vec3 a(outer(g), lock, outer(g));
        SCOPED_TRACE(seq.name() + " " + test::describe(a));
        const So3 r = euler_to_so3(seq, a);
        const EulerDecomposition d = so3_to_euler(seq, r);
        EXPECT_TRUE(d.gimbal_lock);
        EXPECT_EQ(d.angles[2], 0.0);  // the third angle as written, intrinsic or extrinsic
        EXPECT_EQ(d.angles[1], lock);
        EXPECT_ROT_NEAR(euler_to_so3(seq, d.angles), r, 1e-15);
      }
}

TEST(So3ToEuler, IsAccurateNearGimbalLock) {
  // Within the lock tolerance the lock convention applies and the rebuild is off by about the
  // distance to lock; just outside it the decomposition is exact again.
  const double offsets[] = {1e-12, -1e-12, 1e-9, -1e-9, 4e-8, -4e-8, 1e-7, -1e-7,
                            2e-7,  -2e-7,  1e-6, -1e-6, 1e-5, -1e-5};
  for (const EulerSequence& seq : EulerSequence::all())
    for (const double lock : lock_values(seq))
      for (const double off : offsets) {
        const Vec3 a(0.7, lock + off, -0.4);
        SCOPED_TRACE(seq.name() + " middle = lock + " + std::to_string(off));
        const So3 r = euler_to_so3(seq, a);
        const EulerDecomposition d = so3_to_euler(seq, r);
        if (std::abs(off) < 0.5 * kGimbalLockTolerance) {
          EXPECT_TRUE(d.gimbal_lock);
        } else if (std::abs(off) > 2.0 * kGimbalLockTolerance) {
          EXPECT_FALSE(d.gimbal_lock);
        }
        // Quaternion distance ~ half the rotation error, which is at most ~|off| in lock.
        EXPECT_ROT_NEAR(euler_to_so3(seq, d.angles), r,
                        d.gimbal_lock ? std::abs(off) + 1e-15 : 1e-14);
      }
}

TEST(So3ToEuler, LockPutsTheOuterRotationIntoTheFirstAngle) {
  // Rx(a) Ry(90) Rz(c) = Rx(a + c) Ry(90), since Ry(90) Rz(c) Ry(90)^-1 = Rx(c).
  auto decompose = [](std::string_view seq, const Vec3& angles) {
    return so3_to_euler(seq_named(seq), euler_to_so3(seq_named(seq), angles));
  };
  EulerDecomposition d = decompose("XYZ", Vec3(0.3, kPi / 2, 0.4));
  EXPECT_TRUE(d.gimbal_lock);
  EXPECT_VEC3_NEAR(d.angles, Vec3(0.7, kPi / 2, 0.0), 1e-15);
  // Ry(-90) Rz(c) = Rx(-c) Ry(-90).
  d = decompose("XYZ", Vec3(0.3, -kPi / 2, 0.4));
  EXPECT_VEC3_NEAR(d.angles, Vec3(-0.1, -kPi / 2, 0.0), 1e-15);
  // Extrinsic xyz (a, 90, c) = Rz(c) Ry(90) Rx(a) = Rz(c - a) Ry(90): the zeroed angle is still
  // angles[2] (the fixed-z one), so angles[0] = a - c.
  d = decompose("xyz", Vec3(0.3, kPi / 2, 0.4));
  EXPECT_TRUE(d.gimbal_lock);
  EXPECT_VEC3_NEAR(d.angles, Vec3(-0.1, kPi / 2, 0.0), 1e-15);
  // Proper ZXZ at 0: Rz(a) Rz(c) = Rz(a + c).
  d = decompose("ZXZ", Vec3(0.3, 0.0, 0.4));
  EXPECT_TRUE(d.gimbal_lock);
  EXPECT_VEC3_NEAR(d.angles, Vec3(0.7, 0.0, 0.0), 1e-15);
}

TEST(So3ToEuler, IdentityIsAllZeros) {
  for (const EulerSequence& seq : EulerSequence::all()) {
    SCOPED_TRACE(seq.name());
    const EulerDecomposition d = so3_to_euler(seq, So3::identity());
    EXPECT_VEC3_NEAR(d.angles, Vec3(0.0), 0.0);
    EXPECT_EQ(d.gimbal_lock, seq.proper());  // proper sequences lock at middle = 0
  }
}

}  // namespace
}  // namespace skelpipe
