// Whole-clip evaluation: an animation sampled at a list of times for a set of nodes, into flat
// arrays. Every consumer of "the joints at every frame" (the `sample` verb, reduce's error
// measurement, the twists stage, IK) fills one of these instead of writing its own loop over
// PoseSampler. The arrays are sized once per call, before the first frame, so evaluating frame
// after frame allocates nothing; refilling the same ClipFrames with a call of the same shape
// reuses its arrays (only the sampler's per-call setup, O(nodes of the scene), allocates).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "skelpipe/model/scene.h"
#include "skelpipe/sample/pose.h"

namespace skelpipe {

// F frames x N nodes, frame-major: element (f, k) is at f * nodes() + k, k indexing the node list
// the frames were sampled for.
struct ClipFrames {
  std::vector<double> times;           // F
  std::vector<NodeId> node_ids;        // N, as given
  std::vector<Vec3> translation;       // local (parent_T_node) TRS, F x N
  std::vector<Quat> rotation;
  std::vector<Vec3> scale;
  std::vector<Vec3> world_position;    // the translation of model_T_node, F x N
  std::vector<Mat4> model_T_node;      // world transform (PoseSampler::world_transforms), F x N
  std::vector<Quat> world_rotation;    // product of local rotations (PoseSampler::world_rotations)

  std::size_t frames() const { return times.size(); }
  std::size_t nodes() const { return node_ids.size(); }
  std::size_t at(std::size_t frame, std::size_t k) const { return frame * node_ids.size() + k; }
};

// What to keep besides the local TRS and world positions (empty arrays otherwise): the world
// matrices are 128 bytes per element, and world rotations cost a second pass over the hierarchy
// per frame.
struct ClipFrameParts {
  bool world_matrices = true;
  bool world_rotations = true;
};

// Samples `animation` (null: the rest pose) at `times` for `nodes` into `out`. Rest values where
// no channel animates a node, glTF Appendix C interpolation (sample/sampler.h), world transforms
// by the node hierarchy (a node given as a matrix and not animated keeps its matrix).
// Precondition: every id in `nodes` is a node of `scene`.
void sample_clip(const Scene& scene, const Animation* animation, std::span<const double> times,
                 std::span<const NodeId> nodes, ClipFrames& out, ClipFrameParts parts = {});

}  // namespace skelpipe
