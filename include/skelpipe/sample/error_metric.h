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

// Distance of the virtual points from each node (m) unless a stage is told otherwise (ACL's 3 cm).
inline constexpr double kDefaultShellM = 0.03;

// The nodes an animation can move: every node a translation, rotation or scale channel targets,
// and all their descendants. Sorted by index. (Skin joints that nothing moves have no error.)
std::vector<NodeId> moved_nodes(const Scene& scene, const Animation& animation);

// Every key time of `animation` and the midpoint between each two neighbouring ones, sorted.
// Empty for an animation without keys.
std::vector<double> keys_and_midpoints(const Animation& animation);

// Interior points per CUBICSPLINE segment that error_times() adds (then doubled by midpoints).
inline constexpr std::size_t kCubicSegmentPoints = 16;
// Where error_times() probes just before a key for the left limit of a STEP jump, as a fraction
// of the segment.
inline constexpr double kLeftLimitFraction = 1e-6;

// The times at which `reduce` and `resample` measure the error between `reference` and a
// candidate whose key times are `candidate_keys` (sorted; the candidate's own interpolation is
// STEP or LINEAR, or CUBICSPLINE on keys of the reference). The set S is every key time of both
// plus, inside every CUBICSPLINE segment of the reference, the points j / kCubicSegmentPoints of
// it; the result is S, the midpoint between each two neighbours of S, and, when the reference
// has a STEP sampler, a point kLeftLimitFraction of the segment before each time of S (the value
// just before a STEP jump, which no time at or after the key shows). Sorted, no duplicates; empty
// for an animation without keys.
//
// What it guarantees: between two neighbours of S every curve of both animations is one smooth
// piece (a lerp, a slerp at constant angular speed, or one Hermite cubic), so the world error is
// a smooth function there; it is measured at both ends and the middle (CUBICSPLINE: at 2 x 16
// points per segment). For LINEAR curves the error is then exact at the keys, and between keys
// deviates from the parabola through the three points by a term of order (omega h)^2 of the
// error itself (omega: angular speed, h: key spacing); tests/cli/test_resample_reduce.py checks
// the figures against an independent measurement at >= 1 kHz on the whole corpus.
std::vector<double> error_times(const Animation& reference, std::span<const double> candidate_keys);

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

// The largest error between two times `lo` < `hi` around a sampled local maximum: a golden-section
// search (kPeakIterations steps, the bracket shrinks to 0.618^n of its width). Sampling misses a
// smooth maximum between two samples by (spacing^2 / 8) x the error's second derivative; this
// finds it. Leaves the meter at the returned time.
inline constexpr int kPeakIterations = 20;
// Local maxima within this fraction of the largest sampled error are searched (the sampling
// misses a maximum by well under this: see error_times()).
inline constexpr double kPeakFraction = 0.9;
struct Peak {
  double time = 0;
  WorldErrorMeter::Sample sample;
};
Peak find_peak(WorldErrorMeter& meter, double lo, double hi);

// The error of `candidate` against `reference` over all of `times`, each local maximum of the
// sampled error within kPeakFraction of the largest refined by find_peak().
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

// The largest morph weight difference (absolute) over `times` between the weights channels of
// `reference` and `candidate` (channel i of one against channel i of the other; both have the
// same channels). 0 without weights channels.
double max_weight_error(const Animation& reference, const Animation& candidate,
                        std::span<const double> times);

}  // namespace skelpipe
