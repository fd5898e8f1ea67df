// Pose files (SMPL / AMASS, and skelpipe's own twists export) as glTF animations on a character:
// what `skelpipe twists import` does. Two steps, both without any file format (io/array_file.h
// reads the arrays):
//
// 1. read_pose_track(): the arrays as a pose track. Layouts, tried in this order:
//    skelpipe   `joint_names` [J] present: `poses` [F, 3J], `parents` [J], `reference`, `up`,
//               `trans` [F, 3], `times` [F] or `mocap_framerate`; `rest_translations` [J, 3] and
//               `offsets` [F, J, 3] and `spatial_twists` [F, J, 6] when present (animated
//               non-root offsets, below).
//    SMPL       `poses` [N, 72]: SMPL's 24 joints.
//    SMPL-H     `poses` [N, 156] (AMASS *_poses.npz): root, 21 body joints, 2 x 15 finger joints.
//    SMPL-X     `poses` [N, 165] (AMASS *_stageii.npz): root, body 63, jaw, left eye, right eye,
//               left hand 45, right hand 45; without `poses`, the split arrays `root_orient`
//               [N, 3] and `pose_body` [N, 63], with `pose_jaw` [N, 3], `pose_eye` [N, 6] and
//               `pose_hand` [N, 90] when present (joints of a missing one are not in the track).
//    The SMPL layouts take `trans` [N, 3] (missing: the root stays at J0) and the frame rate from
//    `mocap_framerate` or `mocap_frame_rate`; their poses are world_aligned and their up axis is
//    z (AMASS's world). Other arrays (`betas`, `gender`, `dmpls`, `surface_model_type`, ...) are
//    listed in `ignored`. Real arrays may be float16/32/64; text in any form. An array the reader
//    could not read (NamedArray::unreadable: pickled objects, as AMASS SMPL-X files carry in
//    `markers_latent_vids`) is an error naming it and the reason only where it is needed; else it
//    is listed in `ignored` as "NAME (not read: dtype D)".
//    Times: `times` when the file has them (options.fps then is ignored, with a warning); else frame i / fps, fps = options.fps when given, else
//    the file's frame rate (an error when it is missing or not > 0). Times must be finite, >= 0
//    and stay strictly increasing once rounded to float32 (glTF's key type).
//    A skelpipe file's `parents` must lead every joint to a root (-1): a cycle (or no -1 at all)
//    is an error naming the joints of the cycle.
//    Errors name the array and, for values, the frame and the joint (index and name); a `poses` width that fits no
//    layout names the width and the layouts known.
//
// 2. import_pose_track(): a glTF animation on `skeleton` (a skin of the character) playing the track.
//    Joints: file joint -> rig joint by the joint map's entries first, then by name
//    (same_joint_name(); a rig joint's name is export_joint_name(): "node_<N>" when unnamed); joints with no match keep their rest pose and are listed both ways.
//    Rotations: each matched joint's file rotation in the file's reference becomes the rig's
//    local rotation (pose_coords.h local_rotation_from(), relative to the parent joint's frame),
//    then the node's own rotation (through the rest rotations of the nodes between the joint and
//    its parent joint, when there are any). A LINEAR rotation channel per matched joint, at the
//    track's times, except for a joint whose rotation is its rest rotation at every frame (to
//    1e-12): it keeps the rest pose without a channel (listed in `at_rest`).
//    Root: the file's root joint (the first with parent -1; joint 0 of the SMPL layouts) lands on
//    a rig joint r whose parent keeps its rest pose. With up z and Rx = z_up_from_y_up() (+90 deg
//    about X), as kin/pose_export.h writes it: the world rotation the file's root rotation gives
//    through local_rotation_from() is Rx times r's world rotation in glTF, and J0 + trans = Rx c
//    (c: r's world position in glTF, J0: r's rest world position); with up y nothing turns. A LINEAR translation channel on r gives c, expressed (like r's rotation) in
//    the frame of r's node parent (an armature node above the skeleton, with its rest transform).
//    A file of several roots (a skin of several joint trees): every root turns alike, and each
//    other root r' gets a translation channel from its `offsets` (its world position in the
//    file's world, Rx c' for up z, as the export writes it; listed in `translated`); without
//    `offsets` it keeps its rest position.
//    Non-root joints keep the rig's rest translations, except that a skelpipe file whose `offsets`
//    move a joint's offset (away from `rest_translations` by more than 1e-12 x height at some
//    frame: the float noise of the source's keys counts too) gets a translation channel there
//    when the rig has the file's rest pose: onto the same rig (rest offsets equal to
//    `rest_translations` within kRestOffsetTolerance x height) the offsets as they are; onto a
//    rig whose joint frames differ but whose bone lengths are the file's, the offsets' motion from
//    the `spatial_twists` (world coordinates at rest, whatever the joint frames), added to the
//    rig's rest offsets. Otherwise a warning names the joints.
//    Precondition: the track came from read_pose_track() (sizes consistent).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/kin/pose_coords.h"
#include "skelpipe/kin/pose_export.h"  // UpAxis, z_up_from_y_up(), export_joint_name()
#include "skelpipe/kin/skeleton.h"
#include "skelpipe/kin/smpl.h"
#include "skelpipe/model/named_array.h"
#include "skelpipe/model/scene.h"

namespace skelpipe {

struct PoseTrack {
  std::string layout;                      // "skelpipe", "SMPL", "SMPL-H", "SMPL-X"
  PoseReference reference = PoseReference::world_aligned;
  UpAxis up = UpAxis::z;                   // the file's own up axis
  std::vector<std::string> joint_names;    // J
  std::vector<int> parents;                // J, -1 for a root
  std::size_t frames = 0;
  std::vector<double> times;               // F seconds (float32 values)
  std::vector<Vec3> rotvec;                // F x J, frame-major: [f * J + j]
  std::vector<Vec3> trans;                 // F
  std::vector<Vec3> rest_translations;     // J (skelpipe files), else empty
  std::vector<Vec3> offsets;               // F x J (skelpipe files with `offsets`), else empty
  std::vector<Twist> spatial_twists;       // F x J (skelpipe files with `spatial_twists`), else empty
  std::vector<std::string> ignored;        // arrays present and not used (unreadable ones annotated)
  std::vector<std::string> warnings;       // e.g. --fps given for a file with `times` (ignored)
  std::size_t joints() const { return joint_names.size(); }
};

struct PoseReadOptions {
  std::optional<double> fps;  // replaces the file's frame rate (not its `times`); > 0
};

Result<PoseTrack> read_pose_track(std::span<const NamedArray> arrays, const PoseReadOptions& options);

struct PoseImportOptions {
  std::string name;                     // the animation's name
  std::optional<UpAxis> up;             // default: the track's own
  const JointMap* joint_map = nullptr;  // optional
  double height = 1;                    // the rig's height (skeleton_height()), for tolerances
};

struct PoseImportReport {
  UpAxis up = UpAxis::z;
  std::vector<std::pair<int, int>> matched;  // (file joint, rig joint), file order
  std::vector<std::string> file_unmatched;   // file joints that drive nothing
  std::vector<std::string> rig_unmatched;    // rig joints no file joint drives (keep rest)
  std::vector<int> at_rest;                  // matched rig joints that only hold their rest rotation
  int root_rig_joint = -1;                   // the joint with the root's translation, -1: none
  std::vector<int> translated;               // rig joints given animated offsets (skelpipe files)
  std::vector<std::string> warnings;
};

// File joint i -> rig joint (skeleton index), or -1: the joint map's entries, then names. Errors
// (naming the map entry's file:line:col, with a did-you-mean hint): a map key that is no joint of
// the file, a value that names no joint of the skin (or a node index that is not one).
Result<std::vector<int>> match_joints(const Skeleton& skeleton, std::span<const std::string> file_joints,
                                      const JointMap* map);

// The animation (named options.name) that plays `track` on `skeleton`; `report` says what matched.
// Fails when no file joint matches a rig joint (naming both sides), or as match_joints() does.
Result<Animation> import_pose_track(const Skeleton& skeleton, const PoseTrack& track,
                                    const PoseImportOptions& options, PoseImportReport& report);

}  // namespace skelpipe
