#include "skelpipe/math/eigen.h"

namespace skelpipe {

Mat6 adjoint_matrix(const Se3& g) {
  const Eigen::Matrix3d r = to_eigen(g.rotation.matrix());
  Mat6 out;
  out.topLeftCorner<3, 3>() = r;
  out.topRightCorner<3, 3>() = to_eigen(hat(g.translation)) * r;
  out.bottomLeftCorner<3, 3>().setZero();
  out.bottomRightCorner<3, 3>() = r;
  return out;
}

Mat6 ad(const Twist& xi) {
  const Eigen::Matrix3d w = to_eigen(hat(xi.w));
  Mat6 out;
  out.topLeftCorner<3, 3>() = w;
  out.topRightCorner<3, 3>() = to_eigen(hat(xi.v));
  out.bottomLeftCorner<3, 3>().setZero();
  out.bottomRightCorner<3, 3>() = w;
  return out;
}

}  // namespace skelpipe
