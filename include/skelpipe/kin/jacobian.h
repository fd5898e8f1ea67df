// The spatial Jacobian of a kinematic chain, for an effector frame (position and orientation) or
// an effector point (KINEMATICS.md, "Jacobians and inverse kinematics"). What the IK solver
// linearises with; each column is checked against central differences in the tests.
//
// Degrees of freedom, in column order:
//  - a free root (optional), 6 columns: its spatial twist xi = (v, w), the root moving by
//    exp(hat(xi)) on the left (in world coordinates). A point p then moves by v + w x p, i.e. the
//    point columns are [I | -hat(p)].
//  - each ball joint, 3 columns: the joint turns about its world centre c. Column k is the
//    spatial twist (-u_k x c, u_k) (a revolute twist through c), point column u_k x (p - c), where
//    u_k depends on how the joint's rotation is parametrised:
//      increment:  the update R_j <- exp(hat(A^-1 d)) R_j by a small rotation vector d in world
//                  axes (the solver's step, which never leaves SO(3)); u_k = e_k.
//      exp_coords: R_j = exp(hat(r_j)) in the joint's own exponential coordinates, each moved
//                  directly; u_k = A J_l(r_j) e_k (J_l: so3.h).
//    A is the world rotation of the frame R_j is expressed in (the parent's), R_j the joint's
//    local rotation. With non-uniform or negative scale above a joint, A is the rotation the
//    caller chose for that frame (the IK stage is to refuse such chains rather than guess).
#pragma once

#include <span>

#include <Eigen/Core>

#include "skelpipe/math/so3.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

struct BallJoint {
  Vec3 centre{0.0};     // world position of the joint
  So3 parent_frame;     // A: world rotation of the frame the local rotation is expressed in
  Vec3 rotvec{0.0};     // r_j, the local rotation's exponential coordinates (exp_coords only)
};

enum class BallParametrisation { increment, exp_coords };

struct ChainDofs {
  bool free_root = false;
  std::span<const BallJoint> joints;
  BallParametrisation parametrisation = BallParametrisation::increment;
  Eigen::Index columns() const { return (free_root ? 6 : 0) + 3 * static_cast<Eigen::Index>(joints.size()); }
};

// 6 x columns(): the effector frame's spatial twist per unit of each degree of freedom (rows v then
// w: the frame's origin moves by v + w x origin, it turns by w). `out` is resized (no allocation
// when it already has the size).
void frame_jacobian(const ChainDofs& chain, Eigen::Matrix<double, 6, Eigen::Dynamic>& out);
// 3 x columns(): how the world point `point`, carried by the effector, moves.
void point_jacobian(const ChainDofs& chain, const Vec3& point, Eigen::Matrix<double, 3, Eigen::Dynamic>& out);

}  // namespace skelpipe
