// SO(3): rotations, their exponential coordinates and the skew-matrix maps. Conventions:
// math/conventions.h; formulas: KINEMATICS.md "Rotation representations".
#pragma once

#include <optional>

#include "skelpipe/math/quat.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

// The skew-symmetric matrix with hat(w) * p == cross(w, p).
Mat3 hat(const Vec3& w);
// Inverse of hat. Reads the skew-symmetric part, (m - m^T) / 2, so vee(hat(w)) == w exactly and a
// matrix with a symmetric error gives the nearest vector.
Vec3 vee(const Mat3& m);

// A rotation, stored as a unit quaternion (always unit: every factory and product normalises).
class So3 {
 public:
  So3() = default;  // identity
  static So3 identity();

  // Exponential map: the rotation by |rotvec| radians about rotvec / |rotvec| (Rodrigues'
  // formula, KINEMATICS.md), any magnitude. Computed in quaternion form, (sin(t/2) n, cos(t/2));
  // below kExpSeriesBelow the Taylor series of sin(t/2)/t and cos(t/2) replaces the division
  // (F. S. Grassia, "Practical parameterization of rotations using the exponential map",
  // J. Graphics Tools 3(3), 1998, section 3).
  static So3 exp(const Vec3& rotvec);
  // angle radians about unit_axis. Precondition: |unit_axis| = 1 (normalised anyway).
  static So3 from_angle_axis(double angle, const Vec3& unit_axis);
  // Precondition: | |q| - 1 | <= kUnitNormTolerance (asserted); q is normalised.
  static So3 from_quat(const Quat& q);
  // Precondition: det(r) > 0 (asserted). r is re-orthonormalised first when it is not
  // orthonormal to 1e-12 (polar decomposition, nearest_rotation()), then converted by Shepperd.
  static So3 from_matrix(const Mat3& r);

  // Logarithm: the rotation vector r with |r| = angle() in [0, pi]. At exactly pi both +-r are
  // valid; the sign follows canonical() of the quaternion. Accurate near 0 (no cancellation:
  // 2 atan2(|v|, w) / |v|) and near pi (from a matrix, Shepperd already took the axis from the
  // symmetric part of R and the sign from the skew part).
  Vec3 log() const;

  // The stored unit quaternion; its sign is whatever the construction produced. Use
  // canonical(quat()) for a deterministic sign.
  const Quat& quat() const { return q_; }
  Mat3 matrix() const;
  So3 inverse() const;
  So3 operator*(const So3& rhs) const;  // applies rhs first, then *this
  Vec3 operator*(const Vec3& v) const;  // rotates v
  double angle() const;                 // in [0, pi]

  // Below this |rotvec| (radians) exp() uses the Taylor series; the first omitted terms are
  // at most t^6 / 46080 relative, < 1e-28 here.
  static constexpr double kExpSeriesBelow = 1e-4;

 private:
  explicit So3(const Quat& unit_q) : q_(unit_q) {}
  Quat q_;
};

// Same rotation within tol (quaternion distance up to sign; see same_rotation(Quat, ...)).
// Inline: composition and rotation sit in every per-frame loop.
inline So3 So3::inverse() const { return So3(q_.conjugate()); }
inline So3 So3::operator*(const So3& rhs) const {
  // Renormalise so long products (a chain, an integration) never drift off the unit sphere.
  return So3((q_ * rhs.q_).normalized());
}
inline Vec3 So3::operator*(const Vec3& v) const { return rotate(q_, v); }

bool same_rotation(const So3& a, const So3& b, double tol);

// Angle in [0, pi] and unit axis. By convention the identity (angle exactly 0) has axis (1, 0, 0);
// a 180-degree rotation has the axis whose first non-zero component is positive.
struct AngleAxis {
  double angle;
  Vec3 axis;
};
AngleAxis angle_axis(const So3& r);

// The Jacobians of the exponential map (J. Sola, J. Deray, D. Atchuthan, "A micro Lie theory for
// state estimation in robotics", 2018, eq. 143-146; Barfoot, "State Estimation for Robotics",
// 2017, 7.1.5). With t = |r|:
//   J_l(r)    = I + (1 - cos t)/t^2 hat(r) + (t - sin t)/t^3 hat(r)^2
//   J_l(r)^-1 = I - hat(r)/2 + (1 - (t/2) cot(t/2))/t^2 hat(r)^2
//   J_r(r)    = J_l(-r) = J_l(r)^T
// They say how exponential coordinates and rotations move together, to first order in d:
//   exp(r + d) = exp(J_l(r) d) exp(r) = exp(r) exp(J_r(r) d)
// and so the derivative of exponential coordinates: a rotation R = exp(r) turning at spatial
// (world) angular velocity w_s, or body velocity w_b, has dr/dt = J_l(r)^-1 w_s = J_r(r)^-1 w_b.
// J_l is defined for every r; its inverse is singular at t = 2 pi k, k >= 1 (the map from r to R
// folds there: J_l has rank 1), and the closed form holds everywhere else, so the inverses assert
// only that |sin(t / 2)| is not 0. Exponential coordinates made continuous over time
// (kin/exp_coords.h) may pass pi and any multiple of 2 pi; near t = 2 pi k the inverse grows
// without bound, as the coordinates do.
Mat3 so3_left_jacobian(const Vec3& r);
Mat3 so3_left_jacobian_inverse(const Vec3& r);
Mat3 so3_right_jacobian(const Vec3& r);
Mat3 so3_right_jacobian_inverse(const Vec3& r);

// The scalar coefficients above, for callers that apply J_l to a vector with cross products
// (Se3::exp's V = J_l(w) and Se3::log's V^-1 = J_l(w)^-1 are these): J_l = I + a hat + b hat^2,
// J_l^-1 = I - hat/2 + c hat^2. Below kJacobianSeriesBelow they are Taylor series (the direct
// forms lose ~eps/t^2 relative there; the first omitted terms are < 1e-22 relative).
struct LeftJacobianCoefficients {
  double a;  // (1 - cos t) / t^2
  double b;  // (t - sin t) / t^3
};
LeftJacobianCoefficients so3_left_jacobian_coefficients(double t);
double so3_left_jacobian_inverse_coefficient(double t);  // (1 - (t/2) cot(t/2)) / t^2
inline constexpr double kJacobianSeriesBelow = 1e-2;

// max_ij |(m^T m - I)_ij|: 0 for a rotation (or a reflection).
double orthonormality_error(const Mat3& m);

// The rotation nearest to m in the Frobenius norm: the orthogonal factor of the polar
// decomposition m = Q S, by Higham's scaled Newton iteration
// X <- (g X + X^-T / g) / 2, g = sqrt(|X^-1|_F / |X|_F)
// (N. J. Higham, "Computing the polar decomposition -- with applications", SIAM J. Sci. Stat.
// Comput. 7(4), 1986). nullopt when det(m) <= 0 or m is not finite: a reflection or a singular
// matrix has no nearest rotation worth trusting.
std::optional<Mat3> nearest_rotation(const Mat3& m);

// The smallest rotation that turns direction `from` into direction `to` (both non-zero; their
// lengths do not matter): about from x to, by the angle between them. Opposite directions turn
// by pi about an axis perpendicular to `from` (the one nearest the world axis `from` is least
// aligned with).
So3 rotation_between(const Vec3& from, const Vec3& to);

}  // namespace skelpipe
