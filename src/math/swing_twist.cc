#include "skelpipe/math/swing_twist.h"

#include <cmath>

#include <glm/geometric.hpp>

#include "skelpipe/error.h"

namespace skelpipe {

SwingTwist swing_twist(const So3& r, const Vec3& axis) {
  const double len = glm::length(axis);
  SKELPIPE_ASSERT(len > 0, "swing_twist: the axis has no direction");
  const Vec3 a = axis / len;
  // The quaternion's sign does not matter: -q projects onto -twist, and swing = q twist^-1 is then
  // the same rotation.
  const Quat& q = r.quat();
  const double along = q.x * a.x + q.y * a.y + q.z * a.z;
  const double norm = std::hypot(along, q.w);
  SwingTwist out;
  // Below this the projection's direction is rounding noise: |q| = 1, so norm is
  // |cos(half the swing angle)|, 0 only for a half turn about a perpendicular axis.
  constexpr double kDegenerateBelow = 1e-12;
  if (norm < kDegenerateBelow) {
    out.swing = r;
    out.degenerate = true;
    return out;
  }
  double tw = q.w / norm, tv = along / norm;
  if (tw < 0 || (tw == 0 && tv < 0)) {  // the twist's canonical sign: its angle in (-pi, pi]
    tw = -tw;
    tv = -tv;
  }
  out.twist = So3::from_quat(Quat::xyzw(tv * a.x, tv * a.y, tv * a.z, tw));
  out.twist_angle = 2.0 * std::atan2(tv, tw);
  out.swing = r * out.twist.inverse();
  return out;
}

}  // namespace skelpipe
