// check_quality: the animation-quality and policy checks of `validate` (stages/validate.h), run on
// the Scene. Each rule, its tolerances and the shape of its findings. Lengths are model units
// (metres): a local offset is measured through its parent's rest model transform, so an armature
// node scaled by 0.01 (centimetre joints, PAB_*) gets the same tolerance in metres as any other.
//
// Per channel (path "animations[A].channels[C]"; one finding per channel and code, naming the worst
// or first offending keys and how many there are, so a bad 7200-key channel is one line):
//  QUATERNION_HEMISPHERE_FLIP  LINEAR or CUBICSPLINE rotation whose neighbouring key values (as
//      4-vectors, normalised) have dot < -kFlipDot. STEP never interpolates, so has no flips.
//  ROTATION_STEP_TOO_LARGE  the rotation between neighbouring keys, 2 acos(|dot|) (q ~ -q), is
//      above max_step_deg (+ kBoundaryRad). Every interpolation: a STEP track pops by that much.
//  REDUNDANT_KEYS  one finding per run of >= max(3, redundant_run) consecutive keys equal to the
//      run's first key (kKeyEqualTolerance; rotations up to sign except CUBICSPLINE, whose tangents
//      inside the run must also be flat). Every path, weights included.
//  JOINT_SCALE_ANIMATED  scale channel on a skin joint with a key (or CUBICSPLINE tangent) away
//      from the node's rest scale by more than kScaleTolerance (relative). A channel that only
//      repeats the rest scale (baked exports write one for every bone) is no finding.
//  BONE_LENGTH_ANIMATED  translation channel on a joint whose parent is a joint of a skin holding
//      it, with a key whose length differs from the rest translation's length by more than
//      bone_length_tolerance_m. Exempt: the topmost joint of a chain whose translation moves (no
//      joint above it has a translation channel that moves by more than the tolerance). It
//      carries the skeleton's motion, like Fox's b_Hip_01 below a static root bone; the joints
//      below it have fixed offsets in a rigid skeleton.
//  ANIMATION_TARGET_NOT_JOINT  a translation/rotation/scale channel on a node that is no skin's
//      joint but lies strictly between joints of one skin (a joint of skin S is a proper ancestor
//      and another joint of S a proper descendant): it moves the joints below it without being
//      part of the skeleton (exporter helper or pivot nodes). Armature roots above every joint and
//      props or sockets below the joints are not inside, and neither is a node between two skins.
// Per animation:
//  KEYS_OFF_RATE  (expect_fps > 0) key times t with (t - t0) * fps off an integer by more than
//      kOffRateFrames plus float32 rounding of t and t0, t0 being the animation's first key (glTF
//      clips often start at frame 1, t0 = 1/fps; a constant offset of the whole clip is fine, a
//      channel off the others' grid is not). One finding per animation: its path the first
//      offending channel, its message the first offending key and the totals.
//  ANIMATION_TOO_SHORT / TOO_LONG  (min/max_duration_s > 0) duration = the last key time over
//      every channel, pass-through ones (KHR_animation_pointer) included (io::clip_times(), the
//      number `inspect` and `sample` show: the clip plays from t = 0), with kDurationToleranceS
//      slack. Path "animations[A]". An animation without any key is skipped.
//  ANIMATION_NAME_MISMATCH  the name does not match animation_name_pattern ("animations[A]").
// Per skin (path "skins[S]"):
//  SKIN_IBM_REST_MISMATCH  for each joint with an ancestor joint in the same skin (the nearest
//      one, A; normally its parent): the bind-pose transform A_T_joint = IBM_A * IBM_joint^-1
//      against the rest-pose one (the rest local transforms from A down to the joint).
//      Translation off by more than ibm_tolerance_m, rotation by more than ibm_tolerance_deg, or
//      scale by more than kIbmScaleTolerance (relative) is a mismatch. One finding per skin: how
//      many joints mismatch and the worst one (largest offset relative to its tolerance).
//      Roots of the skin are not compared: only relative bind transforms affect skinning.
//  SKIN_TOO_MANY_JOINTS  (max_joints > 0) more joints than max_joints.
// Per file (path "skins"; only with skins):
//  RIG_SIZE_IMPLAUSIBLE  skeleton_height() (sample/pose.h: the joints' rest pose) above
//      max_rig_height_m or below min_rig_height_m (0: that side off). The message gives the
//      height and the likely unit: of centimetres and millimetres the one that brings the rig
//      nearest to 1 m (Fox: 60.7 "m" tall, so centimetres and 0.607 m).
// Other:
//  JOINT_NAME_MISMATCH  each joint node (once, even when in two skins), path "nodes[N]".
//  ANIMATION_MISSING  a name of required_animations no animation has, path "animations".
// Patterns are ECMAScript regexes matched against the whole name (std::regex_match), compiled
// once per call; an invalid or empty pattern skips its check.
//
// Cost: one pass over each sampler's keys per check that applies to it (a few ns per key, no
// allocation per key), the rest pose's world transforms once, no evaluation of the animation.

#include "skelpipe/stages/validate.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "skelpipe/math/quat.h"
#include "skelpipe/math/so3.h"
#include "skelpipe/math/transform.h"
#include "skelpipe/model/hierarchy.h"
#include "skelpipe/sample/pose.h"

namespace skelpipe {
namespace {

// Two keys are equal when every component differs by at most this, relative to the larger
// magnitude once that exceeds 1 (rotations: the 4-vector distance up to sign, ~2e-6 rad). float32
// keys that an exporter baked from one value are bit-identical; 1e-6 also absorbs the noise of a
// bake that recomputes the same pose every frame (PAB_*: ~1e-7).
constexpr double kKeyEqualTolerance = 1e-6;
// A scale key equals the rest scale within this, relative: 0.1%, 2 mm on a 2 m character, not
// visible; UnassignedSkeleton's bone_2 wobbles by 0.03% (bake noise), far below a real squash.
constexpr double kScaleTolerance = 1e-3;
// The bind-pose scale of a joint equals its rest scale within this, relative.
constexpr double kIbmScaleTolerance = 1e-3;
// A key is on the expect_fps grid when it is within this many frames of it (plus float32
// rounding of the times, which grows with t: 2 ulp of t and of t0).
constexpr double kOffRateFrames = 1e-3;
constexpr double kFloat32Epsilon = 1.0 / (1 << 23);
// Slack on min/max_duration_s: float32 key times of a clip meant to last exactly 1.3333 s.
constexpr double kDurationToleranceS = 1e-4;
// Neighbouring rotation keys flip hemisphere when dot < -this. At |dot| <= 1e-6 the two keys are
// 180 degrees apart (to 1e-4 deg): neither arc is the short one, and ROTATION_STEP_TOO_LARGE
// already reports the step.
constexpr double kFlipDot = 1e-6;
// A threshold compared with a measured value counts as met at equality; this keeps a value
// computed to the threshold from being reported for its rounding (steps of exactly 60 degrees).
constexpr double kBoundaryRad = 1e-9;
constexpr double kBoundaryM = 1e-12;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Shortest text that reads back as the value a user typed: 60, 0.001, 1.5.
std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string vec_text(const double* v, std::size_t n) {
  std::string s = "(";
  for (std::size_t i = 0; i < n; ++i) s += (i ? ", " : "") + number(v[i]);
  return s + ")";
}

std::string index_path(const char* array, std::size_t i) {
  return std::string(array) + "[" + std::to_string(i) + "]";
}

// `"LeftArm" (nodes[12])`, or `nodes[12]` for an unnamed node.
std::string node_label(const Scene& scene, NodeId id) {
  const std::string at = index_path("nodes", static_cast<std::size_t>(id.value));
  const std::string& name = scene.node(id).name;
  return name.empty() ? at : "\"" + name + "\" (" + at + ")";
}

std::string animation_label(const Animation& a) {
  return a.name.empty() ? std::string("unnamed animation") : "animation \"" + a.name + "\"";
}

std::string skin_label(const Skin& skin) {
  return skin.name.empty() ? std::string("unnamed skin") : "skin \"" + skin.name + "\"";
}

std::string time_text(double t) { return fixed(t, 4); }

// "key 5 (t=0.1667)" or "keys 41-42 (t=1.3667-1.4000)".
std::string keys_text(const Sampler& s, std::size_t first, std::size_t last) {
  if (first == last)
    return "key " + std::to_string(first) + " (t=" + time_text(s.times[first]) + ")";
  return "keys " + std::to_string(first) + "-" + std::to_string(last) +
         " (t=" + time_text(s.times[first]) + "-" + time_text(s.times[last]) + ")";
}

// The node's rest local transform parent_T_node (its matrix when the file gives one).
Mat4 rest_local(const Node& n) {
  return n.matrix ? *n.matrix : compose_trs(n.translation, n.rotation, n.scale);
}

// Squared model length of a local offset v: |M v|^2 = v^T G v with G = M^T M, M the linear part
// of the parent's rest model_T_parent. Six numbers, no square root per key.
struct Metric {
  double xx, yy, zz, xy, xz, yz;
  explicit Metric(const Mat3& m) {
    const Mat3 g = glm::transpose(m) * m;
    xx = g[0][0], yy = g[1][1], zz = g[2][2];
    xy = 2 * g[1][0], xz = 2 * g[2][0], yz = 2 * g[2][1];
  }
  double operator()(double x, double y, double z) const {
    return xx * x * x + yy * y * y + zz * z * z + xy * x * y + xz * x * z + yz * y * z;
  }
};

// What the per-channel checks need to know about the scene, computed once per call.
struct SceneFacts {
  std::vector<bool> joint;            // a joint of some skin
  std::vector<bool> parent_is_joint;  // a joint whose parent is a joint of a skin holding both
  // For a node strictly inside a skinned hierarchy (see ANIMATION_TARGET_NOT_JOINT): the skin,
  // else -1; with a joint above it and one below it, for the message.
  std::vector<int> inside_skin;
  std::vector<NodeId> joint_above, joint_below;
  // Rest-pose model_T_node. Tolerances in metres apply to local offsets through the parent's
  // linear part: an armature node scaled by 0.01 makes the joints' local units centimetres.
  std::vector<Mat4> rest_world;

  // A local offset of node `i` (in its parent's frame) measured in model units (metres).
  double model_length(std::size_t i, const Vec3& local, const Scene& scene) const {
    const NodeId p = scene.nodes[i].parent;
    return p.valid() ? glm::length(Mat3(rest_world[static_cast<std::size_t>(p.value)]) * local)
                     : glm::length(local);
  }
  Metric parent_metric(std::size_t i, const Scene& scene) const;
};

Metric SceneFacts::parent_metric(std::size_t i, const Scene& scene) const {
  const NodeId p = scene.nodes[i].parent;
  return Metric(p.valid() ? Mat3(rest_world[static_cast<std::size_t>(p.value)]) : Mat3(1.0));
}

SceneFacts scene_facts(const Scene& scene) {
  const std::size_t n = scene.nodes.size();
  SceneFacts f;
  f.joint.assign(n, false);
  f.parent_is_joint.assign(n, false);
  f.inside_skin.assign(n, -1);
  f.joint_above.assign(n, NodeId());
  f.joint_below.assign(n, NodeId());
  const std::vector<NodeId> order = topological_order(scene);
  std::vector<bool> in_skin(n, false);
  std::vector<NodeId> above(n), below(n);  // nearest joint of this skin above / one below
  for (std::size_t s = 0; s < scene.skins.size(); ++s) {
    const Skin& skin = scene.skins[s];
    bool any = false;
    for (NodeId j : skin.joints)
      if (j.valid() && static_cast<std::size_t>(j.value) < n) {
        in_skin[static_cast<std::size_t>(j.value)] = true;
        f.joint[static_cast<std::size_t>(j.value)] = true;
        any = true;
      }
    if (!any) continue;
    // Parents first: the nearest joint strictly above each node.
    for (NodeId id : order) {
      const auto i = static_cast<std::size_t>(id.value);
      const NodeId p = scene.node(id).parent;
      if (!p.valid()) {
        above[i] = NodeId();
        continue;
      }
      const auto pi = static_cast<std::size_t>(p.value);
      above[i] = in_skin[pi] ? p : above[pi];
      if (in_skin[i] && in_skin[pi]) f.parent_is_joint[i] = true;
    }
    // Children first: some joint strictly below each node.
    std::fill(below.begin(), below.end(), NodeId());
    for (auto it = order.rbegin(); it != order.rend(); ++it) {
      const auto i = static_cast<std::size_t>(it->value);
      const NodeId p = scene.node(*it).parent;
      if (!p.valid()) continue;
      const auto pi = static_cast<std::size_t>(p.value);
      if (!below[pi].valid()) below[pi] = in_skin[i] ? *it : below[i];
    }
    for (std::size_t i = 0; i < n; ++i)
      if (f.inside_skin[i] < 0 && above[i].valid() && below[i].valid()) {
        f.inside_skin[i] = static_cast<int>(s);
        f.joint_above[i] = above[i];
        f.joint_below[i] = below[i];
      }
    for (NodeId j : skin.joints)
      if (j.valid() && static_cast<std::size_t>(j.value) < n)
        in_skin[static_cast<std::size_t>(j.value)] = false;
  }
  // Joints themselves are never "not a joint".
  for (std::size_t i = 0; i < n; ++i)
    if (f.joint[i]) f.inside_skin[i] = -1;
  PoseSampler rest(scene, nullptr);
  Pose pose;
  rest.sample(0, pose);
  rest.world_transforms(pose, f.rest_world);
  return f;
}

// One channel being checked: where it is and how to name it.
struct ChannelRef {
  const Scene& scene;
  const Animation& animation;
  const Channel& channel;
  const Sampler& sampler;
  std::string path;  // "animations[A].channels[C]"

  // `animation "walk", "Hips" (nodes[3]) rotation`.
  std::string label() const {
    return animation_label(animation) + ", " + node_label(scene, channel.node) + " " +
           std::string(to_string(channel.path));
  }
};

// The hot loops below read keys as raw doubles: over a 1.44M-key clip a call per key (span,
// Quat factory, out-of-line dot) is most of the run time.
const double* key_value(const Sampler& s, std::size_t k) {
  return s.values.data() + k * s.stride() +
         (s.interpolation == Interpolation::cubic_spline ? static_cast<std::size_t>(s.components)
                                                         : 0u);
}

// Euclidean dot product of two keys' values; for rotations the 4-vector dot() of quat.h.
double key_dot(const double* a, const double* b, std::size_t n) {
  double d = 0;
  for (std::size_t c = 0; c < n; ++c) d += a[c] * b[c];
  return d;
}

// Two unit quaternions are within 4-vector distance kKeyEqualTolerance up to sign (as
// same_rotation()) iff |dot| >= 1 - tol^2 / 2; squared, and for keys not exactly unit:
// dot^2 >= kSameRotationDot2 * |a|^2 |b|^2.
constexpr double kSameRotationDot2 = (1 - kKeyEqualTolerance * kKeyEqualTolerance / 2) *
                                     (1 - kKeyEqualTolerance * kKeyEqualTolerance / 2);

bool same_values(const double* a, const double* b, std::size_t n) {
  for (std::size_t c = 0; c < n; ++c) {
    const double diff = std::abs(a[c] - b[c]);
    if (diff > kKeyEqualTolerance &&
        diff > kKeyEqualTolerance * std::max(std::abs(a[c]), std::abs(b[c])))
      return false;
  }
  return true;
}

// CUBICSPLINE: whether the segment from key k - 1 to k is flat given equal values. Appendix C
// scales the tangents by the key spacing: m * dt is how far they bend the segment (at most 4/27
// of it), so that is what must stay within the tolerance.
bool flat_segment(const Sampler& s, std::size_t k, const double* value) {
  const std::size_t comps = static_cast<std::size_t>(s.components);
  const double dt = s.times[k] - s.times[k - 1];
  const double* out_prev = s.values.data() + (k - 1) * s.stride() + 2 * comps;
  const double* in_k = s.values.data() + k * s.stride();
  for (std::size_t c = 0; c < comps; ++c) {
    const double tol = kKeyEqualTolerance * std::max(1.0, std::abs(value[c]));
    if (std::abs(out_prev[c]) * dt > tol || std::abs(in_k[c]) * dt > tol) return false;
  }
  return true;
}

// REDUNDANT_KEYS: runs of keys equal to the run's first key (not to their neighbour, so a slow
// drift is no run). Rotations compare up to sign except CUBICSPLINE, whose Hermite curve runs
// through the components as stored; CUBICSPLINE also needs the segments inside the run flat.
// Returns whether the whole sampler is one run: constant, every key equal to key 0.
bool check_redundant(const ChannelRef& ref, const ValidateRules& rules, Findings& findings) {
  const Sampler& s = ref.sampler;
  // Fewer than 3 equal keys have none inside that could go (the rules loader asks for >= 3).
  const std::size_t min_run = static_cast<std::size_t>(std::max(3, rules.redundant_run));
  const std::size_t n = s.key_count(), comps = static_cast<std::size_t>(s.components);
  const bool cubic = s.interpolation == Interpolation::cubic_spline;
  const bool up_to_sign = ref.channel.path == Path::rotation && comps == 4 && !cubic;
  auto report = [&](std::size_t first, std::size_t last) {
    const std::size_t run = last - first + 1;
    findings.add("REDUNDANT_KEYS", ref.path,
                 ref.label() + ": " + keys_text(s, first, last) + ": " + std::to_string(run) +
                     " identical keys; the " + std::to_string(run - 2) + " inside change nothing");
  };
  const std::size_t stride = s.stride();
  std::size_t first = 0;
  const double* first_v = key_value(s, 0);
  const double* v = first_v;
  double first_n2 = up_to_sign ? key_dot(first_v, first_v, 4) : 0;
  for (std::size_t k = 1; k < n; ++k) {
    v += stride;
    bool same;
    if (up_to_sign) {
      const double d = key_dot(first_v, v, 4);
      same = d * d >= kSameRotationDot2 * first_n2 * key_dot(v, v, 4);
    } else {
      same = same_values(first_v, v, comps);
    }
    if (same && cubic) same = flat_segment(s, k, first_v);
    if (same) continue;
    if (k - first >= min_run) report(first, k - 1);
    first = k;
    first_v = v;
    if (up_to_sign) first_n2 = key_dot(v, v, 4);
  }
  if (n - first >= min_run) report(first, n - 1);
  return first == 0;
}

void check_rotation(const ChannelRef& ref, const ValidateRules& rules, Findings& findings) {
  const Sampler& s = ref.sampler;
  if (s.components != 4 || s.key_count() < 2) return;
  const bool check_flips = s.interpolation != Interpolation::step;
  const double max_step_rad = rules.max_step_deg / kRadToDeg;
  // angle > max_step  <=>  |cos(angle / 2)| < cos(max_step / 2) with cos(angle / 2) the dot of
  // the unit keys: no acos per key. CUBICSPLINE values need not be unit (Appendix C normalises
  // the curve), so the dot d is compared squared against |a|^2 |b|^2: no division or root either.
  const double cos_half_max = std::cos(std::min(max_step_rad + kBoundaryRad, std::numbers::pi) / 2);
  const double cos2_half_max = cos_half_max * cos_half_max;
  std::size_t flips = 0, first_flip = 0, steps = 0, worst_step = 0;
  double first_flip_dot = 0, worst_cos2 = 2;
  const std::size_t stride = s.stride();
  const double* prev = key_value(s, 0);
  double prev_n2 = key_dot(prev, prev, 4);
  for (std::size_t k = 1; k < s.key_count(); ++k) {
    const double* q = prev + stride;
    const double n2 = key_dot(q, q, 4);
    const double d = key_dot(prev, q, 4);
    const double n2n2 = prev_n2 * n2;
    if (check_flips && d < 0 && d * d > kFlipDot * kFlipDot * n2n2 && flips++ == 0) {
      first_flip = k;
      first_flip_dot = d / std::sqrt(n2n2);
    }
    if (d * d < cos2_half_max * n2n2) {
      ++steps;
      const double cos2 = d * d / n2n2;
      if (cos2 < worst_cos2) {
        worst_cos2 = cos2;
        worst_step = k;
      }
    }
    prev = q;
    prev_n2 = n2;
  }
  if (flips > 0) {
    std::string m = ref.label() + ": " + keys_text(s, first_flip - 1, first_flip) +
                    ": quaternions in opposite hemispheres (dot " + fixed(first_flip_dot, 3) + ")";
    m += s.interpolation == Interpolation::cubic_spline
             ? ": the spline interpolates components and takes the long way round"
             : ": engines that lerp components take the long way round";
    if (flips > 1) m += "; " + std::to_string(flips) + " such pairs in this channel";
    findings.add("QUATERNION_HEMISPHERE_FLIP", ref.path, std::move(m));
  }
  if (steps > 0) {
    const double deg = 2 * std::acos(std::min(1.0, std::sqrt(worst_cos2))) * kRadToDeg;
    std::string m = ref.label() + ": " + keys_text(s, worst_step - 1, worst_step) +
                    ": rotation turns " + fixed(deg, 1) + " deg, above max_step_deg " +
                    number(rules.max_step_deg);
    if (steps > 1) m += " (the largest of " + std::to_string(steps) + " such steps)";
    findings.add("ROTATION_STEP_TOO_LARGE", ref.path, std::move(m));
  }
}

// `constant`: every key equals key 0 within kKeyEqualTolerance (check_redundant), far inside
// kScaleTolerance, so key 0 speaks for all (a baked 1.0 on every joint of a long clip).
void check_joint_scale(const ChannelRef& ref, bool constant, Findings& findings) {
  const Sampler& s = ref.sampler;
  if (s.components != 3) return;
  const Vec3& rest = ref.scene.node(ref.channel.node).scale;
  const double scale[3] = {std::max(1.0, std::abs(rest.x)), std::max(1.0, std::abs(rest.y)),
                           std::max(1.0, std::abs(rest.z))};
  const bool cubic = s.interpolation == Interpolation::cubic_spline;
  const std::size_t n = s.key_count(), stride = s.stride();
  std::size_t off = 0, worst = 0;
  double worst_dev = 0;
  for (std::size_t k = 0; k < (constant ? 1 : n); ++k) {
    const double* key = s.values.data() + k * stride;  // CUBICSPLINE: in-tangent, value, out
    const double* v = cubic ? key + 3 : key;
    // Deviation from rest relative to max(1, |rest|); for CUBICSPLINE also the tangents times
    // the key spacing (how far they bend the curve, see flat_segment).
    const double dt_in = cubic && k > 0 ? s.times[k] - s.times[k - 1] : 0;
    const double dt_out = cubic && k + 1 < n ? s.times[k + 1] - s.times[k] : 0;
    double dev = 0;
    for (std::size_t c = 0; c < 3; ++c) {
      dev = std::max(dev, std::abs(v[c] - rest[static_cast<glm::length_t>(c)]) / scale[c]);
      if (cubic)
        dev = std::max(
            {dev, std::abs(key[c]) * dt_in / scale[c], std::abs(key[6 + c]) * dt_out / scale[c]});
    }
    if (dev > kScaleTolerance) {
      ++off;
      if (dev > worst_dev) {
        worst_dev = dev;
        worst = k;
      }
    }
  }
  if (off == 0) return;
  if (constant) off = n;
  const double rest_v[3] = {rest.x, rest.y, rest.z};
  findings.add("JOINT_SCALE_ANIMATED", ref.path,
               ref.label() + ": " + std::to_string(off) + " of " + std::to_string(s.key_count()) +
                   " keys differ from the rest scale " + vec_text(rest_v, 3) + "; the most at " +
                   keys_text(s, worst, worst) + ": " + vec_text(s.value(worst).data(), 3));
}

// The translation channels of one animation by target node, and which of them move the node (see
// check_bone_length). Sized once per call; entries an animation set are reset after it.
struct Translations {
  std::vector<int> sampler;        // per node: index into Animation::samplers, -1 for none
  std::vector<signed char> moves;  // per node: -1 not computed yet, 0 or 1
};

// Whether the translation channel on node i moves it by more than `tol_m` (model units) from its
// first key at some key.
bool translation_moves(const Sampler& s, std::size_t i, double tol_m, const Scene& scene,
                       const SceneFacts& facts) {
  if (s.components != 3 || s.key_count() == 0 || s.values.size() != s.key_count() * s.stride())
    return false;
  const Metric length2 = facts.parent_metric(i, scene);
  const std::size_t stride = s.stride();
  const double* v0 = key_value(s, 0);
  const double* v = v0;
  for (std::size_t k = 1; k < s.key_count(); ++k) {
    v += stride;
    if (length2(v[0] - v0[0], v[1] - v0[1], v[2] - v0[2]) > tol_m * tol_m) return true;
  }
  return false;
}

// Whether some joint above node i has its translation moved by `animation`. The topmost joint of
// a chain whose translation moves carries the whole skeleton's motion (Fox's b_Hip_01 below a
// static root bone): its offset from the root bone is no bone that stretches.
bool joint_above_moves(const ChannelRef& ref, const SceneFacts& facts, double tol_m,
                       Translations& tr) {
  const Scene& scene = ref.scene;
  NodeId a = scene.node(ref.channel.node).parent;
  for (std::size_t steps = 0; a.valid() && steps < scene.nodes.size(); ++steps) {
    const auto i = static_cast<std::size_t>(a.value);
    if (facts.joint[i] && tr.sampler[i] >= 0) {
      if (tr.moves[i] < 0)
        tr.moves[i] =
            translation_moves(ref.animation.samplers[static_cast<std::size_t>(tr.sampler[i])], i,
                              tol_m, scene, facts);
      if (tr.moves[i] > 0) return true;
    }
    a = scene.node(a).parent;
  }
  return false;
}

// `constant`: as for check_joint_scale (kKeyEqualTolerance is far inside any length tolerance).
void check_bone_length(const ChannelRef& ref, bool constant, const ValidateRules& rules,
                       const SceneFacts& facts, Translations& tr, Findings& findings) {
  const Sampler& s = ref.sampler;
  if (s.components != 3) return;
  const auto node = static_cast<std::size_t>(ref.channel.node.value);
  const double rest = facts.model_length(node, ref.scene.nodes[node].translation, ref.scene);
  const double tol = rules.bone_length_tolerance_m + kBoundaryM;
  // Keys inside the band (rest - tol, rest + tol) need no square root.
  const Metric length2 = facts.parent_metric(node, ref.scene);
  const double lo = std::max(0.0, rest - tol), hi = rest + tol;
  const double lo2 = rest > tol ? lo * lo : -1.0, hi2 = hi * hi;
  std::size_t off = 0, worst = 0;
  double worst_dev = 0, worst_len = rest;
  const std::size_t stride = s.stride();
  const double* v = key_value(s, 0) - stride;
  for (std::size_t k = 0; k < (constant ? 1 : s.key_count()); ++k) {
    v += stride;
    const double len2 = length2(v[0], v[1], v[2]);
    if (len2 > lo2 && len2 < hi2) continue;
    const double len = std::sqrt(std::max(0.0, len2));
    const double dev = std::abs(len - rest);
    if (dev > tol) {
      ++off;
      if (dev > worst_dev) {
        worst_dev = dev;
        worst = k;
        worst_len = len;
      }
    }
  }
  if (off == 0 || !joint_above_moves(ref, facts, tol, tr)) return;
  if (constant) off = s.key_count();
  findings.add("BONE_LENGTH_ANIMATED", ref.path,
               ref.label() + ": " + keys_text(s, worst, worst) + ": bone length " +
                   fixed(worst_len, 4) + " m against " + fixed(rest, 4) + " m at rest, off by " +
                   fixed(worst_dev, 4) + " m, above bone_length_tolerance_m " +
                   number(rules.bone_length_tolerance_m) + " (" + std::to_string(off) + " of " +
                   std::to_string(s.key_count()) + " keys)");
}

void check_target(const ChannelRef& ref, const SceneFacts& facts, Findings& findings) {
  if (ref.channel.path == Path::weights) return;
  const auto i = static_cast<std::size_t>(ref.channel.node.value);
  const int skin = facts.inside_skin[i];
  if (skin < 0) return;
  findings.add("ANIMATION_TARGET_NOT_JOINT", ref.path,
               ref.label() + ": the node is not a joint of " +
                   skin_label(ref.scene.skins[static_cast<std::size_t>(skin)]) + " (skins[" +
                   std::to_string(skin) + "]) but lies between its joints " +
                   node_label(ref.scene, facts.joint_above[i]) + " and " +
                   node_label(ref.scene, facts.joint_below[i]) +
                   ", so it moves the joints below it outside the skeleton");
}

// KEYS_OFF_RATE, gathered over the channels of one animation.
struct OffRate {
  std::size_t channels = 0, keys = 0;
  std::string first_path, first_text;
};

void check_rate(const ChannelRef& ref, double t0, double fps, OffRate& out) {
  const Sampler& s = ref.sampler;
  std::size_t off = 0, first = 0;
  double first_frames = 0;
  for (std::size_t k = 0; k < s.key_count(); ++k) {
    const double t = s.times[k];
    const double frames = (t - t0) * fps;  // >= 0: t0 is the animation's first key
    // Round by truncation (std::nearbyint is a library call per key); from 2^52 on every double
    // is an integer, and the float32 term of the tolerance is larger than a frame long before.
    const double nearest =
        frames < 0x1p52 ? static_cast<double>(static_cast<std::int64_t>(frames + 0.5)) : frames;
    const double dev = std::abs(frames - nearest);
    const double tol = kOffRateFrames + 2 * kFloat32Epsilon * (std::abs(t) + std::abs(t0)) * fps;
    if (dev > tol && off++ == 0) {
      first = k;
      first_frames = dev;
    }
  }
  if (off == 0) return;
  if (out.channels++ == 0) {
    out.first_path = ref.path;
    out.first_text = ref.label() + ": " + keys_text(s, first, first) + " is " +
                     fixed(first_frames, 3) + " frames off the " + number(fps) +
                     " fps grid that starts at the animation's first key (t=" + time_text(t0) + ")";
  }
  out.keys += off;
}

// SKIN_IBM_REST_MISMATCH for one skin. `joint_of` (one entry per node, all -1) is scratch space,
// left all -1 again.
void check_ibm(const Scene& scene, const SceneFacts& facts, std::size_t skin_index,
               const ValidateRules& rules, std::vector<int>& joint_of, Findings& findings) {
  const Skin& skin = scene.skins[skin_index];
  const std::size_t n = scene.nodes.size();
  if (skin.inverse_bind_matrices.size() != skin.joints.size()) return;
  for (NodeId j : skin.joints)
    if (!j.valid() || static_cast<std::size_t>(j.value) >= n) return;
  for (std::size_t k = skin.joints.size(); k-- > 0;)  // backwards: the first occurrence wins
    joint_of[static_cast<std::size_t>(skin.joints[k].value)] = static_cast<int>(k);
  const double tol_m = rules.ibm_tolerance_m + kBoundaryM;
  const double tol_rad = rules.ibm_tolerance_deg / kRadToDeg + kBoundaryRad;
  std::size_t mismatches = 0, compared = 0;
  double worst_ratio = -1;
  std::string worst_text;
  for (std::size_t k = 0; k < skin.joints.size(); ++k) {
    const NodeId j = skin.joints[k];
    // The nearest ancestor joint of this skin, and the rest transform from it down to j.
    Mat4 rest = rest_local(scene.node(j));
    NodeId a = scene.node(j).parent;
    for (std::size_t steps = 0; a.valid() && steps < n; ++steps) {
      if (joint_of[static_cast<std::size_t>(a.value)] >= 0) break;
      rest = rest_local(scene.node(a)) * rest;
      a = scene.node(a).parent;
    }
    if (!a.valid() || joint_of[static_cast<std::size_t>(a.value)] < 0) continue;
    const auto ka = static_cast<std::size_t>(joint_of[static_cast<std::size_t>(a.value)]);
    const Mat4& ibm_j = skin.inverse_bind_matrices[k];
    if (!(std::abs(glm::determinant(ibm_j)) > 0)) continue;  // singular: nothing to compare
    const Mat4 bind = skin.inverse_bind_matrices[ka] * glm::inverse(ibm_j);
    ++compared;
    // The offset in A's frame, measured in model units.
    const double dt = glm::length(Mat3(facts.rest_world[static_cast<std::size_t>(a.value)]) *
                                  (Vec3(bind[3]) - Vec3(rest[3])));
    double dr = 0, ds = 0;
    const std::optional<Trs> rest_trs = decompose_trs(rest), bind_trs = decompose_trs(bind);
    if (rest_trs && bind_trs) {
      dr = (So3::from_quat(rest_trs->rotation).inverse() * So3::from_quat(bind_trs->rotation))
               .angle();
      for (glm::length_t c = 0; c < 3; ++c)
        ds = std::max(ds, std::abs(bind_trs->scale[c] - rest_trs->scale[c]) /
                              std::max(std::abs(rest_trs->scale[c]), 1e-12));
    }
    if (dt <= tol_m && dr <= tol_rad && ds <= kIbmScaleTolerance) continue;
    ++mismatches;
    const double ratio = std::max(
        {dt / std::max(tol_m, 1e-300), dr / std::max(tol_rad, 1e-300), ds / kIbmScaleTolerance});
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst_text = node_label(scene, j) + ": its bind pose relative to " + node_label(scene, a) +
                   " differs from the rest pose by " + fixed(dt, 4) + " m and " +
                   fixed(dr * kRadToDeg, 2) + " deg";
      if (ds > kIbmScaleTolerance) worst_text += ", scale by " + fixed(ds * 100, 2) + "%";
    }
  }
  for (NodeId j : skin.joints) joint_of[static_cast<std::size_t>(j.value)] = -1;
  if (mismatches == 0) return;
  findings.add("SKIN_IBM_REST_MISMATCH", index_path("skins", skin_index),
               skin_label(skin) + ": " + std::to_string(mismatches) + " of " +
                   std::to_string(compared) +
                   " joints' inverse bind matrices disagree with the rest pose (above "
                   "ibm_tolerance_m " +
                   number(rules.ibm_tolerance_m) + " or ibm_tolerance_deg " +
                   number(rules.ibm_tolerance_deg) + "); the worst is " + worst_text);
}

std::optional<std::regex> compile(const std::string& pattern) {
  if (pattern.empty()) return std::nullopt;
  try {
    return std::regex(pattern, std::regex::ECMAScript);
  } catch (const std::regex_error&) {
    return std::nullopt;  // the rules loader rejects it with a message; here: skip the check
  }
}

bool matches(const std::regex& re, const std::string& name) {
  try {
    return std::regex_match(name, re);
  } catch (const std::regex_error&) {  // complexity or stack limits on a pathological pattern
    return true;
  }
}

void check_policy(const Scene& scene, const io::Asset& asset, const ValidateRules& rules,
                  Findings& findings) {
  const std::optional<std::regex> animation_re = compile(rules.animation_name_pattern);
  for (std::size_t a = 0; a < scene.animations.size(); ++a) {
    const Animation& anim = scene.animations[a];
    const std::string path = index_path(
        "animations", anim.source_index >= 0 ? static_cast<std::size_t>(anim.source_index) : a);
    const io::ClipTimes times = io::clip_times(asset, anim);
    const bool known_duration = times.has_keys;
    const double duration = times.duration();
    if (known_duration && rules.min_duration_s > 0 &&
        duration < rules.min_duration_s - kDurationToleranceS)
      findings.add("ANIMATION_TOO_SHORT", path,
                   animation_label(anim) + " lasts " + fixed(duration, 4) +
                       " s (last key time), below min_duration_s " + number(rules.min_duration_s));
    if (known_duration && rules.max_duration_s > 0 &&
        duration > rules.max_duration_s + kDurationToleranceS)
      findings.add("ANIMATION_TOO_LONG", path,
                   animation_label(anim) + " lasts " + fixed(duration, 4) +
                       " s (last key time), above max_duration_s " + number(rules.max_duration_s));
    if (animation_re && !matches(*animation_re, anim.name))
      findings.add("ANIMATION_NAME_MISMATCH", path,
                   animation_label(anim) + " does not match animation_name_pattern \"" +
                       rules.animation_name_pattern + "\"");
  }

  for (const std::string& name : rules.required_animations) {
    if (std::any_of(scene.animations.begin(), scene.animations.end(),
                    [&](const Animation& a) { return a.name == name; }))
      continue;
    constexpr std::size_t kListed = 10;  // names listed in the message; the rest are counted
    std::string have;
    for (std::size_t a = 0; a < std::min(kListed, scene.animations.size()); ++a)
      have += (a ? ", \"" : "\"") + scene.animations[a].name + "\"";
    if (scene.animations.size() > kListed)
      have += " and " + std::to_string(scene.animations.size() - kListed) + " more";
    findings.add("ANIMATION_MISSING", "animations",
                 "no animation named \"" + name + "\" (required_animations); the file has " +
                     (have.empty() ? std::string("none") : have));
  }

  for (std::size_t s = 0; s < scene.skins.size(); ++s) {
    const Skin& skin = scene.skins[s];
    if (rules.max_joints > 0 && skin.joints.size() > static_cast<std::size_t>(rules.max_joints))
      findings.add("SKIN_TOO_MANY_JOINTS", index_path("skins", s),
                   skin_label(skin) + " has " + std::to_string(skin.joints.size()) +
                       " joints, above max_joints " + std::to_string(rules.max_joints));
  }

  const std::optional<std::regex> joint_re = compile(rules.joint_name_pattern);
  if (!joint_re) return;
  for (NodeId j : joint_nodes(scene))
    if (!matches(*joint_re, scene.node(j).name))
      findings.add("JOINT_NAME_MISMATCH", index_path("nodes", static_cast<std::size_t>(j.value)),
                   "joint " + node_label(scene, j) + " does not match joint_name_pattern \"" +
                       rules.joint_name_pattern + "\"");
}

// RIG_SIZE_IMPLAUSIBLE (see the top of the file).
void check_rig_size(const Scene& scene, const ValidateRules& rules, Findings& findings) {
  if (scene.skins.empty()) return;
  const double height = skeleton_height(scene);
  const bool tall = rules.max_rig_height_m > 0 && height > rules.max_rig_height_m;
  const bool small = rules.min_rig_height_m > 0 && height < rules.min_rig_height_m;
  if (!tall && !small) return;
  struct Unit {
    double per_metre;
    const char* name;
  };
  constexpr Unit kUnits[] = {{100, "centimetres"}, {1000, "millimetres"}};
  const Unit* likely = &kUnits[0];
  for (const Unit& u : kUnits) {
    auto metres = [&](const Unit& v) { return tall ? height / v.per_metre : height * v.per_metre; };
    if (std::abs(std::log10(metres(u))) < std::abs(std::log10(metres(*likely)))) likely = &u;
  }
  std::string m = "the rig is " + number(height) + " units tall in its rest pose (glTF units are metres), ";
  if (tall)
    m += "above max_rig_height_m " + number(rules.max_rig_height_m) + ": likely in " + likely->name +
         " (" + number(height / likely->per_metre) + " m); every tolerance in metres is then " +
         number(likely->per_metre) + " times tighter than meant";
  else
    m += "below min_rig_height_m " + number(rules.min_rig_height_m) + ": likely scaled down by " +
         number(likely->per_metre) + " (a rig in metres read as " + likely->name + ": " +
         number(height * likely->per_metre) + " m)";
  findings.add("RIG_SIZE_IMPLAUSIBLE", "skins", std::move(m));
}

}  // namespace

void check_quality(const io::Asset& asset, const ValidateRules& rules, Findings& findings) {
  const Scene& scene = asset.scene;
  const SceneFacts facts = scene_facts(scene);
  Translations tr{std::vector<int>(scene.nodes.size(), -1),
                  std::vector<signed char>(scene.nodes.size(), -1)};

  for (std::size_t a = 0; a < scene.animations.size(); ++a) {
    const Animation& anim = scene.animations[a];
    const std::string anim_path = index_path(
        "animations", anim.source_index >= 0 ? static_cast<std::size_t>(anim.source_index) : a);
    const double t0 = anim.start_time();
    OffRate off;
    for (const Channel& ch : anim.channels)
      if (ch.path == Path::translation && ch.node.valid() &&
          static_cast<std::size_t>(ch.node.value) < scene.nodes.size() && ch.sampler >= 0 &&
          static_cast<std::size_t>(ch.sampler) < anim.samplers.size())
        tr.sampler[static_cast<std::size_t>(ch.node.value)] = ch.sampler;
    for (std::size_t c = 0; c < anim.channels.size(); ++c) {
      const Channel& ch = anim.channels[c];
      // Built-in-code scenes may be inconsistent; the structural checks report that, not us.
      if (ch.sampler < 0 || static_cast<std::size_t>(ch.sampler) >= anim.samplers.size() ||
          !ch.node.valid() || static_cast<std::size_t>(ch.node.value) >= scene.nodes.size())
        continue;
      const Sampler& s = anim.samplers[static_cast<std::size_t>(ch.sampler)];
      if (s.components <= 0 || s.values.size() != s.key_count() * s.stride() || s.key_count() == 0)
        continue;
      const int source_channel =
          io::source_channel_index(asset, static_cast<int>(a), static_cast<int>(c));
      const ChannelRef ref{scene, anim, ch, s,
                           anim_path + ".channels[" + std::to_string(source_channel) + "]"};
      const auto node = static_cast<std::size_t>(ch.node.value);

      if (ch.path == Path::rotation) check_rotation(ref, rules, findings);
      const bool constant = check_redundant(ref, rules, findings);
      if (ch.path == Path::scale && facts.joint[node]) check_joint_scale(ref, constant, findings);
      if (ch.path == Path::translation && facts.parent_is_joint[node])
        check_bone_length(ref, constant, rules, facts, tr, findings);
      check_target(ref, facts, findings);
      if (rules.expect_fps > 0) check_rate(ref, t0, rules.expect_fps, off);
    }
    for (const Channel& ch : anim.channels)
      if (ch.node.valid() && static_cast<std::size_t>(ch.node.value) < scene.nodes.size()) {
        tr.sampler[static_cast<std::size_t>(ch.node.value)] = -1;
        tr.moves[static_cast<std::size_t>(ch.node.value)] = -1;
      }
    if (off.channels > 0) {
      std::string m = off.first_text;
      if (off.keys > 1 || off.channels > 1)
        m += "; " + std::to_string(off.keys) + " keys in " + std::to_string(off.channels) +
             (off.channels == 1 ? " channel" : " channels") + " are off";
      findings.add("KEYS_OFF_RATE", off.first_path, std::move(m));
    }
  }

  std::vector<int> joint_of(scene.nodes.size(), -1);
  for (std::size_t s = 0; s < scene.skins.size(); ++s)
    check_ibm(scene, facts, s, rules, joint_of, findings);
  check_rig_size(scene, rules, findings);

  check_policy(scene, asset, rules, findings);
}

}  // namespace skelpipe
