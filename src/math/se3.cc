#include "skelpipe/math/se3.h"

#include <cmath>

#include "skelpipe/error.h"

namespace skelpipe {

Twist operator+(const Twist& a, const Twist& b) { return {a.v + b.v, a.w + b.w}; }
Twist operator-(const Twist& a, const Twist& b) { return {a.v - b.v, a.w - b.w}; }
Twist operator-(const Twist& a) { return {-a.v, -a.w}; }
Twist operator*(double s, const Twist& xi) { return {s * xi.v, s * xi.w}; }
Twist operator*(const Twist& xi, double s) { return {s * xi.v, s * xi.w}; }

Mat4 hat(const Twist& xi) {
  const Mat3 w = hat(xi.w);
  Mat4 m(0.0);  // m[column][row]
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m[c][r] = w[c][r];
  m[3][0] = xi.v.x;
  m[3][1] = xi.v.y;
  m[3][2] = xi.v.z;
  return m;
}

Twist vee_twist(const Mat4& m) {
  const Mat3 upper(m);  // glm: upper-left 3x3
  return {Vec3(m[3][0], m[3][1], m[3][2]), vee(upper)};
}

Twist revolute_twist(const Vec3& omega, const Vec3& q) { return {-glm::cross(omega, q), omega}; }

Se3 Se3::identity() { return Se3(); }

Se3 Se3::exp(const Twist& xi) {
  // V = J_l(w), applied with cross products.
  const auto [c1, c2] = so3_left_jacobian_coefficients(std::hypot(xi.w.x, xi.w.y, xi.w.z));
  const Vec3 wv = glm::cross(xi.w, xi.v);
  const Vec3 p = xi.v + c1 * wv + c2 * glm::cross(xi.w, wv);
  return Se3(So3::exp(xi.w), p);
}

Se3 Se3::exp(const Twist& unit_axis_xi, double theta) {
  const Vec3& w = unit_axis_xi.w;
  const Vec3& v = unit_axis_xi.v;
  const double n = std::hypot(w.x, w.y, w.z);
  if (n == 0) return Se3(So3(), v * theta);  // prismatic: [[I, v theta], [0, 1]]
  SKELPIPE_ASSERT(std::abs(n - 1.0) <= 1e-6, "Se3::exp(xi, theta): |w| must be 1 or 0");
  const So3 r = So3::exp(w * theta);
  // (I - R)(w x v) + w w^T v theta  (KINEMATICS.md; Murray, Li, Sastry 1994, chapter 2)
  const Vec3 wxv = glm::cross(w, v);
  const Vec3 p = (wxv - r * wxv) + w * (glm::dot(w, v) * theta);
  return Se3(r, p);
}

std::optional<ScaledSe3> split_scale(const Mat4& m, double tolerance) {
  const auto trs = decompose_trs(m, tolerance);
  if (!trs) return std::nullopt;
  return ScaledSe3{Se3(So3::from_quat(trs->rotation), trs->translation), trs->scale};
}

std::optional<Se3> Se3::from_rigid_matrix(const Mat4& m, double tolerance) {
  const auto split = split_scale(m, tolerance);
  if (!split) return std::nullopt;
  for (int i = 0; i < 3; ++i)
    if (std::abs(split->scale[i] - 1.0) > tolerance) return std::nullopt;  // a mirror too
  return split->motion;
}

Twist Se3::log() const { return log(rotation.log()); }

Twist Se3::log(const Vec3& w) const {
  // V^-1 = J_l(w)^-1, applied with cross products; |w| <= pi. glm::length, not hypot (several
  // times slower): a |w| small enough to underflow its square takes the coefficient's series.
  const double c = so3_left_jacobian_inverse_coefficient(glm::length(w));
  const Vec3 wp = glm::cross(w, translation);
  return {translation - 0.5 * wp + c * glm::cross(w, wp), w};
}

Mat4 Se3::matrix() const {
  const Mat3 r = rotation.matrix();
  Mat4 m(1.0);
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) m[col][row] = r[col][row];
  m[3][0] = translation.x;
  m[3][1] = translation.y;
  m[3][2] = translation.z;
  return m;
}

Se3 Se3::inverse() const {
  const So3 r_inv = rotation.inverse();
  return Se3(r_inv, -(r_inv * translation));
}

Se3 Se3::operator*(const Se3& rhs) const {
  return Se3(rotation * rhs.rotation, rotation * rhs.translation + translation);
}

Vec3 Se3::operator*(const Vec3& point) const { return rotation * point + translation; }

Twist Se3::adjoint(const Twist& xi) const {
  const Vec3 rw = rotation * xi.w;
  return {rotation * xi.v + glm::cross(translation, rw), rw};
}

}  // namespace skelpipe
