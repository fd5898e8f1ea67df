// Swing-twist decomposition: a rotation split into a turn about a given axis (the twist) and a
// turn about an axis perpendicular to it (the swing). Joint limits on a bone's roll (a forearm's
// pronation) and on its cone (a shoulder's reach) are stated this way. Conventions:
// math/conventions.h ("Twist" alone always means an se(3) twist; this one is SwingTwist::twist).
#pragma once

#include "skelpipe/math/so3.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

// r == swing * twist: the twist about `axis` is applied first, then the swing, whose axis is
// perpendicular to `axis` (the shortest arc from axis to r * axis). Both are in the frame r is
// expressed in, and `axis` too (for a joint's local rotation: the parent's frame, and the bone
// axis as seen there at rest, e.g. the child's rest translation).
//
// With q = (v, w) and a = axis / |axis|: twist = normalise((v . a) a, w), swing = r twist^-1
// (P. Dobrowolski, "Swing-twist decomposition in Clifford algebra", 2015). twist_angle is the
// signed angle of the twist about +a, in (-pi, pi]. When r turns by exactly pi about an axis
// perpendicular to a, the twist is undefined (the projection is 0): it is then the identity and
// the swing is r (`degenerate` says so).
struct SwingTwist {
  So3 swing;
  So3 twist;
  double twist_angle = 0;
  bool degenerate = false;
};
// Precondition: |axis| > 0 (asserted).
SwingTwist swing_twist(const So3& r, const Vec3& axis);

}  // namespace skelpipe
