#include "skelpipe/math/quat.h"

#include <algorithm>
#include <cmath>

#include "skelpipe/error.h"

namespace skelpipe {

static double distance4(const Quat& a, const Quat& b, double sign) {
  const double dx = a.x - sign * b.x, dy = a.y - sign * b.y, dz = a.z - sign * b.z,
               dw = a.w - sign * b.w;
  return std::sqrt(dx * dx + dy * dy + dz * dz + dw * dw);
}

bool same_rotation(const Quat& a, const Quat& b, double tol) {
  return std::min(distance4(a, b, 1.0), distance4(a, b, -1.0)) <= tol;
}

Quat canonical(const Quat& q) {
  if (q.w > 0) return q;
  if (q.w < 0) return -q;
  // w == 0 (either signed zero): a 180-degree rotation. Keep w as it is so canonical() of a
  // canonical quaternion returns it bit for bit.
  for (double c : {q.x, q.y, q.z}) {
    if (c > 0) return q;
    if (c < 0) return Quat::xyzw(-q.x, -q.y, -q.z, q.w);
  }
  return q;  // the zero quaternion: not a rotation; returned unchanged
}

Mat3 to_matrix(const Quat& q) {
  const double n2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
  SKELPIPE_ASSERT(n2 > 0, "to_matrix: zero quaternion");
  const double s = 2.0 / n2;
  const double xx = s * q.x * q.x, yy = s * q.y * q.y, zz = s * q.z * q.z;
  const double xy = s * q.x * q.y, xz = s * q.x * q.z, yz = s * q.y * q.z;
  const double wx = s * q.w * q.x, wy = s * q.w * q.y, wz = s * q.w * q.z;
  Mat3 r;  // r[column][row]
  r[0][0] = 1 - (yy + zz);
  r[0][1] = xy + wz;
  r[0][2] = xz - wy;
  r[1][0] = xy - wz;
  r[1][1] = 1 - (xx + zz);
  r[1][2] = yz + wx;
  r[2][0] = xz + wy;
  r[2][1] = yz - wx;
  r[2][2] = 1 - (xx + yy);
  return r;
}

Quat quat_from_matrix(const Mat3& r) {
  // Row/column names as in the math: m_rc = r[c][r].
  const double m00 = r[0][0], m11 = r[1][1], m22 = r[2][2];
  const double m01 = r[1][0], m10 = r[0][1];
  const double m02 = r[2][0], m20 = r[0][2];
  const double m12 = r[2][1], m21 = r[1][2];
  const double trace = m00 + m11 + m22;
  // 4 w^2 = 1 + trace, 4 x^2 = 1 + m00 - m11 - m22, ... Choose the largest (Shepperd 1978).
  Quat q;
  if (trace >= m00 && trace >= m11 && trace >= m22) {
    const double s = 2.0 * std::sqrt(1.0 + trace);  // 4w
    q = Quat::xyzw((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s);
  } else if (m00 >= m11 && m00 >= m22) {
    const double s = 2.0 * std::sqrt(1.0 + m00 - m11 - m22);  // 4x
    q = Quat::xyzw(0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s);
  } else if (m11 >= m22) {
    const double s = 2.0 * std::sqrt(1.0 + m11 - m00 - m22);  // 4y
    q = Quat::xyzw((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s);
  } else {
    const double s = 2.0 * std::sqrt(1.0 + m22 - m00 - m11);  // 4z
    q = Quat::xyzw((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s);
  }
  // The formulas assume R^T R = I exactly; normalising removes the rounding (and, for a slightly
  // non-orthonormal input, projects onto the nearby rotation).
  return canonical(q.normalized());
}

}  // namespace skelpipe
