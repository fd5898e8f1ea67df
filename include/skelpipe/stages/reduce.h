// Stage `reduce`: drops keyframes while the clip stays within a world-space tolerance.
//
// The error is what a viewer sees (sample/error_metric.h): for every node the animation moves,
// the distance between the original and the reduced world position of the node and of three
// virtual points `shell_m` from it along its local axes, through the whole hierarchy (a parent's
// error moves its children).
//
// How: (1) each track is decimated on its own against a local tolerance derived from the
// hierarchy (rotation: the tolerance over the distance to the farthest point it moves;
// translation: over the parent's scale), splitting the tolerance along the longest chain of
// animated nodes below and above it (after ozz-animation's hierarchical tolerances);
// (2) the real error of the whole clip is measured at every evaluation time, and wherever it
// exceeds tolerance_m the key that best repairs it (the worst-approximated key of the segment of
// the track that contributes most) is put back, until the measured maximum is <= tolerance_m.
//
// How the bound holds at every time, not only where it is measured: the evaluation times are
// error_times() of the original clip and the candidate keys (sample/error_metric.h): every key
// time, the midpoint between neighbours, 2 x 16 points across every CUBICSPLINE segment of the
// original, and a point just before every key of a clip with STEP tracks (the held value before
// a jump). Between two neighbouring evaluation times every curve of both clips is one smooth
// piece, so what is not measured is the curvature of a smooth error between three measured
// points: for LINEAR and STEP sources it is of order (omega h)^2 of the error itself (omega the
// angular speed, h the key spacing, well under 1% at mocap rates); inside a CUBICSPLINE segment
// of length h it is (h / 32)^2 / 8 of the error's second derivative. Then each local maximum of
// the sampled error within 10% of the largest is searched between its neighbours (find_peak(),
// golden section); a peak over the tolerance becomes an evaluation time and gets a key back. The
// figures (max_error_m) are the maximum over those times and peaks, and
// tests/cli/test_resample_reduce.py holds
// them, on every corpus clip, against an independent glTF sampler at >= 1 kHz and >= 16 points
// per segment: equal within 1%, never above the tolerance.
//
// Keys kept are original keys (no value is invented), so a LINEAR or STEP track's kept keys are
// bit-identical to the input's. CUBICSPLINE tracks are flattened to LINEAR keys chosen among
// points of the curve placed as densely as its bend needs: per segment, enough that the chord
// between neighbours is within a quarter of the track's tolerance by the Hermite's second
// derivative (largest at a segment's ends; at most 1024 points per segment), then each interval
// checked halfway and halved until its chord fits (a rotation curve passing near a zero
// quaternion, as at PAB_Walk_CubicSpline's flips, turns within a fraction of a millisecond), at
// times and values rounded to float32 as they are stored. Flattening a strongly eased curve can
// need more LINEAR keys than the source had CUBICSPLINE keys (PAB_Walk_CubicSpline at 0.1 mm:
// 8,118 -> 18,472; keep_cubic keeps fewer). With keep_cubic they stay CUBICSPLINE, their kept keys
// bit-identical to the input's with their tangents (glTF tangents are derivatives per second, so
// over the longer segment left by dropped keys they still give the curve's slope at both ends).
// Morph weights are reduced against `weights_tolerance` (absolute; weights have no position) at
// the same times. `tolerance_of_height` gives the tolerance as a fraction of the rig's height
// (sample/pose.h skeleton_height()) for rigs not in metres. Conventions: math/conventions.h.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/model/scene.h"
#include "skelpipe/mesh/posed_mesh.h"
#include "skelpipe/sample/error_metric.h"
#include "skelpipe/stages/resample.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {

struct ReduceOptions {
  double tolerance_m = 1e-4;        // max world-space error (m), > 0
  // > 0: the tolerance is this fraction of the rig's height instead (skeleton_height(),
  // sample/pose.h: the +Y extent of the joints at rest), for rigs not in metres; 0: tolerance_m.
  double tolerance_of_height = 0;
  double shell_m = kDefaultShellM;  // distance of the virtual points from each node (m), >= 0
  double max_gap_s = 0;             // longest time between two kept keys of a track (s); 0: no cap
  double weights_tolerance = 1e-4;  // max morph weight error (absolute), > 0
  bool drop_rest = false;           // remove tracks that are constant and equal to the rest pose
  bool keep_cubic = false;          // CUBICSPLINE tracks stay CUBICSPLINE (else flattened to LINEAR)
};

// The stage's `tolerance_vertex_m`: a tolerance on the skinned vertices, which the stage turns
// into the joint tolerance that guarantees it through mesh/vertex_error.h's bound (at the measured
// times): with F(v) = sum_i |w_i| (|1 - sum_k l_ik / s| + sum_k |l_ik| / s) the vertex's lever
// over its joints, joint tolerance = tolerance_vertex_m / max_v F(v). The bound is a worst case (all
// of a joint's error at its worst lever), so the vertices usually end well inside it; the stage
// reports the vertex error it measured. For the meshes of `scene` (poser) and shell `shell_m` > 0.
double joint_tolerance_for_vertices(const MeshPoser& poser, double tolerance_vertex_m, double shell_m);

struct ReduceResult {
  Animation animation;                   // the reduced clip
  PathKeyCounts keys_before, keys_after;
  double max_error_m = 0;                // measured, over every evaluation time and moved node
                                         // (error_times(): the whole clip, see above)
  double mean_error_m = 0;
  NodeId worst_node;                     // where max_error_m is (invalid if nothing moves)
  double worst_time_s = 0;
  double tolerance_m = 0;                 // the tolerance used (tolerance_of_height resolved)
  double max_weight_error = 0;           // largest morph weight error
  std::size_t evaluation_times = 0;
  std::size_t constant_tracks = 0;       // tracks left with one key
  std::size_t rest_tracks_dropped = 0;   // with drop_rest: channels removed
  std::size_t keys_restored = 0;         // keys put back by the measurement (step 2)
  std::size_t passes = 0;                // measurement passes
  // False only when the error cannot get below the tolerance even with every key kept (a
  // tolerance below float32 precision, or a CUBICSPLINE curve that float32 key times cannot
  // follow).
  bool within_tolerance = true;
};

// Reduces `clip`, an animation of `scene`. Every channel is reduced (a shared sampler once, for
// the strictest of its channels). Errors: none for valid scenes (an animation without keys comes
// back unchanged).
Result<ReduceResult> reduce_clip(const Scene& scene, const Animation& clip,
                                 const ReduceOptions& options);

}  // namespace skelpipe
