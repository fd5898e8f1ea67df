// SE(3): rigid motions, twists, their exponential and logarithm. Conventions: math/conventions.h;
// formulas: KINEMATICS.md "Twists and rigid motions" (Murray, Li, Sastry, "A Mathematical
// Introduction to Robotic Manipulation", 1994, chapter 2.3).
#pragma once

#include <optional>

#include "skelpipe/math/approx.h"
#include "skelpipe/math/so3.h"
#include "skelpipe/math/transform.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

// A twist xi = (v, w) in R^6: linear part v first, angular part w second (as the lecture and
// Murray-Li-Sastry). Units: w in rad (per unit of the exponent), v in metres.
struct Twist {
  Vec3 v{0.0};
  Vec3 w{0.0};
};
Twist operator+(const Twist& a, const Twist& b);
Twist operator-(const Twist& a, const Twist& b);
Twist operator-(const Twist& a);
Twist operator*(double s, const Twist& xi);
Twist operator*(const Twist& xi, double s);

// hat(xi) = [[hat(w), v], [0, 0]] (4x4, column-major like every Mat4).
Mat4 hat(const Twist& xi);
// Inverse of hat(Twist): w from the skew part of the upper-left 3x3 (see vee(Mat3)), v from the
// last column. The last row is ignored.
Twist vee_twist(const Mat4& m);

// The twist of a revolute joint with unit axis omega through the point q: (-omega x q, omega).
Twist revolute_twist(const Vec3& omega, const Vec3& q);

// A rigid motion p' = rotation * p + translation, i.e. [[R, t], [0, 1]].
class Se3 {
 public:
  So3 rotation;
  Vec3 translation{0.0};

  Se3() = default;  // identity
  Se3(const So3& r, const Vec3& t) : rotation(r), translation(t) {}
  static Se3 identity();

  // exp(hat(xi)) for any xi: [[exp(hat(w)), V v], [0, 1]] with
  // V = I + (1 - cos t)/t^2 hat(w) + (t - sin t)/t^3 hat(w)^2, t = |w|. This is KINEMATICS.md's
  // closed form rewritten for |w| != 1 (substitute omega = w/t, v -> v/t, theta = t); this form
  // never divides v by t, so it stays accurate as t -> 0, where the coefficients switch to
  // their Taylor series below kSeriesBelow (the pure translation w = 0 is the limit, V = I).
  static Se3 exp(const Twist& xi);
  // exp(theta hat(xi)) for a unit-axis twist, KINEMATICS.md's closed form verbatim:
  //   |w| = 1: [[exp(theta hat(w)), (I - exp(theta hat(w))) (w x v) + w w^T v theta], [0, 1]]
  //   w = 0:   [[I, v theta], [0, 1]]  (prismatic)
  // Precondition: |w| = 1 or w = 0 (asserted to 1e-6).
  static Se3 exp(const Twist& unit_axis_xi, double theta);
  // The rigid motion m is, or nullopt when m is not one to `tolerance`: a scale other than 1, a
  // shear, a mirror or a projective last row (decompose_trs() decides; transform.h). Scale is
  // never dropped silently: a matrix with scale goes through split_scale() below, or is refused.
  static std::optional<Se3> from_rigid_matrix(const Mat4& m, double tolerance = kTrsTolerance);

  // Logarithm: the twist xi with exp(xi) == *this and |xi.w| = rotation.angle() in [0, pi];
  // v = V^-1 t with V^-1 = I - hat(w)/2 + (1 - (t/2) cot(t/2))/t^2 hat(w)^2 (series below
  // kSeriesBelow). At t = pi the sign of w is that of So3::log().
  Twist log() const;
  // The same, given w = rotation.log() already (a caller that needs w itself saves the second
  // logarithm).
  Twist log(const Vec3& rotation_log) const;

  Mat4 matrix() const;
  Se3 inverse() const;                      // (R^T, -R^T t)
  Se3 operator*(const Se3& rhs) const;      // applies rhs first
  Vec3 operator*(const Vec3& point) const;  // R p + t (a point, not a direction)

  // Ad_g xi with Ad_g = [[R, hat(t) R], [0, R]] on (v, w): (R v + t x (R w), R w). Maps a twist in
  // the coordinates of this motion's source frame to its target frame:
  // hat(Ad_g xi) = g hat(xi) g^-1. No 6x6 matrix is built.
  Twist adjoint(const Twist& xi) const;

  // Below this rotation angle (radians) exp() and log() use Taylor series for the V
  // coefficients (V = J_l(w), the SO(3) left Jacobian: so3.h).
  static constexpr double kSeriesBelow = kJacobianSeriesBelow;
};

// A matrix of the form T R S as a rigid motion and the scale it applies first:
// m == motion.matrix() * diag(scale.x, scale.y, scale.z, 1). A mirror is a negative scale.x (as
// decompose_trs). nullopt when m is not T R S (shear, zero scale, projective).
struct ScaledSe3 {
  Se3 motion;
  Vec3 scale{1.0};
};
std::optional<ScaledSe3> split_scale(const Mat4& m, double tolerance = kTrsTolerance);

}  // namespace skelpipe
