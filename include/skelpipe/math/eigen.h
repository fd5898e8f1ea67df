// Where GLM meets Eigen. GLM is the fixed-size type of the whole code base (Vec3, Mat3, Mat4, as
// glTF has them); Eigen holds what GLM cannot: 6-vectors and 6x6 matrices of twists and adjoints,
// and the dense Jacobians and normal equations of chains. Every conversion between the two is
// here, so that no other file copies matrices element by element.
//
// Layout: both are column-major; GLM indexes m[column][row], Eigen m(row, column). A twist as an
// Eigen vector is (v, w), linear part first, as the Twist struct (math/conventions.h).
#pragma once

#include <Eigen/Core>

#include "skelpipe/math/se3.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

inline Eigen::Vector3d to_eigen(const Vec3& v) { return {v.x, v.y, v.z}; }
inline Vec3 to_glm(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

inline Eigen::Matrix3d to_eigen(const Mat3& m) {
  Eigen::Matrix3d out;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) out(r, c) = m[c][r];
  return out;
}
inline Mat3 to_glm(const Eigen::Matrix3d& m) {
  Mat3 out;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) out[c][r] = m(r, c);
  return out;
}

inline Eigen::Matrix4d to_eigen(const Mat4& m) {
  Eigen::Matrix4d out;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out(r, c) = m[c][r];
  return out;
}

inline Vector6 to_eigen(const Twist& xi) {
  Vector6 out;
  out << xi.v.x, xi.v.y, xi.v.z, xi.w.x, xi.w.y, xi.w.z;
  return out;
}
// Any 6-element column expression (a Vector6, a Jacobian column, a segment of a solution).
template <typename Derived>
Twist to_twist(const Eigen::MatrixBase<Derived>& x) {
  static_assert(Derived::RowsAtCompileTime == 6 || Derived::RowsAtCompileTime == Eigen::Dynamic);
  return {Vec3(x(0), x(1), x(2)), Vec3(x(3), x(4), x(5))};
}

// Ad_g = [[R, hat(t) R], [0, R]] acting on (v, w): Ad_g * to_eigen(xi) == to_eigen(g.adjoint(xi)).
// hat(Ad_g xi) = g hat(xi) g^-1; Ad_{g h} = Ad_g Ad_h; Ad_{g^-1} = (Ad_g)^-1.
Mat6 adjoint_matrix(const Se3& g);
// ad_xi = [[hat(w), hat(v)], [0, hat(w)]]: the Lie bracket, ad_xi eta = [xi, eta] (the derivative
// of Ad_{exp(s xi)} at s = 0).
Mat6 ad(const Twist& xi);

}  // namespace skelpipe
