// The arrays of a twists export (issue 12, "Export and import"): a skeleton's poses as exponential
// coordinates and twists, in SMPL / AMASS layout, as NamedArrays (model/named_array.h). No file
// format here: io/array_file.h writes them as .npz or .json.
//
// Built from a Skeleton, its PoseCoordinates (kin/pose_coords.h: every definition below is
// there) and the frame times. F frames, J joints in skin.joints order (the skeleton's own order;
// a skeleton restricted by select_joints() keeps the skin's relative order). Keys:
//   poses              [F, 3J] float64  the rotation vector of each joint in `reference`, joint j
//                                       at columns 3j..3j+2; continuous over time (through pi)
//   trans              [F, 3]  float64  the main root's world position minus J0 (SMPL: the root
//                                       sits at J0 + trans in the file's frame); J0 = the main
//                                       root's rest world position in the glTF rig, never turned
//   times              [F]     float64  seconds
//   mocap_framerate    0-d     float64  1 / step when the steps are uniform (each within
//                                       kUniformStepTolerance of the mean step plus two float32
//                                       ulps of its time), else 0; 0 too
//                                       for fewer than two frames. A rate within 1e-4 (relative)
//                                       of an integer is that integer (float32 key times of a
//                                       120 Hz clip make 119.99998)
//   joint_names        [J]     text     the node names; an unnamed joint is "node_<N>", N its
//                                       glTF node index (export_joint_name())
//   parents            [J]     int64    parent joint index in this array order, -1 for a root
//   reference, up      0-d     text     "identity" | "rest" | "world_aligned", "y" | "z"
//   twists             [F, J, 6] float64  local twists (v, w), identity reference: exp(hat(xi))
//                                       [[I, t_j], [0, 1]] is the joint's rigid transform in its
//                                       parent joint's frame (a root's: in the file's world)
//   spatial_twists     [F, J, 6] float64  (v, w): a root's 6-DoF zeta, then xi_j, so that the
//                                       product of exponentials along a chain times the joint's
//                                       rest world transform (as given by rest_translations and
//                                       the rest rotations, not turned) is its world transform
//                                       in the file's frame
//   rest_translations  [J, 3]  float64  t_j at rest: the rest offset in the parent joint's frame;
//                                       a root's: its rest world position (the main root's is J0)
//   offsets            [F, J, 3] float64  t_j per frame (a root's: its world position in the
//                                       file's frame), so that animated non-root translations
//                                       travel too (agreed with the importer, kin/pose_import.h)
//
// Up axis. The body's own frame is Y-up as glTF's rest pose; with `up: z` only the file's world is
// Z-up, the glTF world turned by Rx = +90 deg about X (z_up_from_y_up()). Then, for every root
// of the skeleton (parent -1), and for nothing else:
//   poses       the root's rotation vector is the reference map of the turned world rotation
//               Rx A (A: the root's world rotation), continuous over time: identity Rx A,
//               world_aligned Rx A A_rest^-1 (i.e. Rx times the glTF value), rest A_rest^-1 Rx A.
//               In every reference local_rotation_from(root, poses') == Rx * local_rotation_from(root, poses).
//   trans       Rx c_root - J0 (c_root: the root's world position in glTF).
//   offsets     Rx c_root.
//   twists      (-w' x Rx c, w'), w' the continuous rotation vector of Rx A.
//   spatial_twists  log(Rx M_root) (M_root = exp(zeta_root), the root's motion from rest).
// The other joints' entries are relative to their parent joint and do not change; their spatial
// twists do not change either, because the zero configuration stays the rest pose as the file
// gives it (not turned, as SMPL's own zero pose with root_orient 0): W'_j = Rx W_j =
// exp(log(Rx M_root)) exp(xi_a) ... exp(xi_j) W_rest_j. rest_translations are never turned.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/kin/pose_coords.h"
#include "skelpipe/kin/skeleton.h"
#include "skelpipe/model/named_array.h"

namespace skelpipe {

enum class UpAxis { y, z };
std::string_view to_string(UpAxis up);  // "y", "z"
std::optional<UpAxis> parse_up_axis(std::string_view text);

// Rx: the rotation by +90 degrees about X, taking glTF's Y-up world to a Z-up one (y -> z).
So3 z_up_from_y_up();

// A frame step counts as the mean step when within this fraction of it.
inline constexpr double kUniformStepTolerance = 1e-3;

// mocap_framerate of the header: 1 / mean step of `times` when every step is within
// kUniformStepTolerance of the mean plus two float32 ulps of its end time (float32 key times of
// a long clip) (snapped to an integer within 1e-4 relative), else 0.
double uniform_frame_rate(std::span<const double> times);

// The name joint j is exported under: its node's name, or "node_<N>" for an unnamed node.
std::string export_joint_name(const Skeleton& skeleton, std::size_t joint);

// The main root: the first joint in skeleton order whose parent is -1 (J0 and `trans` are its).
// Precondition: the skeleton has a joint.
std::size_t main_root(const Skeleton& skeleton);

// The skeleton restricted to `selectors` (each a joint name as in the file or an index into
// skin.joints, "Hips" or "0"), in skin.joints order, each joint's parent the nearest selected
// ancestor joint (parent_is_direct false when that skips joints). Empty selectors: the skeleton
// itself. A selector matching no joint is an error listing the skin's joints.
Result<Skeleton> select_joints(const Skeleton& skeleton, std::span<const std::string> selectors);

// The arrays of the header, in its order. Preconditions: coords were made for `skeleton`, and
// times.size() == coords.frames.
std::vector<NamedArray> pose_export_arrays(const Skeleton& skeleton, const PoseCoordinates& coords,
                                           std::span<const double> times, UpAxis up);

}  // namespace skelpipe
