// The skinned-vertex error: how far an edit moved the visible surface. For two versions of a clip
// (before and after a stage) every skinned vertex is posed by both (mesh/posed_mesh.h) at each
// time, and the distance between its two positions is the error. Nothing is linearised.
//
// Its bound from the joint error (what `reduce` bounds, sample/error_metric.h): where every joint
// i's four points (origin and shell points at distance s along its unit axes) are within e_i
// between the versions, and joint i's world matrix is rigid in both, the difference of the two
// matrices is affine, and a point l of joint i's frame is the affine combination
// (1 - sum_k l_k / s) origin + sum_k (l_k / s) shell_k, so it moves by at most
// (|1 - sum_k l_k / s| + sum_k |l_k| / s) e_i. A vertex blends its joints' points with weights
// w_i, so its error is at most
//     sum_i |w_i| (|1 - sum_k l_ik / s| + sum_k |l_ik| / s) e_i,   l_i = IBM_i v (bind position in
// joint i's frame). vertex_error_bound() evaluates it.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/mesh/posed_mesh.h"
#include "skelpipe/model/scene.h"

namespace skelpipe {

struct VertexError {
  double max_m = 0;
  double mean_m = 0;          // over every (time, vertex)
  std::size_t worst_vertex = 0;  // in the poser's vertex order
  NodeId worst_joint;         // the joint with the largest weight at the worst vertex; invalid: none
  double worst_time_s = 0;
  std::size_t samples = 0;    // times x vertices
  std::vector<double> vertex_max_m;  // per vertex, its largest error over the times
  std::vector<double> time_max_m;    // per time, the largest error over the vertices
};

// The error of `candidate` against `reference` (both animations of the poser's scene; null: the
// rest pose) at `times`. Samples in blocks, so memory stays bounded for any number of times.
Result<VertexError> measure_vertex_error(MeshPoser& poser, const Animation* reference, const Animation* candidate,
                                         std::span<const double> times);

// The bound of the header for each vertex, given each node's joint error (`joint_error_m`,
// indexed by node: the largest point error of that node over the clip) and the shell distance.
// Joints without an entry (or with NaN) count as error 0.
std::vector<double> vertex_error_bound(const MeshPoser& poser, std::span<const double> joint_error_m, double shell_m);

}  // namespace skelpipe
