// Quaternion interpolation for glTF LINEAR rotation channels (glTF 2.0 spec, Appendix C:
// "Interpolation"). Conventions: math/conventions.h.
#pragma once

#include "skelpipe/math/quat.h"

namespace skelpipe {

// Spherical linear interpolation a (t = 0) -> b (t = 1) along the shortest arc: when
// dot(a, b) < 0, -b is used, so the rotation turns by at most 180 degrees. The angular speed is
// constant in t. t outside [0, 1] extrapolates along the same great circle. The result is unit.
// Precondition: a and b unit (not checked; the output is normalised regardless).
// Below kSlerpNlerpBelow it uses nlerp (no division by sin of a tiny angle; exact at a == b).
Quat slerp(const Quat& a, const Quat& b, double t);

// Normalised linear interpolation, shortest arc (as slerp), result unit. Same endpoints and path
// as slerp but not constant speed: the angle error against slerp is at most
// ~ Omega^3 / 62, Omega being the angle between a and b on S^3 (half the rotation angle).
Quat nlerp(const Quat& a, const Quat& b, double t);

// Angle on S^3 (radians, half the rotation angle between a and b) below which slerp() is
// computed as nlerp(). The two differ in angle by Omega^3 t (1 - t)(1 - 2t) / 6, at most
// 0.016 Omega^3: 1.6e-17 rad at Omega = 1e-5, below double rounding of a unit quaternion
// (1.1e-16). So the switch is invisible, and slerp's sin(t Omega) / sin(Omega) is never
// evaluated where Omega underflows or sin(Omega) = 0.
inline constexpr double kSlerpNlerpBelow = 1e-5;

}  // namespace skelpipe
