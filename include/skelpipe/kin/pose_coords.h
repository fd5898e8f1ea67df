// A skeleton's poses as exponential coordinates and twists (KINEMATICS.md, "Kinematic chains"):
// what the twists stage exports (SMPL / AMASS layout) and IK solves with.
//
// Everything is measured from the joints' world rotations A_j and world positions c_j (metres),
// so an armature node above the skeleton, or helper nodes between joints, never enter as units
// or extra rotations. With p the parent joint of j:
//   R_j = A_p^-1 A_j, t_j = A_p^-1 (c_j - c_p)     the joint's rotation and offset in its parent
//                                                  joint's frame; for a root of the skeleton, the
//                                                  parent frame is the world: R = A, t = c.
//   references (the rotation exported for joint j; R_rest_j, A_rest: the same at rest):
//     identity       Q_j = R_j                     SMPL's own convention
//     rest           Q_j = R_rest_j^-1 R_j         relative to the rest pose (R_j = R_rest_j Q_j)
//     world_aligned  Q_j = A_rest_p R_j R_rest_j^-1 A_rest_p^-1   SMPL's axes on any rig (I at rest)
//   rotvec_j = the rotation vector of Q_j nearest the previous frame's (kin/exp_coords.h):
//              continuous over time, through pi, whatever the source quaternions' signs.
//   local twist    (-w x t_j, w), w = the identity-reference rotvec: exp(hat(xi)) [[I, t_j], [0, 1]]
//                  is the joint's rigid transform in its parent joint's frame.
//   spatial twist  M_j = W_j W_rest_j^-1 is joint j's world motion from rest (rigid: rotation
//                  A_j A_rest_j^-1, taking c_rest_j to c_j). The root's twist is log(M_root);
//                  joint j's is log(M_p^-1 M_j). Then M_j = exp(zeta_root) exp(xi_a) ... exp(xi_j)
//                  along the chain (the product of exponentials with the rest pose as the zero
//                  configuration), and W_j = M_j W_rest_j. When the joint keeps its rest offset
//                  t_j, xi_j = theta_j (-omega_j x c_rest_j, omega_j) with theta_j omega_j the
//                  world_aligned rotation (a revolute twist through the rest centre); a joint whose
//                  offset is animated has a prismatic part too, and is listed in `translated`.
//                  Spatial twists use the principal logarithm (|w| <= pi); the continuous
//                  coordinates are `rotvec`.
// Scale is not a rigid motion: joints whose local scale differs from 1 at some frame, or (when the
// frames hold world matrices) whose world matrix stops scaling as it does at rest (a scale
// animated anywhere above the joint, a non-uniform scale that makes the frame shear) are listed in
// `scaled`; their rotations and offsets are still measured from world rotations and positions.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include "skelpipe/kin/skeleton.h"
#include "skelpipe/math/se3.h"
#include "skelpipe/sample/clip_frames.h"

namespace skelpipe {

enum class PoseReference { identity, rest, world_aligned };
std::string_view to_string(PoseReference r);  // "identity", "rest", "world_aligned"
std::optional<PoseReference> parse_pose_reference(std::string_view text);

// F frames x J joints, frame-major (element (f, j) at f * joints + j), joints in skeleton order.
struct PoseCoordinates {
  PoseReference reference = PoseReference::identity;
  std::size_t frames = 0, joints = 0;
  std::vector<Vec3> rotvec;         // in `reference`, continuous over time
  std::vector<Vec3> offset;         // t_j (root: world position c), metres
  std::vector<Twist> local_twist;   // identity reference
  std::vector<Twist> spatial_twist; // root: zeta_root; others: xi_j
  std::vector<int> translated;      // non-root joints whose offset leaves its rest value
  std::vector<int> scaled;          // joints whose local scale leaves 1
  std::size_t at(std::size_t frame, std::size_t joint) const { return frame * joints + joint; }
};

// Offsets within this fraction of the skeleton's height count as the rest offset (float32 keys
// of a clip that only repeats its rest translations differ from it by ~1e-7 relative); scales
// within this of 1 count as 1.
inline constexpr double kRestOffsetTolerance = 1e-6;

// The coordinates of `frames`, which must have been sampled for skeleton.nodes with world
// rotations (sample_clip() with ClipFrameParts::world_rotations). `height` scales the offset
// tolerance (skeleton_height()). With world matrices in `frames`, a joint is also `scaled` when
// its world matrix stops scaling as at rest (a scale above it, or shear).
void pose_coordinates(const Skeleton& skeleton, const ClipFrames& frames, PoseReference reference,
                      double height, PoseCoordinates& out);

// The parts of sample_clip() that pose_coordinates() needs for `skeleton` playing `clip` (null:
// the rest pose): world rotations always; world matrices only when a scale channel of `clip`
// that leaves its node's rest scale (by more than kRestOffsetTolerance, relative; a CUBICSPLINE
// tangent that is not 0) targets a joint or a node above one. Without one, every joint's world
// matrix scales as at rest (glTF animates nothing else that scales), so reading a 128-byte matrix
// per joint and frame would find nothing: that read was a third of pose_coordinates() on a mocap
// clip (Blender writes a scale channel of ones on every bone).
ClipFrameParts pose_coordinate_parts(const Scene& scene, const Animation* clip, const Skeleton& skeleton);

// Every joint's world motion from rest at `frame` by the product of exponentials of the spatial
// twists, M_j = exp(zeta_root) ... exp(xi_j), in skeleton order (`motion` is resized, so a loop
// over frames reuses it). The joint's world transform is then M_j W_rest_j, its world rotation
// M_j.rotation A_rest_j.
void poe_motions(const Skeleton& skeleton, const PoseCoordinates& coords, std::size_t frame,
                 std::vector<Se3>& motion);

// The joint's local rotation R_j (parent joint frame, as above) from the exported rotation vector
// in the coordinates' reference: the inverse of the reference map.
So3 local_rotation_from(const Skeleton& skeleton, PoseReference reference, std::size_t joint, const Vec3& rotvec);

}  // namespace skelpipe
