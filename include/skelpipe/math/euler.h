// Euler angles, for the human-facing edge only (config limits, reports, the `rotation` verb);
// never inside solvers. Conventions: math/conventions.h; KINEMATICS.md "Euler angles".
//
// Notation (the same as scipy.spatial.transform.Rotation):
// - Upper case "XYZ" is intrinsic: rotate about X, then about the moved Y', then about Z''.
//   Intrinsic (i, j, k) with angles (a, b, c) is R = Ri(a) Rj(b) Rk(c).
// - Lower case "xyz" is extrinsic: rotate about the fixed X by a, then fixed Y by b, then fixed
//   Z by c. Extrinsic (i, j, k) with angles (a, b, c) is R = Rk(c) Rj(b) Ri(a), which is
//   intrinsic (k, j, i) with angles (c, b, a): "xyz" (a, b, c) == "ZYX" (c, b, a).
// Ri(a) are active rotations (Rz(90 deg) maps +X to +Y).
//
// Ranges returned by so3_to_euler(): angles[0] and angles[2] in (-pi, pi]; angles[1] in
// [-pi/2, pi/2] for Tait-Bryan sequences (three different axes), [0, pi] for proper Euler
// sequences (first axis == third).
//
// Gimbal lock: Tait-Bryan middle angle at +-pi/2, proper middle angle at 0 or pi (within
// kGimbalLockTolerance). Then only the sum or difference of the outer angles is determined;
// so3_to_euler() sets angles[2] -- the third angle as written, for intrinsic AND extrinsic
// sequences -- to 0, puts the whole outer rotation into angles[0], snaps the middle angle to
// its exact lock value, and sets gimbal_lock = true. The rebuilt rotation then differs from the
// input by at most about kGimbalLockTolerance radians. (scipy also zeroes the third angle.)
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "skelpipe/math/so3.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

struct EulerSequence {
  std::array<int, 3> axes;  // 0 = X, 1 = Y, 2 = Z; axes[0] != axes[1] != axes[2]
  bool intrinsic;           // upper-case notation; false: extrinsic (lower case)

  // "XYZ", "zyx", "ZXZ", ...: three letters from X/Y/Z, all upper or all lower case, no two
  // consecutive letters equal. nullopt for anything else ("XXY", "XyZ", "XY", "ABC").
  static std::optional<EulerSequence> parse(std::string_view name);
  // Inverse of parse: "XYZ" (intrinsic) or "xyz" (extrinsic).
  std::string name() const;
  // Proper Euler (first axis == third, e.g. ZXZ); otherwise Tait-Bryan (e.g. XYZ).
  bool proper() const;
  // All 24: the intrinsic ones first (XYZ XZY YXZ YZX ZXY ZYX XYX XZX YXY YZY ZXZ ZYZ), then the
  // same 12 extrinsic (xyz xzy ... zyz). The order is fixed; reports rely on it.
  static const std::array<EulerSequence, 24>& all();

  friend bool operator==(const EulerSequence&, const EulerSequence&) = default;
};

// The rotation of `angles_rad` (in the order written) applied as `seq` says.
So3 euler_to_so3(const EulerSequence& seq, const Vec3& angles_rad);

struct EulerDecomposition {
  Vec3 angles;       // radians, in the order written, ranges as above
  bool gimbal_lock;  // true: angles[2] == 0 by convention, see above
};
// Angles with euler_to_so3(seq, angles) == r (to rounding; to ~kGimbalLockTolerance in lock).
// Computed from the quaternion (D. Bernardes, G. Viollet, "Quaternion to Euler angles
// conversion: a direct, general and computationally efficient method", PLoS ONE 17(11), 2022):
// every angle comes from atan2 of quaternion components, so it stays accurate at and near lock
// (no asin of a value near 1).
EulerDecomposition so3_to_euler(const EulerSequence& seq, const So3& r);

// The middle angle counts as locked within this many radians of its lock value. At this
// distance the rotation that the lock convention rebuilds is off by at most ~1e-7 rad, below
// any display precision for degrees, while a genuine 1e-6 rad offset is still resolved.
inline constexpr double kGimbalLockTolerance = 1e-7;

}  // namespace skelpipe
