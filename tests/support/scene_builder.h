// Scenes built in code for tests (STYLE.md, section 7): a few joints, a few keys, exact values.
//
//   testing::SceneBuilder b;
//   NodeId root = b.node("root", NodeId(), testing::trs(Vec3(0, 1, 0)));
//   NodeId tip = b.node("tip", root, testing::trs(Vec3(0, 0.5, 0)));
//   Animation& a = b.animation("wave");
//   b.channel(a, tip, Path::rotation, testing::linear({0, 1}, {0, 0, 0, 1, 0, 0, 1, 0}, 4));
//   Scene scene = b.build();
//
// Times, translations and scales in three_joints() are exactly representable as float32, so they
// come back bit for bit from a file; its 90-degree rotations do not (compare those to 1e-7).
#pragma once

#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <glm/matrix.hpp>

#include "skelpipe/math/quat.h"
#include "skelpipe/math/transform.h"
#include "skelpipe/math/types.h"
#include "skelpipe/model/scene.h"

namespace skelpipe::testing {

inline Quat quat_about_z(double angle_rad) {
  return Quat::xyzw(0, 0, std::sin(angle_rad / 2), std::cos(angle_rad / 2));
}
inline Quat quat_about_x(double angle_rad) {
  return Quat::xyzw(std::sin(angle_rad / 2), 0, 0, std::cos(angle_rad / 2));
}
inline Quat quat_about_z_deg(double angle_deg) {
  return quat_about_z(angle_deg * std::numbers::pi / 180);
}

// Sampler values from keys, in glTF order: rotations (x, y, z, w), vectors (x, y, z).
inline std::vector<double> quat_values(std::initializer_list<Quat> keys) {
  std::vector<double> v;
  for (const Quat& q : keys) v.insert(v.end(), {q.x, q.y, q.z, q.w});
  return v;
}
inline std::vector<double> vec3_values(std::initializer_list<Vec3> keys) {
  std::vector<double> v;
  for (const Vec3& p : keys) v.insert(v.end(), {p.x, p.y, p.z});
  return v;
}

// `count` key times on a grid: t0, t0 + 1/fps, t0 + 2/fps, ...
inline std::vector<double> frame_times(std::size_t count, double fps, double t0 = 0) {
  std::vector<double> t(count);
  for (std::size_t k = 0; k < count; ++k) t[k] = t0 + static_cast<double>(k) / fps;
  return t;
}

// A local transform; `trs(Vec3(0, 1, 0))` is a pure translation.
inline Trs trs(const Vec3& translation, const Quat& rotation = Quat(),
               const Vec3& scale = Vec3(1.0)) {
  Trs t;
  t.translation = translation;
  t.rotation = rotation;
  t.scale = scale;
  return t;
}

// A keyframe track. `values` holds `components` doubles per key (STEP, LINEAR) or, for
// CUBICSPLINE, (in-tangent, value, out-tangent) per key, as glTF stores them.
inline Sampler make_sampler(Interpolation interpolation, std::vector<double> times,
                            std::vector<double> values, int components) {
  Sampler s;
  s.interpolation = interpolation;
  s.components = components;
  s.times = std::move(times);
  s.values = std::move(values);
  return s;
}
inline Sampler step(std::vector<double> times, std::vector<double> values, int components) {
  return make_sampler(Interpolation::step, std::move(times), std::move(values), components);
}
inline Sampler linear(std::vector<double> times, std::vector<double> values, int components) {
  return make_sampler(Interpolation::linear, std::move(times), std::move(values), components);
}
inline Sampler cubic(std::vector<double> times, std::vector<double> values, int components) {
  return make_sampler(Interpolation::cubic_spline, std::move(times), std::move(values), components);
}

class SceneBuilder {
 public:
  // Appends a node with local transform `trs`; `parent` may be invalid (a root) or any node added
  // before. Children are listed in the order they are added.
  NodeId node(std::string name, NodeId parent = NodeId(), const Trs& trs = {}) {
    Node n;
    n.name = std::move(name);
    n.translation = trs.translation;
    n.rotation = trs.rotation;
    n.scale = trs.scale;
    scene_.nodes.push_back(std::move(n));
    NodeId id(static_cast<std::int32_t>(scene_.nodes.size() - 1));
    if (parent.valid()) attach(id, parent);
    return id;
  }

  // A node given as a matrix. Its TRS fields hold the decomposition when there is one (as io/
  // reads it), identity otherwise.
  NodeId matrix_node(std::string name, NodeId parent, const Mat4& matrix) {
    NodeId id = node(std::move(name), parent, decompose_trs(matrix).value_or(Trs{}));
    scene_.node(id).matrix = matrix;
    return id;
  }

  // Makes `child` a child of `parent`; lets a test create nodes in any order and link them later.
  void attach(NodeId child, NodeId parent) {
    scene_.node(child).parent = parent;
    scene_.node(parent).children.push_back(child);
  }

  // The rest-pose model_T_node of `id` (the nodes' TRS or matrix, up to its root).
  Mat4 rest_world(NodeId id) const {
    Mat4 m(1.0);
    for (; id.valid(); id = scene_.node(id).parent) {
      const Node& n = scene_.node(id);
      m = (n.matrix ? *n.matrix : compose_trs(n.translation, n.rotation, n.scale)) * m;
    }
    return m;
  }

  // A skin bound in the current rest pose: inverse bind matrices inverse(model_T_joint). Add the
  // nodes (and set their rest transforms) first.
  int skin_at_rest(std::string name, std::vector<NodeId> joints) {
    std::vector<Mat4> inverse_bind;
    for (NodeId j : joints) inverse_bind.push_back(glm::inverse(rest_world(j)));
    return skin(std::move(name), std::move(joints), std::move(inverse_bind));
  }

  // A skin over `joints` with identity inverse bind matrices unless given.
  int skin(std::string name, std::vector<NodeId> joints, std::vector<Mat4> inverse_bind = {}) {
    Skin s;
    s.name = std::move(name);
    if (inverse_bind.empty()) inverse_bind.assign(joints.size(), Mat4(1.0));
    s.joints = std::move(joints);
    s.inverse_bind_matrices = std::move(inverse_bind);
    scene_.skins.push_back(std::move(s));
    return static_cast<int>(scene_.skins.size() - 1);
  }

  // A new animation (source_index -1: not read from a file). The reference stays valid until the
  // next call of animation().
  Animation& animation(std::string name) {
    Animation a;
    a.name = std::move(name);
    scene_.animations.push_back(std::move(a));
    return scene_.animations.back();
  }

  // Adds `sampler` to `animation` and a channel driving `path` of `target` with it.
  static int channel(Animation& animation, NodeId target, Path path, Sampler sampler) {
    animation.samplers.push_back(std::move(sampler));
    const int index = static_cast<int>(animation.samplers.size() - 1);
    animation.channels.push_back(Channel{target, path, index});
    return index;
  }

  Scene& scene() { return scene_; }

  // The scene, with one glTF scene holding every root (as a file read back would have it).
  Scene build() const {
    Scene s = scene_;
    if (s.scenes.empty()) {
      std::vector<NodeId> roots;
      for (std::size_t i = 0; i < s.nodes.size(); ++i)
        if (!s.nodes[i].parent.valid()) roots.push_back(NodeId(static_cast<std::int32_t>(i)));
      s.scenes.push_back(std::move(roots));
      s.default_scene = 0;
    }
    return s;
  }

 private:
  Scene scene_;
};

// The standard test scene: a chain root -> mid -> tip plus a fourth, unrelated root "prop".
//   root: translation (0, 1, 0)
//   mid:  translation (0, 0.5, 0), rotation 90 degrees about +Z
//   tip:  translation (0, 0.25, 0), scale (2, 2, 2)
//   prop: translation (3, 0, 0)
// World positions at rest: root (0, 1, 0), mid (0, 1.5, 0), tip (-0.25, 1.5, 0), prop (3, 0, 0).
// One skin over [root, mid, tip]. Animation "four_keys" (keys at 0, 0.5, 1.5, 2 s):
//   root translation LINEAR (0,1,0) (1,1,0) (1,2,0) (0,1,0)
//   mid rotation LINEAR about +Z: 90, 0, -90, 90 degrees
//   tip scale STEP (2,2,2) (1,1,1) (0.5,0.5,0.5) (2,2,2)
struct ThreeJoints {
  Scene scene;
  NodeId root, mid, tip, prop;
};

inline ThreeJoints three_joints() {
  SceneBuilder b;
  ThreeJoints out;
  out.root = b.node("root", NodeId(), trs(Vec3(0, 1, 0)));
  out.mid = b.node("mid", out.root, trs(Vec3(0, 0.5, 0), quat_about_z(std::numbers::pi / 2)));
  out.tip = b.node("tip", out.mid, trs(Vec3(0, 0.25, 0), Quat(), Vec3(2.0)));
  out.prop = b.node("prop", NodeId(), trs(Vec3(3, 0, 0)));
  b.skin("three_joint_skin", {out.root, out.mid, out.tip});
  Animation& a = b.animation("four_keys");
  const std::vector<double> times = {0.0, 0.5, 1.5, 2.0};
  SceneBuilder::channel(a, out.root, Path::translation,
                        linear(times, {0, 1, 0, 1, 1, 0, 1, 2, 0, 0, 1, 0}, 3));
  std::vector<double> rot;
  for (double deg : {90.0, 0.0, -90.0, 90.0}) {
    Quat q = quat_about_z(deg * std::numbers::pi / 180);
    rot.insert(rot.end(), {q.x, q.y, q.z, q.w});
  }
  SceneBuilder::channel(a, out.mid, Path::rotation, linear(times, rot, 4));
  SceneBuilder::channel(a, out.tip, Path::scale,
                        step(times, {2, 2, 2, 1, 1, 1, 0.5, 0.5, 0.5, 2, 2, 2}, 3));
  out.scene = b.build();
  return out;
}

}  // namespace skelpipe::testing
