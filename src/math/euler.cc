#include "skelpipe/math/euler.h"

#include <cmath>
#include <numbers>

namespace skelpipe {

namespace {

constexpr double kPi = std::numbers::pi;

double component(const Quat& q, int axis) { return axis == 0 ? q.x : axis == 1 ? q.y : q.z; }

Quat elementary(int axis, double angle) {
  const double s = std::sin(0.5 * angle);
  return Quat::xyzw(axis == 0 ? s : 0.0, axis == 1 ? s : 0.0, axis == 2 ? s : 0.0,
                    std::cos(0.5 * angle));
}

// 1 + e_axis: the quaternion of a 90-degree rotation about `axis`, times sqrt(2).
Quat elementary_unscaled(int axis) {
  return Quat::xyzw(axis == 0 ? 1.0 : 0.0, axis == 1 ? 1.0 : 0.0, axis == 2 ? 1.0 : 0.0, 1.0);
}

// +1 when (i, j, k) is a cyclic permutation of (0, 1, 2), -1 otherwise. i, j, k distinct.
double permutation_sign(int i, int j, int k) {
  return ((i + 1) % 3 == j && (j + 1) % 3 == k) ? 1.0 : -1.0;
}

// Into (-pi, pi]; the argument is a sum of two atan2 results, so within (-2 pi, 2 pi].
double wrap(double a) {
  if (a > kPi) return a - 2.0 * kPi;
  if (a <= -kPi) return a + 2.0 * kPi;
  return a;
}

struct Angles {
  double first, middle, third;
  bool lock;
};

// Intrinsic (i, j, k): q = q_i(first) q_j(middle) q_k(third). In gimbal lock, the free angle
// that is set to 0 is `third`, or `first` when zero_first (used for extrinsic sequences, whose
// third angle as written is the first one of the reversed intrinsic sequence).
//
// Method (Bernardes and Viollet 2022). A proper sequence (i, j, i), m the remaining axis and
// e = sign of the permutation (i, j, m), has
//   w = cos(b/2) cos((a+c)/2),   q_i = cos(b/2) sin((a+c)/2),
//   q_j = sin(b/2) cos((a-c)/2), e q_m = sin(b/2) sin((a-c)/2),
// so b = 2 atan2(|(q_j, e q_m)|, |(w, q_i)|) in [0, pi], (a+c)/2 = atan2(q_i, w) and
// (a-c)/2 = atan2(e q_m, q_j). A Tait-Bryan sequence (i, j, k) becomes proper: with
// e = sign(i, j, k), Rk(c) = Rj(e 90) Ri(-e c) Rj(-e 90) gives
//   q * q_j(90 deg) = q_i(a) q_j(b + 90 deg) q_i(-e c),
// a proper (i, j, i) sequence with middle b + 90 deg in [0, pi] and m = k.
Angles decompose_intrinsic(int i, int j, int k, const Quat& q_in, bool zero_first) {
  const bool proper = i == k;
  const int m = proper ? 3 - i - j : k;
  const double e = permutation_sign(i, j, m);
  // q_j(90 deg) scaled by sqrt(2), i.e. 1 + e_j: every formula below is a ratio, so the scale
  // drops out and the product stays exact up to one rounding per component.
  const Quat q = proper ? q_in : q_in * elementary_unscaled(j);
  const double a = q.w, b = component(q, i), c = component(q, j), d = e * component(q, m);

  double middle = 2.0 * std::atan2(std::hypot(c, d), std::hypot(a, b));  // [0, pi]
  const double half_sum = std::atan2(b, a);
  const double half_diff = std::atan2(d, c);
  const double third_sign = proper ? 1.0 : -e;  // third = third_sign * c of the proper form

  Angles out{};
  if (middle <= kGimbalLockTolerance || middle >= kPi - kGimbalLockTolerance) {
    // Locked: (c, d) ~ 0 leaves only a + c' = 2 half_sum; (a, b) ~ 0 leaves only
    // a - c' = 2 half_diff (c' the proper form's third angle). The vanishing pair's atan2 is
    // noise, so it is not used.
    const bool at_zero = middle <= kGimbalLockTolerance;
    middle = at_zero ? 0.0 : kPi;
    const double outer = at_zero ? 2.0 * half_sum : 2.0 * half_diff;
    out.lock = true;
    if (zero_first) {
      out.first = 0.0;
      // at zero: c' = outer; at pi: c' = -outer. third = third_sign * c'.
      out.third = wrap(third_sign * (at_zero ? outer : -outer));
    } else {
      out.first = wrap(outer);
      out.third = 0.0;
    }
  } else {
    out.lock = false;
    out.first = wrap(half_sum + half_diff);
    out.third = wrap(third_sign * (half_sum - half_diff));
  }
  out.middle = proper ? middle : middle - 0.5 * kPi;
  return out;
}

}  // namespace

std::optional<EulerSequence> EulerSequence::parse(std::string_view name) {
  if (name.size() != 3) return std::nullopt;
  const bool upper = name[0] >= 'A' && name[0] <= 'Z';
  EulerSequence seq{};
  seq.intrinsic = upper;
  for (std::size_t n = 0; n < 3; ++n) {
    const char base = upper ? 'X' : 'x';
    const int axis = name[n] - base;
    if (axis < 0 || axis > 2) return std::nullopt;  // also rejects mixed case
    seq.axes[n] = axis;
  }
  if (seq.axes[0] == seq.axes[1] || seq.axes[1] == seq.axes[2]) return std::nullopt;
  return seq;
}

std::string EulerSequence::name() const {
  const char base = intrinsic ? 'X' : 'x';
  std::string s(3, ' ');
  for (std::size_t n = 0; n < 3; ++n) s[n] = static_cast<char>(base + axes[n]);
  return s;
}

bool EulerSequence::proper() const { return axes[0] == axes[2]; }

const std::array<EulerSequence, 24>& EulerSequence::all() {
  static const std::array<EulerSequence, 24> sequences = [] {
    constexpr std::array<std::array<int, 3>, 12> kAxes = {{{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                                           {1, 2, 0}, {2, 0, 1}, {2, 1, 0},
                                                           {0, 1, 0}, {0, 2, 0}, {1, 0, 1},
                                                           {1, 2, 1}, {2, 0, 2}, {2, 1, 2}}};
    std::array<EulerSequence, 24> out{};
    for (std::size_t n = 0; n < 12; ++n) {
      out[n] = EulerSequence{kAxes[n], true};
      out[n + 12] = EulerSequence{kAxes[n], false};
    }
    return out;
  }();
  return sequences;
}

So3 euler_to_so3(const EulerSequence& seq, const Vec3& angles_rad) {
  const Quat q0 = elementary(seq.axes[0], angles_rad[0]);
  const Quat q1 = elementary(seq.axes[1], angles_rad[1]);
  const Quat q2 = elementary(seq.axes[2], angles_rad[2]);
  // Intrinsic: R = R0 R1 R2 (each rotation about the already-moved axes). Extrinsic: R0 is
  // applied first about the fixed axes, so it is the rightmost factor: R = R2 R1 R0.
  const Quat q = seq.intrinsic ? q0 * q1 * q2 : q2 * q1 * q0;
  return So3::from_quat(q.normalized());
}

EulerDecomposition so3_to_euler(const EulerSequence& seq, const So3& r) {
  const auto& ax = seq.axes;
  if (seq.intrinsic) {
    const Angles a = decompose_intrinsic(ax[0], ax[1], ax[2], r.quat(), false);
    return {Vec3(a.first, a.middle, a.third), a.lock};
  }
  // Extrinsic (i, j, k) with (a0, a1, a2) is intrinsic (k, j, i) with (a2, a1, a0).
  const Angles a = decompose_intrinsic(ax[2], ax[1], ax[0], r.quat(), true);
  return {Vec3(a.third, a.middle, a.first), a.lock};
}

}  // namespace skelpipe
