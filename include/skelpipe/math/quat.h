// Quaternion storage and the few operations that are natural on it. Conventions (Hamilton,
// active, (x, y, z, w) order, q ~ -q): math/conventions.h. For rotation math (exp/log,
// composition with a guaranteed unit norm) use So3 (so3.h); Quat is what files and channels hold.
#pragma once

#include <cmath>

#include <glm/geometric.hpp>

#include "skelpipe/error.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

// q = w + x i + y j + z k, stored in glTF order (x, y, z, w). Default: identity.
struct Quat {
  double x = 0, y = 0, z = 0, w = 1;

  // The only 4-number factory: the argument order is the storage order, (x, y, z, w).
  static Quat xyzw(double x, double y, double z, double w);
  static Quat identity();

  double norm() const;      // sqrt(x^2 + y^2 + z^2 + w^2), without overflow/underflow
  Quat normalized() const;  // q / |q|; precondition |q| > 0 (asserted)
  Quat conjugate() const;   // (-x, -y, -z, w): the inverse of a unit quaternion
  Quat operator-() const;   // (-x, -y, -z, -w): the same rotation
};

// Euclidean dot product of the 4-vectors. For unit quaternions
// |dot(a, b)| = cos(angle(a^-1 b) / 2).
double dot(const Quat& a, const Quat& b);

// Hamilton product (KINEMATICS.md): (w1 w2 - v1.v2, w1 v2 + w2 v1 + v1 x v2).
// As rotations, a * b applies b first, then a.
Quat operator*(const Quat& a, const Quat& b);

// Exact (component-wise) equality; use same_rotation() to compare rotations.
bool operator==(const Quat& a, const Quat& b);

// Rotates v by q: q v q*. Precondition: q unit (not checked: a non-unit q gives no rotation).
Vec3 rotate(const Quat& q, const Vec3& v);

// True when a and b are the same rotation up to sign: min(|a - b|, |a + b|) <= tol, the
// 4-vector distance. For unit quaternions that distance is 2 sin(phi / 4) ~ phi / 2, where phi
// is the angle of the rotation a^-1 b, so tol = 1e-9 accepts rotations ~2e-9 rad apart.
bool same_rotation(const Quat& a, const Quat& b, double tol);

// The representative of {q, -q} with w > 0; when w == 0, the first non-zero of x, y, z is
// made positive (so a 180-degree rotation has a deterministic sign). Signed zeros are kept.
Quat canonical(const Quat& q);

// Rotation matrix of q. Precondition: q unit; a non-zero non-unit q is treated as q / |q|
// (the formula divides by |q|^2), so a slightly denormalised file quaternion still gives an
// orthonormal matrix.
Mat3 to_matrix(const Quat& q);

// Unit quaternion (canonical sign, w >= 0) of a rotation matrix, by Shepperd's method
// (S. W. Shepperd, "Quaternion from rotation matrix", J. Guidance and Control 1(3), 1978):
// pick the largest of w^2, x^2, y^2, z^2 from the trace and the diagonal, so the divisor is never
// small. Near 180 degrees this takes the axis from the symmetric part of R and the sign from
// the skew part, as KINEMATICS.md asks for the log map.
// Precondition: r orthonormal with det +1. A near-orthonormal r gives a nearby rotation; for a
// matrix from a file, call nearest_rotation() (so3.h) or So3::from_matrix() instead.
Quat quat_from_matrix(const Mat3& r);

// The small operations above are defined here, inline: they sit in every per-key and per-frame
// loop (sampling, the twists, IK), where a call per product or rotation cost a tenth of the time.

inline Quat Quat::xyzw(double x_, double y_, double z_, double w_) {
  Quat q;
  q.x = x_;
  q.y = y_;
  q.z = z_;
  q.w = w_;
  return q;
}

inline Quat Quat::identity() { return Quat{}; }

// norm() sits on the sampling hot path (three calls per slerp) and hypot is several times slower
// than a square root, so the sum of squares is used whenever it cannot have under- or overflowed;
// only extreme magnitudes take the careful path.
inline double Quat::norm() const {
  const double n2 = x * x + y * y + z * z + w * w;
  if (n2 > 1e-290 && n2 < 1e290) return std::sqrt(n2);
  return std::hypot(std::hypot(x, y), std::hypot(z, w));
}

inline Quat Quat::normalized() const {
  const double n = norm();
  SKELPIPE_ASSERT(n > 0, "Quat::normalized: zero quaternion");
  return xyzw(x / n, y / n, z / n, w / n);
}

inline Quat Quat::conjugate() const { return xyzw(-x, -y, -z, w); }

inline Quat Quat::operator-() const { return xyzw(-x, -y, -z, -w); }

inline double dot(const Quat& a, const Quat& b) { return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w; }

inline Quat operator*(const Quat& a, const Quat& b) {
  return Quat::xyzw(a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                    a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                    a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
                    a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z);
}

inline bool operator==(const Quat& a, const Quat& b) {
  return a.x == b.x && a.y == b.y && a.z == b.z && a.w == b.w;
}

inline Vec3 rotate(const Quat& q, const Vec3& v) {
  // q v q* expanded for unit q = (u, w): v + 2w (u x v) + 2 u x (u x v). 15 multiplies fewer
  // than two Hamilton products, and no temporary quaternion.
  const Vec3 u(q.x, q.y, q.z);
  const Vec3 t = 2.0 * glm::cross(u, v);
  return v + q.w * t + glm::cross(u, t);
}

}  // namespace skelpipe
