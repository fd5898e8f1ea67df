#include "skelpipe/math/so3.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/matrix.hpp>

#include "skelpipe/error.h"
#include "skelpipe/math/approx.h"

namespace skelpipe {

Mat3 hat(const Vec3& w) {
  Mat3 m(0.0);  // m[column][row]
  m[1][0] = -w.z;
  m[2][0] = w.y;
  m[0][1] = w.z;
  m[2][1] = -w.x;
  m[0][2] = -w.y;
  m[1][2] = w.x;
  return m;
}

Vec3 vee(const Mat3& m) {
  return Vec3(0.5 * (m[1][2] - m[2][1]), 0.5 * (m[2][0] - m[0][2]), 0.5 * (m[0][1] - m[1][0]));
}

So3 So3::identity() { return So3(); }

So3 So3::exp(const Vec3& rotvec) {
  const double theta = std::hypot(rotvec.x, rotvec.y, rotvec.z);
  double k;  // sin(theta/2) / theta
  double c;  // cos(theta/2)
  if (theta < kExpSeriesBelow) {
    // Taylor series (Grassia 1998, section 3): no 0/0 at the identity, and smooth through it.
    const double t2 = theta * theta;
    k = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
    c = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
  } else {
    k = std::sin(0.5 * theta) / theta;
    c = std::cos(0.5 * theta);
  }
  return So3(Quat::xyzw(k * rotvec.x, k * rotvec.y, k * rotvec.z, c).normalized());
}

So3 So3::from_angle_axis(double angle, const Vec3& unit_axis) {
  const double n = std::hypot(unit_axis.x, unit_axis.y, unit_axis.z);
  SKELPIPE_ASSERT(std::abs(n - 1.0) <= kUnitNormTolerance, "So3::from_angle_axis: axis not unit");
  const double s = std::sin(0.5 * angle) / n;
  return So3(Quat::xyzw(s * unit_axis.x, s * unit_axis.y, s * unit_axis.z, std::cos(0.5 * angle))
                 .normalized());
}

So3 So3::from_quat(const Quat& q) {
  SKELPIPE_ASSERT(std::abs(q.norm() - 1.0) <= kUnitNormTolerance,
                  "So3::from_quat: quaternion is not unit (normalise file data first)");
  return So3(q.normalized());
}

So3 So3::from_matrix(const Mat3& r) {
  SKELPIPE_ASSERT(glm::determinant(r) > 0, "So3::from_matrix: det <= 0 is not a rotation");
  // Shepperd is exact for an orthonormal matrix; re-orthonormalise only when needed, since the
  // polar iteration costs a few 3x3 inverses.
  constexpr double kAlreadyOrthonormal = 1e-12;
  if (orthonormality_error(r) <= kAlreadyOrthonormal) return So3(quat_from_matrix(r));
  const std::optional<Mat3> nearest = nearest_rotation(r);
  SKELPIPE_ASSERT(nearest.has_value(), "So3::from_matrix: matrix has no nearest rotation");
  return So3(quat_from_matrix(nearest ? *nearest : r));
}

Vec3 So3::log() const {
  const Quat q = q_.w < 0 ? -q_ : q_;
  // s = sin(theta/2). The squares underflow only for angles below ~1e-145 rad: there hypot
  // (several times slower than the square root) keeps s exact.
  const double s_sq = q.x * q.x + q.y * q.y + q.z * q.z;
  const double s = s_sq > 1e-280 ? std::sqrt(s_sq) : std::hypot(q.x, q.y, q.z);
  if (s == 0) return Vec3(0.0);
  // theta = 2 atan2(s, w) is well conditioned for every angle, including pi (w -> 0). And
  // atan2(s, w) / s keeps full relative precision as s -> 0, since atan2 of a tiny argument is
  // exact to rounding: no series is needed, only the s == 0 branch above.
  const double factor = 2.0 * std::atan2(s, q.w) / s;
  return Vec3(factor * q.x, factor * q.y, factor * q.z);
}

Mat3 So3::matrix() const { return to_matrix(q_); }




double So3::angle() const { return 2.0 * std::atan2(std::hypot(q_.x, q_.y, q_.z), std::abs(q_.w)); }

bool same_rotation(const So3& a, const So3& b, double tol) {
  return same_rotation(a.quat(), b.quat(), tol);
}

AngleAxis angle_axis(const So3& r) {
  const Quat q = canonical(r.quat());
  const double s = std::hypot(q.x, q.y, q.z);
  if (s == 0) return {0.0, Vec3(1.0, 0.0, 0.0)};  // identity: axis by convention
  return {2.0 * std::atan2(s, q.w), Vec3(q.x / s, q.y / s, q.z / s)};
}

double orthonormality_error(const Mat3& m) {
  const Mat3 g = glm::transpose(m) * m;
  double e = 0;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) e = std::max(e, std::abs(g[c][r] - (c == r ? 1.0 : 0.0)));
  return e;
}

static double frobenius(const Mat3& m) {
  double s = 0;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) s += m[c][r] * m[c][r];
  return std::sqrt(s);
}

std::optional<Mat3> nearest_rotation(const Mat3& m) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (!std::isfinite(m[c][r])) return std::nullopt;
  // det <= 0: a reflection (or singular); a tiny det relative to the scale: so close to singular
  // that the rotation it "means" is not determined by the data.
  const double fro = frobenius(m);
  const double det = glm::determinant(m);
  constexpr double kSingularRelativeDet = 1e-12;
  if (!(det > kSingularRelativeDet * fro * fro * fro)) return std::nullopt;

  // Scaled Newton iteration for the polar factor (Higham 1986, section 3). Converges
  // quadratically; the scaling makes far-from-orthogonal inputs (e.g. 2 R) converge in a few
  // steps too. Scaling is dropped once close, where it only adds rounding.
  Mat3 x = m;
  constexpr int kMaxIterations = 100;
  constexpr double kConverged = 1e-15;
  for (int i = 0; i < kMaxIterations; ++i) {
    const Mat3 x_inv_t = glm::transpose(glm::inverse(x));
    const double fx = frobenius(x);
    double g = std::sqrt(frobenius(x_inv_t) / fx);
    if (std::abs(g - 1.0) < 1e-3) g = 1.0;
    const Mat3 next = 0.5 * (g * x + (1.0 / g) * x_inv_t);
    const double delta = frobenius(next - x);
    x = next;
    if (delta <= kConverged * fx) break;
  }
  // Round trip through the quaternion: the result is orthonormal to rounding.
  return to_matrix(quat_from_matrix(x));
}

LeftJacobianCoefficients so3_left_jacobian_coefficients(double t) {
  if (t < kJacobianSeriesBelow) {
    const double t2 = t * t;
    return {0.5 - t2 / 24.0 + t2 * t2 / 720.0 - t2 * t2 * t2 / 40320.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0};
  }
  const double h = std::sin(0.5 * t) / t;
  return {2.0 * h * h,  // 2 sin^2(t/2) / t^2: no cancellation in 1 - cos t
          (t - std::sin(t)) / (t * t * t)};
}

double so3_left_jacobian_inverse_coefficient(double t) {
  if (t < kJacobianSeriesBelow) {
    const double t2 = t * t;
    return 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0;
  }
  const double h = 0.5 * t;
  SKELPIPE_ASSERT(std::sin(h) != 0, "J_l(r)^-1: singular at |r| = 2 pi k");
  return (1.0 - h * std::cos(h) / std::sin(h)) / (t * t);  // sin(h) != 0 unless t = 2 pi k
}

Mat3 so3_left_jacobian(const Vec3& r) {
  const auto [a, b] = so3_left_jacobian_coefficients(std::hypot(r.x, r.y, r.z));
  const Mat3 k = hat(r);
  return Mat3(1.0) + a * k + b * (k * k);
}

Mat3 so3_left_jacobian_inverse(const Vec3& r) {
  const double c = so3_left_jacobian_inverse_coefficient(std::hypot(r.x, r.y, r.z));
  const Mat3 k = hat(r);
  return Mat3(1.0) - 0.5 * k + c * (k * k);
}

Mat3 so3_right_jacobian(const Vec3& r) { return so3_left_jacobian(-r); }
Mat3 so3_right_jacobian_inverse(const Vec3& r) { return so3_left_jacobian_inverse(-r); }

So3 rotation_between(const Vec3& from, const Vec3& to) {
  const Vec3 a = glm::normalize(from), b = glm::normalize(to);
  const double c = glm::dot(a, b);
  if (c < -1 + 1e-12) {
    // Opposite: half a turn about the axis perpendicular to a nearest the least aligned world axis.
    Vec3 least{0.0};
    const Vec3 m = glm::abs(a);
    least[m.x <= m.y && m.x <= m.z ? 0 : m.y <= m.z ? 1 : 2] = 1;
    return So3::from_angle_axis(std::numbers::pi, glm::normalize(glm::cross(a, least)));
  }
  // q = (1 + c, a x b), normalised: the half-angle quaternion of the turn (|a x b| = sin t,
  // 1 + c = 2 cos^2(t/2)), without an angle or a division by sin t.
  const Vec3 v = glm::cross(a, b);
  return So3::from_quat(Quat::xyzw(v.x, v.y, v.z, 1 + c).normalized());
}

}  // namespace skelpipe
