#include "skelpipe/kin/pose_coords.h"

#include <cmath>
#include <utility>

#include <glm/geometric.hpp>

#include "skelpipe/error.h"
#include "skelpipe/kin/exp_coords.h"

namespace skelpipe {
namespace {

So3 rest_rotation(const Skeleton& k, int joint) {
  return joint < 0 ? So3() : So3::from_quat(k.rest_world_rotation[static_cast<std::size_t>(joint)]);
}
Vec3 rest_centre(const Skeleton& k, std::size_t joint) { return Vec3(k.rest_world[joint][3]); }

// R_rest_j: the rest rotation of joint j in its parent joint's frame.
So3 rest_local_rotation(const Skeleton& k, std::size_t joint) {
  return rest_rotation(k, k.parent[joint]).inverse() * rest_rotation(k, static_cast<int>(joint));
}

// The squared lengths a world matrix's axes may have for its joint to count as unscaled: within
// kRestOffsetTolerance (relative) of the rest world matrix's axes.
struct AxisBounds {
  Vec3 min_sq{0.0}, max_sq{0.0};
};
AxisBounds axis_bounds(const Mat4& rest) {
  AxisBounds b;
  for (int i = 0; i < 3; ++i) {
    const double len = glm::length(Vec3(rest[i]));
    b.min_sq[i] = (len * (1 - kRestOffsetTolerance)) * (len * (1 - kRestOffsetTolerance));
    b.max_sq[i] = (len * (1 + kRestOffsetTolerance)) * (len * (1 + kRestOffsetTolerance));
  }
  return b;
}

// Whether the world matrix `w` scales like its rest matrix does, uniformly per axis and without
// shear: axes of the same lengths as at rest, still perpendicular (kRestOffsetTolerance,
// relative: |a_i . a_k| <= tol |a_i| |a_k|). A scale anywhere above the joint (its own, an
// armature's, a helper node's), animated or making the frame shear, breaks it. Squared, so that a
// joint-frame takes no square root.
bool same_similarity(const Mat4& w, const AxisBounds& rest) {
  const Vec3 c[3] = {Vec3(w[0]), Vec3(w[1]), Vec3(w[2])};
  const Vec3 len_sq(glm::dot(c[0], c[0]), glm::dot(c[1], c[1]), glm::dot(c[2], c[2]));
  for (int i = 0; i < 3; ++i)
    if (len_sq[i] < rest.min_sq[i] || len_sq[i] > rest.max_sq[i]) return false;
  constexpr double kTolSq = kRestOffsetTolerance * kRestOffsetTolerance;
  for (auto [i, k] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}}) {
    const double d = glm::dot(c[i], c[k]);
    if (d * d > kTolSq * len_sq[i] * len_sq[k]) return false;
  }
  return true;
}

// What the reference maps need of joint j's rest pose, computed once per skeleton rather than per
// frame: A_rest_p (the parent joint's rest world rotation, identity for a root), R_rest_j, the
// inverse of A_rest_j, the rest centre c_rest_j and the rest offset in the parent joint's frame.
struct JointRest {
  So3 parent_frame, local, world_inverse;
  So3 aligned_right;  // R_rest_j^-1 A_rest_p^-1: Q_j(world_aligned) = A_rest_p R_j aligned_right
  Vec3 centre{0.0}, offset{0.0}, parent_centre{0.0};
  AxisBounds axes;    // of the rest world matrix (same_similarity)
};

JointRest joint_rest(const Skeleton& k, std::size_t j) {
  const int p = k.parent[j];
  JointRest r;
  r.parent_frame = rest_rotation(k, p);
  r.local = rest_local_rotation(k, j);
  r.world_inverse = rest_rotation(k, static_cast<int>(j)).inverse();
  r.centre = rest_centre(k, j);
  r.aligned_right = r.local.inverse() * r.parent_frame.inverse();
  r.axes = axis_bounds(k.rest_world[j]);
  if (p >= 0) {
    r.parent_centre = rest_centre(k, static_cast<std::size_t>(p));
    r.offset = r.parent_frame.inverse() * (r.centre - r.parent_centre);
  }
  return r;
}

// Q_j of the header from R_j.
So3 to_reference(PoseReference ref, const JointRest& rest, const So3& local) {
  switch (ref) {
    case PoseReference::identity: return local;
    case PoseReference::rest: return rest.local.inverse() * local;
    case PoseReference::world_aligned: return rest.parent_frame * local * rest.aligned_right;
  }
  return local;
}

}  // namespace

std::string_view to_string(PoseReference r) {
  switch (r) {
    case PoseReference::identity: return "identity";
    case PoseReference::rest: return "rest";
    case PoseReference::world_aligned: return "world_aligned";
  }
  return "?";
}

std::optional<PoseReference> parse_pose_reference(std::string_view text) {
  for (PoseReference r : {PoseReference::identity, PoseReference::rest, PoseReference::world_aligned})
    if (text == to_string(r)) return r;
  return std::nullopt;
}

So3 local_rotation_from(const Skeleton& k, PoseReference ref, std::size_t j, const Vec3& rotvec) {
  const So3 q = So3::exp(rotvec);
  const JointRest rest = joint_rest(k, j);
  switch (ref) {
    case PoseReference::identity: return q;
    case PoseReference::rest: return rest.local * q;
    case PoseReference::world_aligned: return rest.parent_frame.inverse() * q * rest.parent_frame * rest.local;
  }
  return q;
}

void pose_coordinates(const Skeleton& k, const ClipFrames& f, PoseReference reference, double height,
                      PoseCoordinates& out) {
  SKELPIPE_ASSERT(f.node_ids == k.nodes, "pose_coordinates: frames sampled for other nodes");
  SKELPIPE_ASSERT(f.world_rotation.size() == f.translation.size(), "pose_coordinates: no world rotations");
  const std::size_t frames = f.frames(), joints = k.size();
  out.reference = reference;
  out.frames = frames;
  out.joints = joints;
  out.rotvec.resize(frames * joints);
  out.offset.resize(frames * joints);
  out.local_twist.resize(frames * joints);
  out.spatial_twist.resize(frames * joints);
  out.translated.clear();
  out.scaled.clear();
  std::vector<char> translated(joints, 0), scaled(joints, 0);
  const double offset_tol = kRestOffsetTolerance * height;
  std::vector<Vec3> previous(joints, Vec3(0.0)), previous_identity(joints, Vec3(0.0));
  std::vector<So3> world(joints);   // A_j at this frame: each joint's, read again by its children
  std::vector<JointRest> rest(joints);
  for (std::size_t j = 0; j < joints; ++j) rest[j] = joint_rest(k, j);
  for (std::size_t t = 0; t < frames; ++t) {
    for (int jj : k.order) {
      const auto j = static_cast<std::size_t>(jj);
      const int p = k.parent[j];
      const std::size_t e = f.at(t, j);
      const So3 a = world[j] = So3::from_quat(f.world_rotation[e]);  // normalised by from_quat
      const Vec3 c = f.world_position[e];
      So3 local = a;
      Vec3 offset = c;
      if (p >= 0) {
        const std::size_t pe = f.at(t, static_cast<std::size_t>(p));
        const So3 ap_inv = world[static_cast<std::size_t>(p)].inverse();  // k.order: the parent came first
        local = ap_inv * a;
        offset = ap_inv * (c - f.world_position[pe]);
        const Vec3 moved = offset - rest[j].offset;
        if (!translated[j] && glm::dot(moved, moved) > offset_tol * offset_tol) translated[j] = 1;
      }
      if (!scaled[j]) {  // once found, a joint is not checked again
        const Vec3 s = f.scale[e];
        if (std::abs(s.x - 1) > kRestOffsetTolerance || std::abs(s.y - 1) > kRestOffsetTolerance ||
            std::abs(s.z - 1) > kRestOffsetTolerance)
          scaled[j] = 1;
        if (!f.model_T_node.empty() && !same_similarity(f.model_T_node[e], rest[j].axes)) scaled[j] = 1;
      }
      const std::size_t o = out.at(t, j);
      out.offset[o] = offset;
      const So3 aligned = to_reference(PoseReference::world_aligned, rest[j], local);
      const Vec3 aligned_log = aligned.log();  // the spatial twist's rotation too (below)
      out.rotvec[o] = previous[j] =
          reference == PoseReference::world_aligned
              ? nearest_representative(aligned_log, previous[j])
              : nearest_rotation_vector(to_reference(reference, rest[j], local), previous[j]);
      // The identity reference's vector is the local twist's: computed once when they coincide.
      const Vec3 w = previous_identity[j] =
          reference == PoseReference::identity ? out.rotvec[o] : nearest_rotation_vector(local, previous_identity[j]);
      out.local_twist[o] = Twist{-glm::cross(w, offset), w};
      // M_j = W_j W_rest_j^-1, rigid: rotation A_j A_rest_j^-1, taking c_rest_j to c_j. For a
      // joint with a parent, M_p^-1 M_j is built without either motion: its rotation
      // A_rest_p A_p^-1 A_j A_rest_j^-1 is the world_aligned Q_j, and it takes c_rest_j to
      // M_p^-1 c_j = A_rest_p t_j + c_rest_p.
      if (p < 0) {
        const So3 m_rot = a * rest[j].world_inverse;
        out.spatial_twist[o] = Se3(m_rot, c - m_rot * rest[j].centre).log();
      } else {
        out.spatial_twist[o] =
            Se3(aligned, rest[j].parent_frame * offset + rest[j].parent_centre - aligned * rest[j].centre)
                .log(aligned_log);
      }
    }
  }
  for (std::size_t j = 0; j < joints; ++j) {
    if (translated[j]) out.translated.push_back(static_cast<int>(j));
    if (scaled[j]) out.scaled.push_back(static_cast<int>(j));
  }
}

namespace {

// Whether scale channel `c` of `clip` can change its node's scale: a key (for CUBICSPLINE, a key
// or a tangent) leaves the node's rest scale by more than kRestOffsetTolerance (relative). Blender
// writes a scale channel of ones on every bone of a mocap clip; those change nothing.
bool scale_moves(const Scene& scene, const Animation& clip, const Channel& c) {
  const Node& node = scene.node(c.node);
  if (node.matrix || c.sampler < 0 || static_cast<std::size_t>(c.sampler) >= clip.samplers.size()) return true;
  const Sampler& s = clip.samplers[static_cast<std::size_t>(c.sampler)];
  if (s.components != 3) return true;
  const bool cubic = s.interpolation == Interpolation::cubic_spline;
  for (std::size_t k = 0; k < s.key_count(); ++k) {
    const double* key = s.values.data() + k * s.stride();
    for (int i = 0; i < 3; ++i) {
      const double rest = node.scale[i];
      if (std::abs(s.value(k)[static_cast<std::size_t>(i)] - rest) > kRestOffsetTolerance * std::abs(rest)) return true;
      if (cubic && (key[i] != 0 || key[6 + i] != 0)) return true;  // in- and out-tangents
    }
  }
  return false;
}

}  // namespace

ClipFrameParts pose_coordinate_parts(const Scene& scene, const Animation* clip, const Skeleton& k) {
  ClipFrameParts parts{.world_matrices = false, .world_rotations = true};
  if (!clip) return parts;
  std::vector<char> at_or_above(scene.nodes.size(), 0);  // a joint, or a node above one
  for (NodeId n : k.nodes)
    for (NodeId up = n; up.valid() && !at_or_above[static_cast<std::size_t>(up.value)];
         up = scene.node(up).parent)
      at_or_above[static_cast<std::size_t>(up.value)] = 1;
  for (const Channel& c : clip->channels)
    if (c.path == Path::scale && c.node.valid() && static_cast<std::size_t>(c.node.value) < at_or_above.size() &&
        at_or_above[static_cast<std::size_t>(c.node.value)] && scale_moves(scene, *clip, c))
      parts.world_matrices = true;
  return parts;
}

void poe_motions(const Skeleton& k, const PoseCoordinates& coords, std::size_t frame,
                 std::vector<Se3>& motion) {
  motion.resize(k.size());
  for (int jj : k.order) {
    const auto j = static_cast<std::size_t>(jj);
    const Se3 step = Se3::exp(coords.spatial_twist[coords.at(frame, j)]);
    motion[j] = k.parent[j] < 0 ? step : motion[static_cast<std::size_t>(k.parent[j])] * step;
  }
}

}  // namespace skelpipe
