// Poses and forward kinematics: a clip sampled at one time, then taken to world space.
#pragma once

#include <vector>

#include "skelpipe/model/scene.h"

namespace skelpipe {

// Local (parent_T_node) transform of every node, indexed by NodeId.
struct Pose {
  std::vector<Vec3> translation;
  std::vector<Quat> rotation;
  std::vector<Vec3> scale;
};

// Samples one animation of a scene at any time and computes world transforms. Built once per
// (scene, animation); sampling reuses the caller's Pose and buffers, so a loop over times makes no
// heap allocation after the first.
class PoseSampler {
 public:
  // `animation` may be null: the rest pose (the nodes' own TRS or matrix).
  PoseSampler(const Scene& scene, const Animation* animation);

  // The nodes' local transforms at time t: rest values overridden by the animation's channels.
  void sample(double t, Pose& pose);

  // World transforms model_T_node = model_T_parent * parent_T_node, parents first; nodes given as
  // a matrix and not animated use that matrix.
  void world_transforms(const Pose& pose, std::vector<Mat4>& world) const;

  // World rotations as the product of local rotations along the chain (exact when scales are
  // uniform and positive; the rotation part of world_transforms otherwise differs by shear).
  void world_rotations(const Pose& pose, std::vector<Quat>& world) const;

  const Scene& scene() const { return scene_; }

 private:
  const Scene& scene_;
  const Animation* animation_;
  std::vector<NodeId> order_;            // parents before children
  std::vector<bool> use_matrix_;         // node has a matrix and no channel targets it
  std::vector<std::size_t> hints_;       // per channel: last key found
};

// Height of the skeleton in its rest pose: the +Y extent (glTF is +Y up) of the joints' world
// positions (all skins), used to express tolerances relative to the character. A flat rig, whose
// Y extent is below kFlatRigFraction of the diagonal of the box around those positions (lying
// down, or exported Z-up), gets that diagonal instead. 1 when there are no joints or the box is
// a point.
inline constexpr double kFlatRigFraction = 0.1;
double skeleton_height(const Scene& scene);

}  // namespace skelpipe
