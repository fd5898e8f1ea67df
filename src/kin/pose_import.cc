#include "skelpipe/kin/pose_import.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "skelpipe/math/se3.h"
#include "skelpipe/math/so3.h"
#include "skelpipe/math/transform.h"
#include "skelpipe/model/written_keys.h"
#include "skelpipe/util/counted.h"
#include "skelpipe/util/did_you_mean.h"

namespace skelpipe {

namespace {

// ---- reading arrays ------------------------------------------------------------------------

std::string shape_text(const NamedArray& a) {
  std::string s = "[";
  for (std::size_t i = 0; i < a.shape.size(); ++i) s += (i ? ", " : "") + std::to_string(a.shape[i]);
  return s + "]";
}

std::string kind_text(const NamedArray& a) {
  if (!a.dtype.empty()) return "dtype " + a.dtype;
  return a.kind == ArrayKind::text ? "text" : a.kind == ArrayKind::integer ? "integers" : "reals";
}

// An array the reader kept as a placeholder (NamedArray::unreadable) fails where it is needed.
Status check_readable(const NamedArray& a) {
  if (!a.unreadable.empty()) return fail("`", a.name, "` cannot be read: ", a.unreadable);
  return {};
}

// A numeric array (real, or integer read as real) whose elements are all there.
Status check_numeric(const NamedArray& a) {
  if (Status s = check_readable(a); !s) return s;
  if (a.kind == ArrayKind::text)
    return fail("`", a.name, "` holds text (", kind_text(a), "), expected numbers");
  const std::size_t have = a.kind == ArrayKind::real ? a.real.size() : a.integer.size();
  if (have != a.size())
    return fail("`", a.name, "`: ", have, " elements for shape ", shape_text(a), " (", a.size(), ")");
  return {};
}

double element(const NamedArray& a, std::size_t i) {
  return a.kind == ArrayKind::real ? a.real[i] : static_cast<double>(a.integer[i]);
}

// The array `name` with shape [rows, cols] (rows = 0: any), numeric; nullptr when absent.
Result<const NamedArray*> matrix(std::span<const NamedArray> arrays, std::string_view name, std::size_t rows,
                                 std::size_t cols) {
  const NamedArray* a = find_array(arrays, name);
  if (!a) return static_cast<const NamedArray*>(nullptr);
  if (Status s = check_numeric(*a); !s) return s.error();
  if (a->shape.size() != 2 || (rows != 0 && a->shape[0] != rows) || a->shape[1] != cols)
    return fail("`", name, "` is ", shape_text(*a), ", expected [", rows ? std::to_string(rows) : std::string("N"),
                ", ", cols, "]");
  return a;
}

// A 0-d (or one-element) numeric array.
Result<std::optional<double>> number(std::span<const NamedArray> arrays, std::string_view name) {
  const NamedArray* a = find_array(arrays, name);
  if (!a) return std::optional<double>();
  if (Status s = check_numeric(*a); !s) return s.error();
  if (a->size() != 1) return fail("`", name, "` is ", shape_text(*a), ", expected one number");
  return std::optional<double>(element(*a, 0));
}

// A 0-d (or one-element) text array.
Result<std::optional<std::string>> text(std::span<const NamedArray> arrays, std::string_view name) {
  const NamedArray* a = find_array(arrays, name);
  if (!a) return std::optional<std::string>();
  if (Status s = check_readable(*a); !s) return s.error();
  if (a->kind != ArrayKind::text || a->text.size() != 1 || a->size() != 1)
    return fail("`", name, "` is ", shape_text(*a), " (", kind_text(*a), "), expected one string");
  return std::optional<std::string>(a->text[0]);
}

// Where joint j of the track reads its rotation vector: `array` columns [column, column + 3).
struct JointSource {
  const NamedArray* array;
  std::size_t column;
};

// Fills the track's rotation vectors from `sources` (one per track joint), checking each value.
Status fill_rotvecs(PoseTrack& t, std::span<const JointSource> sources) {
  const std::size_t J = sources.size();
  t.rotvec.resize(t.frames * J);
  for (std::size_t f = 0; f < t.frames; ++f)
    for (std::size_t j = 0; j < J; ++j) {
      const NamedArray& a = *sources[j].array;
      const std::size_t at = f * a.shape[1] + sources[j].column;
      const Vec3 r(element(a, at), element(a, at + 1), element(a, at + 2));
      if (!std::isfinite(r.x) || !std::isfinite(r.y) || !std::isfinite(r.z))
        return fail("`", a.name, "`: frame ", f, ", joint ", j, " \"", t.joint_names[j], "\": not a finite number");
      t.rotvec[f * J + j] = r;
    }
  return {};
}

// Where row i of a [F, 3], [J, 3] or [F, J, 3] array is: "frame f", "joint j \"name\"" or both.
std::string row_place(const NamedArray& a, std::size_t i, std::span<const std::string> joint_names) {
  const auto joint = [&](std::size_t j) { return "joint " + std::to_string(j) + " \"" + joint_names[j] + "\""; };
  if (a.shape.size() == 3) return "frame " + std::to_string(i / a.shape[1]) + ", " + joint(i % a.shape[1]);
  if (!joint_names.empty()) return joint(i);
  return "frame " + std::to_string(i);
}

// Copies a [F, 3] array (joint_names empty), or a [J, 3] or [F, J, 3] one (the file's joint
// names), into Vec3s, checking each value.
Status fill_vectors(const NamedArray& a, std::vector<Vec3>& out, std::span<const std::string> joint_names = {}) {
  out.resize(a.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = Vec3(element(a, 3 * i), element(a, 3 * i + 1), element(a, 3 * i + 2));
    if (!std::isfinite(out[i].x) || !std::isfinite(out[i].y) || !std::isfinite(out[i].z))
      return fail("`", a.name, "`: ", row_place(a, i, joint_names), ": not a finite number");
  }
  return {};
}

// `trans` [F, 3]; without it the root stays at J0.
Status fill_trans(PoseTrack& t, std::span<const NamedArray> arrays) {
  auto trans = matrix(arrays, "trans", t.frames, 3);
  if (!trans) return trans.error();
  if (!*trans) {
    t.trans.assign(t.frames, Vec3(0.0));
    return {};
  }
  return fill_vectors(**trans, t.trans);
}

// The track's times: `times`, else frame i / fps (options.fps over the file's frame rate).
Status fill_times(PoseTrack& t, std::span<const NamedArray> arrays, const PoseReadOptions& options,
                  std::optional<double> file_fps, std::string_view fps_array) {
  const NamedArray* given = find_array(arrays, "times");
  t.times.resize(t.frames);
  if (given) {
    if (Status s = check_numeric(*given); !s) return s;
    if (given->shape.size() != 1 || given->shape[0] != t.frames)
      return fail("`times` is ", shape_text(*given), ", expected [", t.frames, "] (one per frame)");
    for (std::size_t f = 0; f < t.frames; ++f) t.times[f] = element(*given, f);
    if (options.fps) {
      std::ostringstream w;
      w << "--fps " << *options.fps << " is ignored: the file's `times` give the key times";
      t.warnings.push_back(w.str());
    }
  } else {
    const std::optional<double> fps = options.fps ? options.fps : file_fps;
    if (!fps)
      return fail("no frame rate: the file has neither `times` nor `", fps_array, "`; give --fps");
    if (!(*fps > 0) || !std::isfinite(*fps))
      return fail(options.fps ? "--fps" : "`" + std::string(fps_array) + "`", " is ", *fps,
                  ": the frame rate must be > 0 (give --fps)");
    for (std::size_t f = 0; f < t.frames; ++f) t.times[f] = static_cast<double>(f) / *fps;
  }
  for (std::size_t f = 0; f < t.frames; ++f) {
    const double v = as_float(t.times[f]);
    if (!std::isfinite(v) || v < 0) return fail("`times`: frame ", f, ": ", t.times[f], " s is not a time >= 0");
    if (f > 0 && !(v > t.times[f - 1]))
      return fail("`times`: frame ", f, " (", t.times[f], " s) is not after frame ", f - 1, " (",
                  t.times[f - 1], " s) once rounded to float32, as glTF stores key times");
    t.times[f] = v;
  }
  return {};
}

void list_ignored(PoseTrack& t, std::span<const NamedArray> arrays, std::span<const std::string_view> used) {
  for (const NamedArray& a : arrays)
    if (std::find(used.begin(), used.end(), a.name) == used.end())
      t.ignored.push_back(a.unreadable.empty() ? a.name : a.name + " (not read: dtype " + a.dtype + ")");
}

// Every joint's chain of parents ends at a root (-1); else the joints of the cycle are named.
Status check_parents_reach_a_root(std::span<const int> parents, std::span<const std::string> names) {
  const std::size_t J = parents.size();
  for (std::size_t j = 0; j < J; ++j) {
    int at = static_cast<int>(j);
    for (std::size_t steps = 0; steps < J && at >= 0; ++steps) at = parents[static_cast<std::size_t>(at)];
    if (at < 0) continue;
    // `at` is on the cycle after J steps: walk it once.
    std::vector<std::string> cycle;
    int c = at;
    do {
      cycle.push_back("\"" + names[static_cast<std::size_t>(c)] + "\"");
      c = parents[static_cast<std::size_t>(c)];
    } while (c != at && cycle.size() <= J);
    std::string list;
    for (std::size_t i = 0; i < cycle.size() && i < 8; ++i) list += (i ? " -> " : "") + cycle[i];
    if (cycle.size() > 8) list += " -> ...";
    const bool no_root = std::find(parents.begin(), parents.end(), -1) == parents.end();
    return fail("`parents`: ", no_root ? "no joint is a root (-1); " : "", "joint ", j, " \"", names[j],
                "\" has no chain of parents to a root: ", list, " -> ", cycle[0], " is a cycle");
  }
  return {};
}

Result<PoseTrack> read_skelpipe(std::span<const NamedArray> arrays, const PoseReadOptions& options) {
  PoseTrack t;
  t.layout = "skelpipe";
  const NamedArray& names = *find_array(arrays, "joint_names");
  if (Status s = check_readable(names); !s) return s.error();
  if (names.kind != ArrayKind::text || names.shape.size() != 1 || names.text.size() != names.size())
    return fail("`joint_names` is ", shape_text(names), " (", kind_text(names), "), expected [J] strings");
  t.joint_names = names.text;
  const std::size_t J = t.joints();
  if (J == 0) return fail("`joint_names` is empty");
  auto poses = matrix(arrays, "poses", 0, 3 * J);
  if (!poses) return poses.error();
  if (!*poses) return fail("no `poses` array (a skelpipe file with `joint_names` has [F, 3J] poses)");
  t.frames = (*poses)->shape[0];
  auto reference = text(arrays, "reference");
  if (!reference) return reference.error();
  if (!*reference) return fail("no `reference` array (identity, rest or world_aligned)");
  auto parsed = parse_pose_reference(**reference);
  if (!parsed) return fail("`reference` is \"", **reference, "\", expected identity, rest or world_aligned");
  t.reference = *parsed;
  auto up = text(arrays, "up");
  if (!up) return up.error();
  t.up = UpAxis::y;  // skelpipe's export default
  if (*up) {
    auto axis = parse_up_axis(**up);
    if (!axis) return fail("`up` is \"", **up, "\", expected y or z");
    t.up = *axis;
  }
  const NamedArray* parents = find_array(arrays, "parents");
  if (!parents) return fail("no `parents` array ([J] joint indices, -1 for a root)");
  if (Status s = check_numeric(*parents); !s) return s.error();
  if (parents->shape.size() != 1 || parents->shape[0] != J)
    return fail("`parents` is ", shape_text(*parents), ", expected [", J, "]");
  for (std::size_t j = 0; j < J; ++j) {
    const double p = element(*parents, j);
    if (p != -1 && (p != std::floor(p) || p < 0 || p >= static_cast<double>(J) || p == static_cast<double>(j)))
      return fail("`parents`: joint ", j, " \"", t.joint_names[j], "\" has parent ", p,
                    ", expected -1 or another joint's index");
    t.parents.push_back(static_cast<int>(p));
  }
  if (Status s = check_parents_reach_a_root(t.parents, t.joint_names); !s) return s.error();
  std::vector<JointSource> sources;
  for (std::size_t j = 0; j < J; ++j) sources.push_back({*poses, 3 * j});
  if (Status s = fill_rotvecs(t, sources); !s) return s.error();
  if (Status s = fill_trans(t, arrays); !s) return s.error();
  auto rest = matrix(arrays, "rest_translations", J, 3);
  if (!rest) return rest.error();
  if (*rest) {
    if (Status s = fill_vectors(**rest, t.rest_translations, t.joint_names); !s) return s.error();
  }
  if (const NamedArray* offsets = find_array(arrays, "offsets")) {
    if (Status s = check_numeric(*offsets); !s) return s.error();
    if (offsets->shape != std::vector<std::size_t>{t.frames, J, 3})
      return fail("`offsets` is ", shape_text(*offsets), ", expected [", t.frames, ", ", J, ", 3]");
    if (Status s = fill_vectors(*offsets, t.offsets, t.joint_names); !s) return s.error();
  }
  if (const NamedArray* twists = find_array(arrays, "spatial_twists")) {
    if (Status s = check_numeric(*twists); !s) return s.error();
    if (twists->shape != std::vector<std::size_t>{t.frames, J, 6})
      return fail("`spatial_twists` is ", shape_text(*twists), ", expected [", t.frames, ", ", J, ", 6]");
    t.spatial_twists.resize(t.frames * J);
    for (std::size_t e = 0; e < t.spatial_twists.size(); ++e) {
      Twist& xi = t.spatial_twists[e];
      xi.v = Vec3(element(*twists, 6 * e), element(*twists, 6 * e + 1), element(*twists, 6 * e + 2));
      xi.w = Vec3(element(*twists, 6 * e + 3), element(*twists, 6 * e + 4), element(*twists, 6 * e + 5));
      if (!std::isfinite(glm::length(xi.v) + glm::length(xi.w)))
        return fail("`spatial_twists`: frame ", e / J, ", joint ", e % J, " \"", t.joint_names[e % J],
                    "\": not a finite number");
    }
  }
  auto fps = number(arrays, "mocap_framerate");
  if (!fps) return fps.error();
  // An export writes mocap_framerate 0 for keys that are not uniform; its `times` say when.
  if (Status s = fill_times(t, arrays, options, *fps, "mocap_framerate"); !s) return s.error();
  static constexpr std::string_view used[] = {"joint_names", "poses", "reference", "up", "parents", "trans",
                                              "rest_translations", "offsets", "spatial_twists", "mocap_framerate",
                                              "times"};
  list_ignored(t, arrays, used);
  return t;
}

struct KnownWidth {
  std::size_t width;
  SmplLayout layout;
};
constexpr KnownWidth kWidths[] = {{72, SmplLayout::smpl}, {156, SmplLayout::smplh}, {165, SmplLayout::smplx}};

std::string known_layouts() {
  std::string s;
  for (const KnownWidth& w : kWidths) {
    const SmplJointTable& t = smpl_joint_table(w.layout);
    s += (s.empty() ? "" : ", ") + std::string(t.name) + " " + std::to_string(w.width) + " (" +
         std::to_string(t.size()) + " joints x 3)";
  }
  return s;
}

Result<PoseTrack> read_smpl(std::span<const NamedArray> arrays, const PoseReadOptions& options) {
  PoseTrack t;
  t.reference = PoseReference::world_aligned;
  t.up = UpAxis::z;
  std::vector<JointSource> sources;
  std::vector<int> table_joints;  // the track's joints as indices into the layout's table
  std::vector<std::string_view> used = {"trans", "mocap_framerate", "mocap_frame_rate", "times"};
  SmplLayout layout = SmplLayout::smplx;
  if (const NamedArray* poses = find_array(arrays, "poses")) {
    if (Status s = check_numeric(*poses); !s) return s.error();
    if (poses->shape.size() != 2)
      return fail("`poses` is ", shape_text(*poses), ", expected [N, width] (", known_layouts(), ")");
    const std::size_t width = poses->shape[1];
    const KnownWidth* known = nullptr;
    for (const KnownWidth& w : kWidths)
      if (w.width == width) known = &w;
    if (!known)
      return fail("`poses` is ", shape_text(*poses), ": ", width, " values per frame fit no layout known (",
                  known_layouts(), "; skelpipe's own files name their joints in `joint_names`)");
    layout = known->layout;
    t.frames = poses->shape[0];
    for (std::size_t j = 0; j < smpl_joint_table(layout).size(); ++j) {
      table_joints.push_back(static_cast<int>(j));
      sources.push_back({poses, 3 * j});
    }
    used.push_back("poses");
  } else {
    // AMASS SMPL-X's split arrays: [first joint in the table, joints].
    struct Split {
      std::string_view name;
      int first;
      std::size_t joints;
      bool required;
    };
    static constexpr Split splits[] = {{"root_orient", 0, 1, true}, {"pose_body", 1, 21, true},
                                       {"pose_jaw", 22, 1, false}, {"pose_eye", 23, 2, false},
                                       {"pose_hand", 25, 30, false}};
    std::optional<std::size_t> frames;
    for (const Split& s : splits) {
      auto a = matrix(arrays, s.name, frames.value_or(0), 3 * s.joints);
      if (!a) return a.error();
      if (!*a) {
        if (s.required)
          return fail(s.name == "root_orient" && !find_array(arrays, "pose_body")
                          ? std::string("no `poses` array (SMPL, SMPL-H, SMPL-X) and no `joint_names` (skelpipe): "
                                        "not a pose file")
                          : "no `" + std::string(s.name) + "` array beside the other SMPL-X split arrays");
        continue;
      }
      frames = (*a)->shape[0];
      for (std::size_t j = 0; j < s.joints; ++j) {
        table_joints.push_back(s.first + static_cast<int>(j));
        sources.push_back({*a, 3 * j});
      }
      used.push_back(s.name);
    }
    t.frames = *frames;
  }
  const SmplJointTable& table = smpl_joint_table(layout);
  t.layout = std::string(table.name);
  for (int j : table_joints) {
    t.joint_names.push_back(table.joints[static_cast<std::size_t>(j)]);
    const int p = table.parents[static_cast<std::size_t>(j)];
    const auto it = std::find(table_joints.begin(), table_joints.end(), p);
    t.parents.push_back(p < 0 || it == table_joints.end() ? -1 : static_cast<int>(it - table_joints.begin()));
  }
  if (Status s = fill_rotvecs(t, sources); !s) return s.error();
  if (Status s = fill_trans(t, arrays); !s) return s.error();
  // AMASS spells it mocap_framerate in SMPL-H files, mocap_frame_rate in SMPL-X ones.
  std::string_view fps_array = find_array(arrays, "mocap_frame_rate") ? "mocap_frame_rate" : "mocap_framerate";
  auto fps = number(arrays, fps_array);
  if (!fps) return fps.error();
  if (Status s = fill_times(t, arrays, options, *fps, fps_array); !s) return s.error();
  list_ignored(t, arrays, used);
  return t;
}

// ---- building the animation ----------------------------------------------------------------

// A computed rotation within this (quaternion distance) of the node's rest rotation is the rest
// rotation: the computation's own error is ~1e-15.
constexpr double kAtRestTolerance = 1e-12;

std::string joint_label(const Skeleton& k, std::size_t j) { return export_joint_name(k, j); }

std::vector<std::string> rig_names(const Skeleton& k) {
  std::vector<std::string> names;
  for (std::size_t j = 0; j < k.size(); ++j) names.push_back(joint_label(k, j));
  return names;
}

// The name among `candidates` that `word` was probably meant to be, compared by joint_name_key().
std::string name_hint(std::string_view word, const std::vector<std::string>& candidates) {
  std::vector<std::string> keys;
  for (const std::string& c : candidates) keys.push_back(joint_name_key(c));
  const std::string key = did_you_mean(joint_name_key(word), keys);
  if (key.empty()) return "";
  for (std::size_t i = 0; i < keys.size(); ++i)
    if (keys[i] == key) return " (did you mean `" + candidates[i] + "`?)";
  return "";
}

// The rotation of the frame of joint j's node parent relative to j's parent joint frame (for a
// root: to the world): the rest rotations of the nodes between them. A node rotation is then
// between^-1 R_j for the joint's local rotation R_j.
So3 rotation_between(const Skeleton& k, std::size_t j) {
  const int p = k.parent[j];
  const So3 parent_frame = p < 0 ? So3() : So3::from_quat(k.rest_world_rotation[static_cast<std::size_t>(p)]);
  return parent_frame.inverse() * So3::from_quat(k.rest_world_rotation[j]) *
         So3::from_quat(k.rest_local[j].rotation).inverse();
}

// node_parent_T_model at rest for joint j's node: maps world points into the frame the node's
// translation is given in.
Mat4 node_parent_inverse(const Skeleton& k, std::size_t j) {
  return glm::inverse(k.rest_world[j] * glm::inverse(compose_trs(k.rest_local[j])));
}

Vec3 centre(const Skeleton& k, std::size_t j) { return Vec3(k.rest_world[j][3]); }

// The rig's rest offset of joint j in its parent joint's frame (pose_coords.h: t_j).
Vec3 rest_offset(const Skeleton& k, std::size_t j) {
  const int p = k.parent[j];
  if (p < 0) return centre(k, j);
  const auto pp = static_cast<std::size_t>(p);
  return So3::from_quat(k.rest_world_rotation[pp]).inverse() * (centre(k, j) - centre(k, pp));
}

Sampler linear_sampler(const KeyTimes& times, int components, std::vector<double> values) {
  Sampler s;
  s.interpolation = Interpolation::linear;
  s.components = components;
  s.times = times;
  s.values = std::move(values);
  return s;
}

std::string name_list(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size() && i < 8; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > 8) s += ", ...";
  return s;
}

}  // namespace

Result<PoseTrack> read_pose_track(std::span<const NamedArray> arrays, const PoseReadOptions& options) {
  if (options.fps && !(*options.fps > 0)) return fail("--fps is ", *options.fps, ", expected > 0");
  auto track = find_array(arrays, "joint_names") ? read_skelpipe(arrays, options) : read_smpl(arrays, options);
  if (track && track->frames == 0) return fail("the poses have no frames");
  return track;
}

Result<std::vector<int>> match_joints(const Skeleton& k, std::span<const std::string> file, const JointMap* map) {
  std::vector<int> rig_of(file.size(), -1);
  std::vector<char> taken(k.size(), 0);
  if (map) {
    const std::vector<std::string> file_names(file.begin(), file.end());
    for (const JointMapEntry& e : map->entries) {
      std::size_t i = 0;
      while (i < file.size() && !same_joint_name(file[i], e.file_joint)) ++i;
      if (i == file.size())
        return fail(e.where, ": `", e.file_joint, "` is no joint of the pose file",
                    name_hint(e.file_joint, file_names));
      std::size_t j = 0;
      if (e.rig_node >= 0) {
        while (j < k.size() && k.nodes[j].value != e.rig_node) ++j;
        if (j == k.size())
          return fail(e.where, ": node ", e.rig_node, " (for `", e.file_joint, "`) is not a joint of skin ", k.skin);
      } else {
        while (j < k.size() && !same_joint_name(joint_label(k, j), e.rig_joint)) ++j;
        if (j == k.size())
          return fail(e.where, ": `", e.rig_joint, "` (for `", e.file_joint, "`) is no joint of skin ", k.skin,
                      name_hint(e.rig_joint, rig_names(k)));
      }
      if (taken[j])
        return fail(e.where, ": `", e.file_joint, "` maps onto rig joint \"", joint_label(k, j),
                    "\", which another entry of the map drives already");
      rig_of[i] = static_cast<int>(j);
      taken[j] = 1;
    }
  }
  for (std::size_t i = 0; i < file.size(); ++i) {
    if (rig_of[i] >= 0 || (map && std::any_of(map->entries.begin(), map->entries.end(), [&](const JointMapEntry& e) {
                             return same_joint_name(e.file_joint, file[i]);
                           })))
      continue;
    for (std::size_t j = 0; j < k.size(); ++j)
      if (!taken[j] && same_joint_name(joint_label(k, j), file[i])) {
        rig_of[i] = static_cast<int>(j);
        taken[j] = 1;
        break;
      }
  }
  return rig_of;
}

Result<Animation> import_pose_track(const Skeleton& k, const PoseTrack& track, const PoseImportOptions& options,
                                    PoseImportReport& report) {
  report = {};
  const std::size_t F = track.frames, J = track.joints();
  auto matched = match_joints(k, track.joint_names, options.joint_map);
  if (!matched) return matched.error();
  const std::vector<int>& rig_of = *matched;
  std::vector<char> driven(k.size(), 0);
  for (std::size_t i = 0; i < J; ++i) {
    if (rig_of[i] < 0) {
      report.file_unmatched.push_back(track.joint_names[i]);
      continue;
    }
    report.matched.emplace_back(static_cast<int>(i), rig_of[i]);
    driven[static_cast<std::size_t>(rig_of[i])] = 1;
  }
  for (std::size_t j = 0; j < k.size(); ++j)
    if (!driven[j]) report.rig_unmatched.push_back(joint_label(k, j));
  if (report.matched.empty()) {
    return fail("none of the pose file's ", counted(J, "joint"), " (", name_list(track.joint_names),
                ") matches a joint of skin ", k.skin, " (", name_list(rig_names(k)), "): give a joint map");
  }

  report.up = options.up.value_or(track.up);
  // c = Rx^-1 (J0 + trans); the root's world rotation Rx^-1 times what the file gives (the header).
  const So3 from_file = report.up == UpAxis::z ? z_up_from_y_up().inverse() : So3();
  int file_root = -1;
  for (std::size_t i = 0; i < J && file_root < 0; ++i)
    if (track.parents[i] < 0) file_root = static_cast<int>(i);

  Animation anim;
  anim.name = options.name;
  const KeyTimes times(track.times);
  for (const auto& [fi, rj] : report.matched) {
    const auto i = static_cast<std::size_t>(fi), j = static_cast<std::size_t>(rj);
    So3 to_node = rotation_between(k, j).inverse();
    if (track.parents[i] < 0) {  // every root turns
      // The turn acts on the world: in the parent joint's (rest) frame A_p, A_p^-1 Rx^-1 A_p.
      const int p = k.parent[j];
      const So3 parent = p < 0 ? So3() : So3::from_quat(k.rest_world_rotation[static_cast<std::size_t>(p)]);
      to_node = to_node * parent.inverse() * from_file * parent;
    }
    std::vector<double> values(4 * F);
    bool at_rest = true;
    for (std::size_t f = 0; f < F; ++f) {
      const Quat q = (to_node * local_rotation_from(k, track.reference, j, track.rotvec[f * J + i])).quat();
      at_rest = at_rest && same_rotation(q, k.rest_local[j].rotation, kAtRestTolerance);
      values[4 * f] = q.x;
      values[4 * f + 1] = q.y;
      values[4 * f + 2] = q.z;
      values[4 * f + 3] = q.w;
    }
    // A joint that only holds its rest rotation keeps it without a channel: float32 keys would
    // move it by their rounding (~3e-8 rad) where the node's own rest value is exact.
    if (at_rest) {
      report.at_rest.push_back(rj);
      continue;
    }
    finish_keys(values, 4, true);
    set_channel(anim, k.nodes[j], Path::rotation, linear_sampler(times, 4, std::move(values)));
  }

  // Root translations: the first root's from `trans`, J0 + trans; every other root's from its
  // `offsets` (its world position in the file's world, as the export writes it), else it keeps its
  // rest position.
  for (std::size_t i = 0; i < J; ++i) {
    if (track.parents[i] >= 0) continue;
    const bool first = static_cast<int>(i) == file_root;
    if (rig_of[i] < 0) {
      if (first)
        report.warnings.push_back("the pose file's root joint \"" + track.joint_names[i] +
                                  "\" drives no rig joint: the clip has no root motion");
      continue;
    }
    if (!first && track.offsets.empty()) continue;
    const auto r = static_cast<std::size_t>(rig_of[i]);
    if (first) report.root_rig_joint = static_cast<int>(r);
    const Mat4 to_parent = node_parent_inverse(k, r);
    const Vec3 j0 = centre(k, r);
    std::vector<double> values(3 * F);
    for (std::size_t f = 0; f < F; ++f) {
      const Vec3 c = from_file * (first ? j0 + track.trans[f] : track.offsets[f * J + i]);
      const Vec3 local(to_parent * Vec4(c, 1.0));
      values[3 * f] = local.x;
      values[3 * f + 1] = local.y;
      values[3 * f + 2] = local.z;
    }
    finish_keys(values, 3, false);
    set_channel(anim, k.nodes[r], Path::translation, linear_sampler(times, 3, std::move(values)));
    if (!first) report.translated.push_back(static_cast<int>(r));
  }

  // Animated non-root offsets (skelpipe files): only onto the rig they came from.
  if (!track.offsets.empty()) {
    // Which offsets move at all: the file's values are the source's float32 keys in double, so
    // even the float noise of a clip that keys every translation (CMU's BVH conversions, ~6e-7 m)
    // is reproduced, not only the motions above the export's report threshold. Whether the rig
    // is the file's is judged at that threshold.
    const double tol = kRestOffsetTolerance * options.height, moved = kAtRestTolerance * options.height;
    std::vector<std::size_t> animated;
    for (const auto& [fi, rj] : report.matched) {
      const auto i = static_cast<std::size_t>(fi);
      if (track.parents[i] < 0) continue;
      const Vec3 rest = track.rest_translations.empty() ? Vec3(0.0) : track.rest_translations[i];
      for (std::size_t f = 0; f < F; ++f)
        if (track.rest_translations.empty() || glm::length(track.offsets[f * J + i] - rest) > moved) {
          animated.push_back(i);
          break;
        }
    }
    if (!animated.empty()) {
      // The same rig: equal rest offsets. A rig with the same rest pose but other joint frames:
      // equal bone lengths, and the offsets' motion taken from the spatial twists, which live in
      // the world at rest and so do not depend on the joint frames (pose_coords.h: with
      // exp(xi_j) = (S, u), joint j moved by u - (I - S) c_rest_j from where its parent puts it).
      bool same_rig = !track.rest_translations.empty(), same_lengths = same_rig;
      std::string mismatch = same_rig ? "" : "the file has no `rest_translations` to compare with";
      for (const auto& [fi, rj] : report.matched) {
        const auto i = static_cast<std::size_t>(fi), j = static_cast<std::size_t>(rj);
        if (!same_lengths) break;
        if (track.parents[i] < 0) continue;
        const Vec3 rig = k.parent[j] < 0 ? Vec3(0.0) : rest_offset(k, j);
        const Vec3& file = track.rest_translations[i];
        if (k.parent[j] < 0 || std::abs(glm::length(rig) - glm::length(file)) > tol) {
          same_lengths = same_rig = false;
          mismatch = "rig joint \"" + joint_label(k, j) + "\" is not as far from its parent as the file's `" +
                     track.joint_names[i] + "`";
        } else if (glm::length(rig - file) > tol) {
          same_rig = false;
        }
      }
      if (!same_rig && same_lengths && track.spatial_twists.empty()) {
        same_lengths = false;
        mismatch = "its joint frames differ from the file's and the file has no `spatial_twists`";
      }
      if (!same_rig && !same_lengths) {
        std::vector<std::string> names;
        for (std::size_t i : animated) names.push_back(track.joint_names[i]);
        report.warnings.push_back("the file animates the offsets of " + counted(names.size(), "joint") + " (" +
                                  name_list(names) + "); not applied: " + mismatch +
                                  " (offsets transfer onto a rig of the same rest pose only)");
      } else {
        for (std::size_t i : animated) {
          const auto j = static_cast<std::size_t>(rig_of[i]);
          const auto p = static_cast<std::size_t>(k.parent[j]);
          const So3 parent_frame = So3::from_quat(k.rest_world_rotation[p]);
          const Vec3 c_rest = centre(k, j), t_rest = rest_offset(k, j);
          // World point of the offset in the parent joint's rest frame, then the node parent's frame.
          const Mat4 to_parent = node_parent_inverse(k, j) * compose_trs(centre(k, p), parent_frame.quat(), Vec3(1.0));
          std::vector<double> values(3 * F);
          for (std::size_t f = 0; f < F; ++f) {
            Vec3 offset = track.offsets[f * J + i];
            if (!same_rig) {
              const Se3 m = Se3::exp(track.spatial_twists[f * J + i]);
              offset = t_rest + parent_frame.inverse() * (m.translation - (c_rest - m.rotation * c_rest));
            }
            const Vec3 local(to_parent * Vec4(offset, 1.0));
            values[3 * f] = local.x;
            values[3 * f + 1] = local.y;
            values[3 * f + 2] = local.z;
          }
          finish_keys(values, 3, false);
          set_channel(anim, k.nodes[j], Path::translation, linear_sampler(times, 3, std::move(values)));
          report.translated.push_back(static_cast<int>(j));
        }
      }
    }
  }
  return anim;
}

}  // namespace skelpipe
