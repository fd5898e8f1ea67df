#include "skelpipe/math/slerp.h"

#include <cmath>

namespace skelpipe {

namespace {

struct Arc {
  Quat b;        // b or -b, whichever is in a's hemisphere
  double omega;  // angle between a and b on S^3, in [0, pi/2]
};

Arc shortest_arc(const Quat& a, const Quat& b) {
  Quat bb = dot(a, b) < 0 ? -b : b;
  // 2 atan2(|a - b|, |a + b|) instead of acos(dot): acos loses half the digits near dot = 1,
  // exactly the small-angle case that matters for dense keyframes.
  const Quat d = Quat::xyzw(a.x - bb.x, a.y - bb.y, a.z - bb.z, a.w - bb.w);
  const Quat s = Quat::xyzw(a.x + bb.x, a.y + bb.y, a.z + bb.z, a.w + bb.w);
  return {bb, 2.0 * std::atan2(d.norm(), s.norm())};
}

Quat lerp_normalized(const Quat& a, const Quat& b, double wa, double wb) {
  return Quat::xyzw(wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z,
                    wa * a.w + wb * b.w)
      .normalized();
}

}  // namespace

Quat slerp(const Quat& a, const Quat& b, double t) {
  const Arc arc = shortest_arc(a, b);
  if (arc.omega < kSlerpNlerpBelow) return lerp_normalized(a, arc.b, 1.0 - t, t);
  // slerp(a, b, t) = a (a^-1 b)^t written with sines (Shoemake, "Animating rotation with
  // quaternion curves", SIGGRAPH 1985).
  const double s = std::sin(arc.omega);
  return lerp_normalized(a, arc.b, std::sin((1.0 - t) * arc.omega) / s,
                         std::sin(t * arc.omega) / s);
}

Quat nlerp(const Quat& a, const Quat& b, double t) {
  const Quat bb = dot(a, b) < 0 ? -b : b;
  // After the flip dot(a, bb) >= 0, so |(1 - t) a + t bb| >= 1/sqrt(2) for t in [0, 1].
  return lerp_normalized(a, bb, 1.0 - t, t);
}

}  // namespace skelpipe
