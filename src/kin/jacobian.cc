#include "skelpipe/kin/jacobian.h"

#include <Eigen/Geometry>
#include <glm/geometric.hpp>

#include "skelpipe/math/eigen.h"

namespace skelpipe {
namespace {

// u_k of joint j, as the columns of a 3x3 matrix (header: world axes, or A J_l(r)).
Eigen::Matrix3d ball_axes(const BallJoint& j, BallParametrisation p) {
  if (p == BallParametrisation::increment) return Eigen::Matrix3d::Identity();
  return to_eigen(j.parent_frame.matrix() * so3_left_jacobian(j.rotvec));
}

}  // namespace

void frame_jacobian(const ChainDofs& chain, Eigen::Matrix<double, 6, Eigen::Dynamic>& out) {
  out.resize(6, chain.columns());
  Eigen::Index col = 0;
  if (chain.free_root) {
    out.leftCols<6>().setIdentity();
    col = 6;
  }
  for (const BallJoint& j : chain.joints) {
    const Eigen::Matrix3d u = ball_axes(j, chain.parametrisation);
    const Eigen::Vector3d c = to_eigen(j.centre);
    for (int k = 0; k < 3; ++k, ++col) {
      out.col(col).head<3>() = -u.col(k).cross(c);
      out.col(col).tail<3>() = u.col(k);
    }
  }
}

void point_jacobian(const ChainDofs& chain, const Vec3& point, Eigen::Matrix<double, 3, Eigen::Dynamic>& out) {
  out.resize(3, chain.columns());
  const Eigen::Vector3d p = to_eigen(point);
  Eigen::Index col = 0;
  if (chain.free_root) {
    out.leftCols<3>().setIdentity();
    out.middleCols<3>(3) = -to_eigen(hat(point));
    col = 6;
  }
  for (const BallJoint& j : chain.joints) {
    const Eigen::Matrix3d u = ball_axes(j, chain.parametrisation);
    const Eigen::Vector3d arm = p - to_eigen(j.centre);
    for (int k = 0; k < 3; ++k, ++col) out.col(col) = u.col(k).cross(arm);
  }
}

}  // namespace skelpipe
