#include "skelpipe/kin/pose_export.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>

#include <glm/geometric.hpp>

#include "skelpipe/kin/exp_coords.h"

namespace skelpipe {
namespace {

void put(std::vector<double>& out, std::size_t at, const Vec3& v) {
  out[at] = v.x;
  out[at + 1] = v.y;
  out[at + 2] = v.z;
}

void put(std::vector<double>& out, std::size_t at, const Twist& xi) {
  put(out, at, xi.v);
  put(out, at + 3, xi.w);
}

// A root's exported rotation: the reference map (pose_coords.h) of the world rotation `world`,
// for a joint whose parent frame is the world (A_rest_p = I, R_rest = A_rest).
So3 root_reference(PoseReference ref, const So3& world, const So3& rest_world) {
  switch (ref) {
    case PoseReference::identity: return world;
    case PoseReference::rest: return rest_world.inverse() * world;
    case PoseReference::world_aligned: return world * rest_world.inverse();
  }
  return world;
}

}  // namespace

std::string_view to_string(UpAxis up) { return up == UpAxis::z ? "z" : "y"; }

std::optional<UpAxis> parse_up_axis(std::string_view text) {
  if (text == "y") return UpAxis::y;
  if (text == "z") return UpAxis::z;
  return std::nullopt;
}

So3 z_up_from_y_up() { return So3::from_angle_axis(std::numbers::pi / 2, Vec3(1, 0, 0)); }

double uniform_frame_rate(std::span<const double> times) {
  if (times.size() < 2) return 0;
  const double step = (times.back() - times.front()) / static_cast<double>(times.size() - 1);
  if (!(step > 0)) return 0;
  // Each step within the tolerance, widened by float32 rounding of its two times (glTF keys are
  // float32: past ~130 s at 120 Hz their ulp is above 1e-3 of the step).
  for (std::size_t i = 1; i < times.size(); ++i) {
    const float at = static_cast<float>(std::abs(times[i]));
    const double ulp = static_cast<double>(std::nextafter(at, std::numeric_limits<float>::infinity()) - at);
    if (std::abs(times[i] - times[i - 1] - step) > kUniformStepTolerance * step + 2 * ulp) return 0;
  }
  const double rate = 1 / step;
  const double whole = std::round(rate);
  return std::abs(rate - whole) <= 1e-4 * rate ? whole : rate;
}

std::string export_joint_name(const Skeleton& k, std::size_t j) {
  return k.names[j].empty() ? "node_" + std::to_string(k.nodes[j].value) : k.names[j];
}

std::size_t main_root(const Skeleton& k) {
  for (std::size_t j = 0; j < k.size(); ++j)
    if (k.parent[j] < 0) return j;
  SKELPIPE_ASSERT(false, "main_root: a skeleton without a root");
  return 0;
}

Result<Skeleton> select_joints(const Skeleton& k, std::span<const std::string> selectors) {
  if (selectors.empty()) return k;
  std::vector<char> keep(k.size(), 0);
  for (const std::string& sel : selectors) {
    bool found = false;
    for (std::size_t j = 0; j < k.size(); ++j)
      if (k.names[j] == sel || export_joint_name(k, j) == sel) keep[j] = 1, found = true;
    std::size_t index = 0;
    auto r = std::from_chars(sel.data(), sel.data() + sel.size(), index);
    if (!found && r.ec == std::errc() && r.ptr == sel.data() + sel.size() && index < k.size())
      keep[index] = 1, found = true;
    if (!found) {
      std::string list;
      for (std::size_t j = 0; j < k.size(); ++j)
        list += (j ? ", " : "") + std::to_string(j) + " \"" + export_joint_name(k, j) + "\"";
      return fail("joints: skins[", k.skin, "] has no joint \"", sel, "\" (by name or index); its joints are ",
                  list);
    }
  }
  Skeleton out;
  out.skin = k.skin;
  std::vector<int> index(k.size(), -1);  // old joint -> new joint
  for (std::size_t j = 0; j < k.size(); ++j) {
    if (!keep[j]) continue;
    index[j] = static_cast<int>(out.size());
    out.nodes.push_back(k.nodes[j]);
    out.names.push_back(k.names[j]);
    out.rest_local.push_back(k.rest_local[j]);
    out.rest_world.push_back(k.rest_world[j]);
    out.rest_world_rotation.push_back(k.rest_world_rotation[j]);
  }
  for (std::size_t j = 0; j < k.size(); ++j) {
    if (!keep[j]) continue;
    int p = k.parent[j];
    bool direct = k.parent_is_direct[j];
    while (p >= 0 && !keep[static_cast<std::size_t>(p)]) {
      p = k.parent[static_cast<std::size_t>(p)];
      direct = false;
    }
    out.parent.push_back(p < 0 ? -1 : index[static_cast<std::size_t>(p)]);
    out.parent_is_direct.push_back(p >= 0 && direct);
  }
  for (int j : k.order)
    if (keep[static_cast<std::size_t>(j)]) out.order.push_back(index[static_cast<std::size_t>(j)]);
  return out;
}

std::vector<NamedArray> pose_export_arrays(const Skeleton& k, const PoseCoordinates& c,
                                           std::span<const double> times, UpAxis up) {
  SKELPIPE_ASSERT(c.joints == k.size() && c.frames == times.size(), "pose_export_arrays: coordinates of another shape");
  const std::size_t frames = c.frames, joints = c.joints;
  std::vector<double> poses(frames * joints * 3), trans(frames * 3), twists(frames * joints * 6),
      spatial(frames * joints * 6), offsets(frames * joints * 3), rest(joints * 3);
  for (std::size_t t = 0; t < frames; ++t)
    for (std::size_t j = 0; j < joints; ++j) {
      const std::size_t e = c.at(t, j);
      put(poses, e * 3, c.rotvec[e]);
      put(offsets, e * 3, c.offset[e]);
      put(twists, e * 6, c.local_twist[e]);
      put(spatial, e * 6, c.spatial_twist[e]);
    }
  for (std::size_t j = 0; j < joints; ++j) {
    const Vec3 centre(k.rest_world[j][3]);
    const int p = k.parent[j];
    const Vec3 offset =
        p < 0 ? centre
              : So3::from_quat(k.rest_world_rotation[static_cast<std::size_t>(p)]).inverse() *
                    (centre - Vec3(k.rest_world[static_cast<std::size_t>(p)][3]));
    put(rest, j * 3, offset);
  }
  // Only the roots turn (header): their rotation, position, local and spatial twists.
  if (up == UpAxis::z) {
    const So3 rx = z_up_from_y_up();
    const Se3 turn(rx, Vec3(0.0));
    for (std::size_t j = 0; j < joints; ++j) {
      if (k.parent[j] >= 0) continue;
      const So3 rest_world = So3::from_quat(k.rest_world_rotation[j]);
      Vec3 previous(0.0), previous_world(0.0);
      for (std::size_t t = 0; t < frames; ++t) {
        const std::size_t e = c.at(t, j);
        const So3 world = rx * So3::exp(c.local_twist[e].w);
        const Vec3 position = rx * c.offset[e];
        previous = nearest_rotation_vector(root_reference(c.reference, world, rest_world), previous);
        previous_world = nearest_rotation_vector(world, previous_world);
        put(poses, e * 3, previous);
        put(offsets, e * 3, position);
        put(twists, e * 6, Twist{-glm::cross(previous_world, position), previous_world});
        put(spatial, e * 6, (turn * Se3::exp(c.spatial_twist[e])).log());
      }
    }
  }
  if (joints > 0) {
    const std::size_t root = main_root(k);
    const Vec3 j0(k.rest_world[root][3]);
    for (std::size_t t = 0; t < frames; ++t) {
      const std::size_t e = c.at(t, root) * 3;
      put(trans, t * 3, Vec3(offsets[e], offsets[e + 1], offsets[e + 2]) - j0);
    }
  }
  std::vector<std::string> names;
  std::vector<std::int64_t> parents;
  for (std::size_t j = 0; j < joints; ++j) {
    names.push_back(export_joint_name(k, j));
    parents.push_back(k.parent[j]);
  }
  std::vector<NamedArray> out;
  out.push_back(real_array("poses", {frames, 3 * joints}, std::move(poses)));
  out.push_back(real_array("trans", {frames, 3}, std::move(trans)));
  out.push_back(real_array("times", {frames}, std::vector<double>(times.begin(), times.end())));
  out.push_back(real_array("mocap_framerate", {}, {uniform_frame_rate(times)}));
  out.push_back(text_array("joint_names", {joints}, std::move(names)));
  out.push_back(integer_array("parents", {joints}, std::move(parents)));
  out.push_back(text_array("reference", {}, {std::string(to_string(c.reference))}));
  out.push_back(text_array("up", {}, {std::string(to_string(up))}));
  out.push_back(real_array("twists", {frames, joints, 6}, std::move(twists)));
  out.push_back(real_array("spatial_twists", {frames, joints, 6}, std::move(spatial)));
  out.push_back(real_array("rest_translations", {joints, 3}, std::move(rest)));
  out.push_back(real_array("offsets", {frames, joints, 3}, std::move(offsets)));
  return out;
}

}  // namespace skelpipe
