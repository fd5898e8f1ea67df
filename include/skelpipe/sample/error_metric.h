// World-space error between two versions of one animation (an original and a resampled or
// reduced copy): what a viewer sees move, through the whole hierarchy.
//
// For each measured node and time the error is the largest of four distances between the two
// versions: the node's world position, and three virtual points at distance `shell_m` from it
// along its local axes (the normalised columns of its world matrix). The virtual points catch a
// rotation error on an end joint that its position alone would not show (ACL's error metric uses
// the same shell, 3 cm by default). A parent's error moves its children: world transforms come
// from forward kinematics of the full pose (sample/pose.h), nothing is linearised.
// Conventions: math/conventions.h.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "skelpipe/model/scene.h"
#include "skelpipe/sample/pose.h"

namespace skelpipe {

// The nodes an animation can move: every node a translation, rotation or scale channel targets,
// and all their descendants. Sorted by index. (Skin joints that nothing moves have no error.)
std::vector<NodeId> moved_nodes(const Scene& scene, const Animation& animation);

// Every key time of `animation` and the midpoint between each two neighbouring ones, sorted:
// where `reduce` measures error. Empty for an animation without keys.
std::vector<double> keys_and_midpoints(const Animation& animation);

// The four points of one node (position, then the shell points along x, y, z) from its world
// matrix. An axis of zero length (zero scale) gives the position itself.
void node_points(const Mat4& world, double shell_m, Vec3 points[4]);

// Compares two animations of one scene, time by time. Construct once; at() makes no heap
// allocation after its first call. Both animations must stay alive (and may change their keys,
// not their channels) while the meter is used.
class WorldErrorMeter {
 public:
  WorldErrorMeter(const Scene& scene, const Animation& reference, const Animation& candidate,
                  std::vector<NodeId> nodes, double shell_m);

  struct Sample {
    double max_m = 0;   // largest node error at this time
    double sum_m = 0;   // sum of the node errors (for means)
    NodeId worst;       // node of max_m (invalid when nodes() is empty)
  };
  // Samples both animations at `t` and compares every node of nodes().
  Sample at(double t);

  const std::vector<NodeId>& nodes() const { return nodes_; }
  // The state of the last at(): per-node errors (indexed like nodes()), poses, world matrices.
  std::span<const double> node_errors() const { return errors_; }
  const Pose& reference_pose() const { return ref_pose_; }
  const Pose& candidate_pose() const { return cand_pose_; }
  const std::vector<Mat4>& reference_world() const { return ref_world_; }
  const std::vector<Mat4>& candidate_world() const { return cand_world_; }
  double shell_m() const { return shell_m_; }

 private:
  PoseSampler ref_, cand_;
  std::vector<NodeId> nodes_;
  double shell_m_;
  Pose ref_pose_, cand_pose_;
  std::vector<Mat4> ref_world_, cand_world_;
  std::vector<double> errors_;
};

// The error of `candidate` against `reference` over all of `times`.
struct ClipError {
  double max_m = 0;
  double mean_m = 0;          // over every (time, measured node)
  NodeId worst_node;          // invalid when nothing is measured
  double worst_time_s = 0;
  std::size_t samples = 0;    // times x measured nodes
};
ClipError measure_clip_error(const Scene& scene, const Animation& reference,
                             const Animation& candidate, std::span<const double> times,
                             double shell_m);

}  // namespace skelpipe
