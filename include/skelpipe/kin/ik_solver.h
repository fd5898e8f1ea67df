// Inverse kinematics on a small tree of ball joints (KINEMATICS.md, "Jacobians and inverse
// kinematics"): damped least squares (Levenberg-Marquardt) on the spatial Jacobians of
// kin/jacobian.h, and the analytic two-bone solution for hip-knee-ankle chains. What the `ik`
// stage solves each frame with; it builds one IkJoint per joint that may turn, from the frame's
// sampled world transforms.
//
// A problem's joints are parent-first (joint j's parent has a smaller index, or is -1 and the
// joint hangs from its fixed `base` frame). Joint j's world frame is
//   A_j = A_p R_j,   c_j = c_p + A_p t_j        (R_j = rotation, t_j = offset; p its parent)
// so offsets are in world units with any scale above the joint folded in (the stage measures
// them from the sampled frame, t_j = A_p^-1 (c_j - c_p), as kin/pose_coords.h does). Rotations
// are updated through the exponential map, R_j <- exp(hat(A_p^-1 d_j)) R_j with d_j a rotation
// vector in world axes (jacobian.h's `increment` parametrisation), so they never leave SO(3).
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include "skelpipe/kin/jacobian.h"
#include "skelpipe/math/euler.h"
#include "skelpipe/math/se3.h"
#include "skelpipe/math/so3.h"

namespace skelpipe {

// Joint limits in a named Euler sequence (math/euler.h), radians: the joint's rotation R_j,
// decomposed in `sequence`, keeps each angle within [min, max].
struct IkLimit {
  EulerSequence sequence;
  Vec3 min_rad{0.0}, max_rad{0.0};
};

struct IkJoint {
  int parent = -1;               // index of the parent joint (< own index), or -1
  Se3 base;                      // parent -1: the fixed world frame the joint hangs from
  Vec3 offset{0.0};              // t_j: the joint's origin in its parent's frame (world units)
  So3 rotation;                  // R_j: in: the start (warm start: last frame's); out: the solution
  std::optional<IkLimit> limit;  // enforced after every step (see solve_dls)
  bool hit_limit = false;        // out: a limit clamped this joint in a step the last solve kept
};

// Clamps joint j's Euler angles into its limit (the projection solve_dls applies after every
// step); true when it had to. A joint without a limit is left as it is.
bool project_onto_limit(IkJoint& j);

struct IkTarget {
  int joint = -1;                   // the effector: its origin is to reach `position`
  Vec3 position{0.0};
  std::optional<So3> orientation;   // and its frame, when given, this world rotation
  double weight = 1.0;              // > 0; several targets solve together, weighted
};

struct IkSettings {
  int max_iterations = 30;
  double tolerance_m = 1e-4;          // converged: every target within this (orientation: below)
  double max_step_rad = 0.7853981633974483;  // no joint turns more than this in one step (45 deg)
  // One radian of orientation error weighs as this many metres of position error, and
  // orientation converges below tolerance_m / orientation_length_m radians.
  double orientation_length_m = 0.1;
};

struct IkResult {
  int iterations = 0;                  // accepted and rejected steps
  bool converged = false;
  double max_position_error_m = 0;     // over the targets, after solving
  double max_orientation_error_rad = 0;
  int joints_at_limit = 0;
};

// World frames of `joints` (parent-first), into `world` (resized; no allocation when its size
// is right).
void ik_world_frames(std::span<const IkJoint> joints, std::vector<Se3>& world);

// Reusable workspace: one per thread, reused frame after frame, so that solving allocates
// nothing once the problem's size has been seen.
class IkSolver {
 public:
  // Levenberg-Marquardt on the stacked, weighted residuals of every target (position rows, and
  // orientation rows log(R_target A_e^-1) scaled by orientation_length_m): each step solves
  // (J^T J + lambda I) d = J^T e (or its dual, J^T (J J^T + lambda I)^-1 e, when there are fewer
  // rows than unknowns), is scaled down so that no joint turns more than max_step_rad, and is
  // kept only when the weighted cost falls: then lambda shrinks (x 1/3), otherwise it grows (x 4)
  // and the step is tried again. Joint limits by projection: after each step, every limited
  // joint's Euler angles are clamped into their range, and the next iterations solve on from the
  // clamped pose. A target out of reach ends as close as the chain gets (the cost stops falling),
  // reported in the result, never an error. Joints no target depends on stay as they are.
  IkResult solve_dls(std::span<IkJoint> joints, std::span<const IkTarget> targets, const IkSettings& settings);

 private:
  double evaluate(std::span<const IkJoint> joints, std::span<const IkTarget> targets, const IkSettings& settings,
                  std::vector<Se3>& world, Eigen::VectorXd& residual) const;
  void build_jacobian(std::span<const IkJoint> joints, std::span<const IkTarget> targets,
                      const IkSettings& settings);

  std::vector<Se3> world_, trial_world_;
  std::vector<So3> trial_rotations_;
  std::vector<char> trial_limited_;  // a limit clamped the joint in the step being tried
  std::vector<BallJoint> chain_;
  std::vector<int> chain_index_;
  Eigen::VectorXd residual_, trial_residual_, step_, rhs_;
  Eigen::MatrixXd jacobian_, normal_;
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> point_columns_;  // per target
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> frame_columns_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
};

// The analytic two-bone solution: joints `hip`, `knee` = a child of hip, `effector` = a child of
// knee (direct children, so the three are one serial chain). The knee bends in the plane through
// the hip, the target and the knee's current position, on the knee's current side of the
// hip-target line (when the knee lies on that line: on the side the knee stands out from the
// current hip-effector line; for a straight leg as well, towards `pole`, a world direction the
// knee should point towards). The distance from hip to effector is clamped to what the two bones
// reach, so an unreachable target ends with the leg straight towards it. Hip and knee turn by
// the smallest rotations that place knee and effector; with `orientation`, the effector's own
// rotation is then set so that its frame has that world rotation. Returns the distance left
// between the effector and the target (0 when reached).
double solve_two_bone(std::span<IkJoint> joints, int hip, int knee, int effector, const Vec3& target,
                      const Vec3& pole, const std::optional<So3>& orientation = std::nullopt);

}  // namespace skelpipe
