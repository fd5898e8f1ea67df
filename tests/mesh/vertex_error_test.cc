// The skinned-vertex error and its bound from the joint error (mesh/vertex_error.h), on scenes
// built in code: analytic displacements for a known rotation, where the worst is said to be,
// exactly zero for one clip against itself, and the bound against seeded random edits (never
// below the measured error) and on cases where it is an equality.
#include "skelpipe/mesh/vertex_error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "skelpipe/math/so3.h"
#include "skelpipe/sample/error_metric.h"
#include "support/math_samples.h"
#include "support/scene_builder.h"

namespace skelpipe {
namespace {

using testing::SceneBuilder;
using testing::trs;

// A primitive's vertex: bind position (world at rest: the skins below are bound at rest) and up
// to four influences (skin joint index, weight).
struct Vertex {
  Vec3 position;
  std::vector<std::pair<std::uint16_t, double>> influences;
};

MeshPrimitive primitive(int index, const std::vector<Vertex>& vertices) {
  MeshPrimitive p;
  p.mesh = 0;
  p.primitive = index;
  p.influences.sets = 1;
  for (const Vertex& v : vertices) {
    p.positions.push_back(v.position);
    for (std::size_t k = 0; k < 4; ++k) {
      p.influences.joints.push_back(k < v.influences.size() ? v.influences[k].first : 0);
      p.influences.weights.push_back(k < v.influences.size() ? v.influences[k].second : 0.0);
    }
  }
  for (std::uint32_t i = 0; i + 2 < vertices.size(); ++i) p.triangles.insert(p.triangles.end(), {0, i + 1, i + 2});
  return p;
}

// root (origin) -> upper (at (0, 1, 0)) -> lower (at (1, 0, 0) of upper), skin [root, upper,
// lower] bound at rest, and a node drawing the mesh. Animation "still": upper's rotation the
// identity at 0, 1, 2 s. Animation "bend": upper turns about +Z by kAngle at 1 s, back at 2 s
// (LINEAR: the angle at t is kAngle * t on [0, 1], kAngle * (2 - t) on [1, 2]).
constexpr double kAngle = 0.01;  // rad
struct Arm {
  Scene scene;
  NodeId root, upper, lower, body;
  std::vector<SkinnedMesh> meshes;
};
constexpr std::uint16_t kRoot = 0, kUpper = 1, kLower = 2;  // skin joint indices

Arm make_arm() {
  SceneBuilder b;
  Arm a;
  a.root = b.node("root");
  a.upper = b.node("upper", a.root, trs(Vec3(0, 1, 0)));
  a.lower = b.node("lower", a.upper, trs(Vec3(1, 0, 0)));
  a.body = b.node("body");
  b.skin_at_rest("arm", {a.root, a.upper, a.lower});
  const std::vector<double> times = {0, 1, 2};
  Animation& still = b.animation("still");
  SceneBuilder::channel(still, a.upper, Path::rotation,
                        testing::linear(times, testing::quat_values({Quat(), Quat(), Quat()}), 4));
  Animation& bend = b.animation("bend");
  SceneBuilder::channel(bend, a.upper, Path::rotation,
                        testing::linear(times, testing::quat_values({Quat(), testing::quat_about_z(kAngle), Quat()}), 4));
  a.scene = b.build();
  SkinnedMesh m;
  m.node = a.body;
  m.skin = 0;
  m.mesh = 0;
  // Primitive 0: vertices 0 .. 2; primitive 1: vertices 3 .. 4 in the poser's order.
  m.primitives.push_back(primitive(0, {
      {Vec3(0, 1, 0), {{kUpper, 1.0}}},       // 0: at upper's origin: does not move
      {Vec3(0.5, 1, 0), {{kUpper, 1.0}}},     // 1: 0.5 from it
      {Vec3(0, 0.5, 0), {{kRoot, 1.0}}},      // 2: on the root: does not move
  }));
  m.primitives.push_back(primitive(1, {
      {Vec3(1.5, 1, 0), {{kUpper, 0.25}, {kLower, 0.75}}},     // 3: 1.5 from upper's origin
      {Vec3(1, 1, 0.2), {{kUpper, 0.5}, {kLower, 0.5}}},       // 4: 1 from its axis
  }));
  a.meshes.push_back(m);
  return a;
}

// |R p - p| for a rotation by `angle` about an axis at distance r from p.
double chord(double r, double angle) { return 2 * r * std::sin(angle / 2); }
double bend_angle(double t) { return kAngle * (t <= 1 ? t : 2 - t); }

TEST(VertexError, KnownRotationGivesTheChordOfEveryVertex) {
  Arm arm = make_arm();
  MeshPoser poser(arm.scene, arm.meshes, SkinningMethod::lbs);
  const Animation& still = arm.scene.animations[0];
  const Animation& bend = arm.scene.animations[1];
  const std::vector<double> times = {0, 0.25, 0.5, 1.0, 1.5, 2.0};
  auto e = measure_vertex_error(poser, &still, &bend, times);
  ASSERT_TRUE(e) << e.error().message();
  // Rigid about upper's origin (lower is its child), so each vertex moves along a chord of its
  // distance from the +Z axis through (0, 1, 0).
  const std::vector<double> radius = {0, 0.5, 0, 1.5, 1.0};
  ASSERT_EQ(e->vertex_max_m.size(), radius.size());
  for (std::size_t v = 0; v < radius.size(); ++v)
    EXPECT_NEAR(e->vertex_max_m[v], chord(radius[v], kAngle), 1e-15) << "vertex " << v;
  ASSERT_EQ(e->time_max_m.size(), times.size());
  double sum = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    EXPECT_NEAR(e->time_max_m[k], chord(1.5, bend_angle(times[k])), 1e-15) << "t=" << times[k];
    for (double r : radius) sum += chord(r, bend_angle(times[k]));
  }
  EXPECT_NEAR(e->max_m, chord(1.5, kAngle), 1e-15);
  EXPECT_GT(e->max_m, 0.0149);  // 1.5 x 0.01
  EXPECT_EQ(e->samples, times.size() * radius.size());
  EXPECT_NEAR(e->mean_m, sum / static_cast<double>(e->samples), 1e-15);
  EXPECT_EQ(e->worst_time_s, 1.0);
  EXPECT_EQ(e->worst_vertex, 3u);
  EXPECT_EQ(poser.vertex_path(e->worst_vertex), "meshes[0].primitives[1] vertex 0");
  // Vertex 3 has upper first (0.25) and lower second (0.75): the joint of its largest weight.
  EXPECT_EQ(e->worst_joint.value, arm.lower.value);
}

TEST(VertexError, RestPoseAsReference) {
  Arm arm = make_arm();
  MeshPoser poser(arm.scene, arm.meshes, SkinningMethod::lbs);
  const std::vector<double> times = {0.5, 1.0};
  auto e = measure_vertex_error(poser, nullptr, &arm.scene.animations[1], times);
  ASSERT_TRUE(e) << e.error().message();
  EXPECT_NEAR(e->max_m, chord(1.5, kAngle), 1e-15);
  EXPECT_NEAR(e->time_max_m[0], chord(1.5, kAngle / 2), 1e-15);
  // And the other way round.
  auto back = measure_vertex_error(poser, &arm.scene.animations[1], nullptr, times);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->max_m, e->max_m, 1e-15);
}

TEST(VertexError, ManyTimesAcrossSamplingBlocks) {
  // 601 times (the function samples in blocks of 256): every time's figure in its place.
  Arm arm = make_arm();
  MeshPoser poser(arm.scene, arm.meshes, SkinningMethod::lbs);
  std::vector<double> times;
  for (int i = 0; i <= 600; ++i) times.push_back(i / 300.0);
  auto e = measure_vertex_error(poser, &arm.scene.animations[0], &arm.scene.animations[1], times);
  ASSERT_TRUE(e) << e.error().message();
  ASSERT_EQ(e->time_max_m.size(), times.size());
  for (std::size_t k = 0; k < times.size(); ++k)
    ASSERT_NEAR(e->time_max_m[k], chord(1.5, bend_angle(times[k])), 1e-15) << "t=" << times[k];
  EXPECT_EQ(e->worst_time_s, 1.0);
  EXPECT_EQ(e->samples, times.size() * 5);
}

TEST(VertexError, IdenticalClipsGiveExactlyZero) {
  Arm arm = make_arm();
  MeshPoser poser(arm.scene, arm.meshes, SkinningMethod::lbs);
  const std::vector<double> times = {0, 0.3, 1.0, 1.7, 2.0};
  for (const Animation* a : std::vector<const Animation*>{&arm.scene.animations[0], &arm.scene.animations[1], nullptr}) {
    auto e = measure_vertex_error(poser, a, a, times);
    ASSERT_TRUE(e) << e.error().message();
    EXPECT_EQ(e->max_m, 0.0);
    EXPECT_EQ(e->mean_m, 0.0);
    for (double x : e->vertex_max_m) EXPECT_EQ(x, 0.0);
    for (double x : e->time_max_m) EXPECT_EQ(x, 0.0);
  }
  // A copy of the clip (another object, same keys) too.
  const Animation copy = arm.scene.animations[1];
  auto e = measure_vertex_error(poser, &arm.scene.animations[1], &copy, times);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->max_m, 0.0);
}

TEST(VertexError, NoTimesNoSamples) {
  Arm arm = make_arm();
  MeshPoser poser(arm.scene, arm.meshes, SkinningMethod::lbs);
  auto e = measure_vertex_error(poser, &arm.scene.animations[0], &arm.scene.animations[1], {});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->samples, 0u);
  EXPECT_EQ(e->max_m, 0.0);
  EXPECT_EQ(e->mean_m, 0.0);
}

// Per node (indexed by node), the largest four-point error over `times` (sample/error_metric.h).
std::vector<double> joint_errors(const Scene& scene, const Animation& reference, const Animation& candidate,
                                 std::span<const double> times, double shell_m) {
  std::vector<NodeId> nodes;
  for (std::size_t n = 0; n < scene.nodes.size(); ++n) nodes.push_back(NodeId(static_cast<std::int32_t>(n)));
  WorldErrorMeter meter(scene, reference, candidate, nodes, shell_m);
  std::vector<double> out(scene.nodes.size(), 0.0);
  for (double t : times) {
    meter.at(t);
    for (std::size_t i = 0; i < nodes.size(); ++i) out[i] = std::max(out[i], meter.node_errors()[i]);
  }
  return out;
}

TEST(VertexErrorBound, EvaluatesTheHeadersFormula) {
  // Vertex 1 of the arm, on upper only, at l = (0.5, 0, 0) of upper's frame (unit axes at rest):
  // bound (|1 - 0.5 / s| + 0.5 / s) e_upper. Vertex 3: 0.25 on upper at l = (1.5, 0, 0), 0.75 on
  // lower at l = (0.5, 0, 0).
  Arm arm = make_arm();
  const MeshPoser poser(arm.scene, arm.meshes, SkinningMethod::lbs);
  const double s = 0.03;
  std::vector<double> e(arm.scene.nodes.size(), 0.0);
  e[static_cast<std::size_t>(arm.upper.value)] = 1e-3;
  e[static_cast<std::size_t>(arm.lower.value)] = 2e-3;
  const std::vector<double> bound = vertex_error_bound(poser, e, s);
  ASSERT_EQ(bound.size(), 5u);
  auto term = [&](double l) { return std::abs(1 - l / s) + std::abs(l) / s; };
  EXPECT_NEAR(bound[0], 1e-3, 1e-15);  // at upper's origin: the origin's error
  EXPECT_NEAR(bound[1], term(0.5) * 1e-3, 1e-14);
  EXPECT_EQ(bound[2], 0.0);            // root has no error
  EXPECT_NEAR(bound[3], 0.25 * term(1.5) * 1e-3 + 0.75 * term(0.5) * 2e-3, 1e-14);
  // Missing entries and NaN count as 0: only upper's entry given, lower's NaN.
  std::vector<double> partial(static_cast<std::size_t>(arm.upper.value) + 1, 0.0);
  partial.back() = 1e-3;
  const std::vector<double> b2 = vertex_error_bound(poser, partial, s);
  EXPECT_NEAR(b2[3], 0.25 * term(1.5) * 1e-3, 1e-14);
  e[static_cast<std::size_t>(arm.lower.value)] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NEAR(vertex_error_bound(poser, e, s)[3], 0.25 * term(1.5) * 1e-3, 1e-14);
}

TEST(VertexErrorBound, HoldsForTheKnownRotation) {
  Arm arm = make_arm();
  MeshPoser poser(arm.scene, arm.meshes, SkinningMethod::lbs);
  const std::vector<double> times = {0, 0.5, 1.0, 1.5, 2.0};
  const Animation& still = arm.scene.animations[0];
  const Animation& bend = arm.scene.animations[1];
  auto e = measure_vertex_error(poser, &still, &bend, times);
  ASSERT_TRUE(e);
  const std::vector<double> bound =
      vertex_error_bound(poser, joint_errors(arm.scene, still, bend, times, kDefaultShellM), kDefaultShellM);
  for (std::size_t v = 0; v < bound.size(); ++v) EXPECT_LE(e->vertex_max_m[v], bound[v] * (1 + 1e-12)) << "vertex " << v;
}

// A random rig: a chain of kJoints joints with random rest rotations, offsets and (constant)
// scales, bound at rest; a reference clip with random rotation and translation keys; a candidate
// that is the reference with every key perturbed by up to `perturb` (rad and m); vertices near
// the chain with up to four random influences (weights summing to 1, or not).
constexpr std::size_t kJoints = 5;
struct RandomRig {
  Scene scene;
  std::vector<SkinnedMesh> meshes;
  std::vector<double> times;
};

RandomRig random_rig(std::mt19937_64& g, double perturb, bool unit_weights) {
  std::uniform_real_distribution<double> u(-1, 1);
  auto vec = [&](double r) { return Vec3(u(g), u(g), u(g)) * r; };
  auto rot = [&](double r) { return So3::exp(vec(r)).quat(); };
  SceneBuilder b;
  std::vector<NodeId> joints;
  for (std::size_t j = 0; j < kJoints; ++j) {
    const double scale = j == 2 ? 1.5 : 1.0;  // one joint scaled (and its children with it), not animated
    joints.push_back(b.node("j" + std::to_string(j), j ? joints.back() : NodeId(),
                            trs(j ? vec(0.3) + Vec3(0, 0.3, 0) : Vec3(0, 1, 0), rot(1.0), Vec3(scale))));
  }
  b.skin_at_rest("rig", joints);
  const std::vector<double> key_times = {0, 0.4, 0.9, 1.5};
  std::vector<std::vector<Quat>> rotations(kJoints);
  std::vector<std::vector<Vec3>> translations(kJoints);
  for (std::size_t j = 0; j < kJoints; ++j)
    for (std::size_t k = 0; k < key_times.size(); ++k) {
      rotations[j].push_back(rot(1.0));
      translations[j].push_back(b.scene().node(joints[j]).translation + vec(0.05));
    }
  for (int which = 0; which < 2; ++which) {
    Animation& a = b.animation(which ? "candidate" : "reference");
    for (std::size_t j = 0; j < kJoints; ++j) {
      std::vector<double> q, t;
      for (std::size_t k = 0; k < key_times.size(); ++k) {
        Quat r = rotations[j][k];
        Vec3 p = translations[j][k];
        if (which) {
          r = (So3::exp(vec(perturb)) * So3::from_quat(r)).quat();
          p += vec(perturb);
        }
        q.insert(q.end(), {r.x, r.y, r.z, r.w});
        t.insert(t.end(), {p.x, p.y, p.z});
      }
      SceneBuilder::channel(a, joints[j], Path::rotation, testing::linear(key_times, q, 4));
      SceneBuilder::channel(a, joints[j], Path::translation, testing::linear(key_times, t, 3));
    }
  }
  RandomRig rig;
  rig.scene = b.build();
  std::vector<Vertex> vertices;
  std::uniform_int_distribution<int> count(1, 4), joint(0, static_cast<int>(kJoints) - 1);
  for (int v = 0; v < 60; ++v) {
    Vertex x;
    const NodeId near = joints[static_cast<std::size_t>(joint(g))];
    x.position = Vec3(b.rest_world(near)[3]) + vec(0.3);
    const int n = count(g);
    double sum = 0;
    for (int k = 0; k < n; ++k) {
      x.influences.push_back({static_cast<std::uint16_t>(joint(g)), 0.05 + std::abs(u(g))});
      sum += x.influences.back().second;
    }
    if (unit_weights)
      for (auto& [j, w] : x.influences) w /= sum;
    vertices.push_back(x);
  }
  SkinnedMesh m;
  m.skin = 0;
  m.mesh = 0;
  m.primitives.push_back(primitive(0, vertices));
  rig.meshes.push_back(m);
  for (int i = 0; i <= 60; ++i) rig.times.push_back(1.5 * i / 60);
  return rig;
}

TEST(VertexErrorBound, NeverBelowTheMeasuredErrorOnRandomEdits) {
  for (int draw = 0; draw < 30; ++draw) {
    std::mt19937_64 g = samples::rng(static_cast<std::uint64_t>(1400 + draw));
    const double perturb = draw % 3 == 0 ? 1e-4 : draw % 3 == 1 ? 1e-2 : 0.2;
    for (bool unit_weights : {true, false}) {
      SCOPED_TRACE("draw " + std::to_string(draw) + ", seed " + std::to_string(samples::seed()) + ", perturbation " +
                   std::to_string(perturb) + (unit_weights ? "" : ", weights not summing to 1"));
      RandomRig rig = random_rig(g, perturb, unit_weights);
      MeshPoser poser(rig.scene, rig.meshes, SkinningMethod::lbs);
      const Animation& ref = rig.scene.animations[0];
      const Animation& cand = rig.scene.animations[1];
      auto e = measure_vertex_error(poser, &ref, &cand, rig.times);
      ASSERT_TRUE(e) << e.error().message();
      ASSERT_GT(e->max_m, 0.0);
      for (double shell : {kDefaultShellM, 0.5}) {
        const std::vector<double> bound =
            vertex_error_bound(poser, joint_errors(rig.scene, ref, cand, rig.times, shell), shell);
        ASSERT_EQ(bound.size(), e->vertex_max_m.size());
        for (std::size_t v = 0; v < bound.size(); ++v)
          ASSERT_LE(e->vertex_max_m[v], bound[v] * (1 + 1e-9) + 1e-15)
              << "vertex " << v << ", shell " << shell << ": measured " << e->vertex_max_m[v] << ", bound " << bound[v];
      }
    }
  }
}

// One joint at (0, 1, 0) with rest scale `scale`, a vertex at `at` of its frame fully on it, and
// a candidate that turns it about +Z by `angle` and moves it by `shift`.
struct OneJoint {
  Scene scene;
  std::vector<SkinnedMesh> meshes;
};
OneJoint one_joint(const Vec3& at, double angle, const Vec3& shift, double scale = 1.0) {
  SceneBuilder b;
  const NodeId j = b.node("j", NodeId(), trs(Vec3(0, 1, 0), Quat(), Vec3(scale)));
  b.skin_at_rest("s", {j});
  for (int which = 0; which < 2; ++which) {
    Animation& a = b.animation(which ? "candidate" : "reference");
    const Quat q = which ? testing::quat_about_z(angle) : Quat();
    const Vec3 t = Vec3(0, 1, 0) + (which ? shift : Vec3(0));
    SceneBuilder::channel(a, j, Path::rotation, testing::step({0}, testing::quat_values({q}), 4));
    SceneBuilder::channel(a, j, Path::translation, testing::step({0}, testing::vec3_values({t}), 3));
  }
  OneJoint out;
  out.scene = b.build();
  SkinnedMesh m;
  m.skin = 0;
  m.primitives.push_back(primitive(0, {{Vec3(0, 1, 0) + scale * at, {{0, 1.0}}}}));
  out.meshes.push_back(m);
  return out;
}

TEST(VertexErrorBound, MeasuresTheFrameInUnitsOfTheJointsRestScale) {
  // A joint scaled by 2 at rest, a vertex at l = (0.5, 0, 0) of its frame: 1 m from it in the
  // world, so 1 / s shell distances: bound (|1 - 1 / s| + 1 / s) e.
  const double s = kDefaultShellM;
  OneJoint r = one_joint(Vec3(0.5, 0, 0), 0, Vec3(0), 2.0);
  const MeshPoser poser(r.scene, r.meshes, SkinningMethod::lbs);
  const std::vector<double> e = {1e-3};
  EXPECT_NEAR(vertex_error_bound(poser, e, s)[0], (std::abs(1 - 1 / s) + 1 / s) * 1e-3, 1e-14);
}

TEST(VertexErrorBound, IsAnEqualityWhereTheVertexIsAWorstPoint) {
  const double s = kDefaultShellM;
  struct Case {
    const char* what;
    Vec3 at;
    double angle;
    Vec3 shift;
    double scale;
  };
  for (const Case& c : {
           // A translation moves all four points alike: a vertex anywhere in the triangle of
           // origin and shell points (coefficients >= 0 summing to 1) moves by exactly that.
           Case{"at the origin, translated", Vec3(0), 0.0, Vec3(1e-3, -2e-3, 5e-4), 1.0},
           Case{"inside the shell, translated", Vec3(0.3 * s, 0.2 * s, 0.1 * s), 0.0, Vec3(0, 3e-3, 0), 1.0},
           // A turn about z moves the x and y shell points most (the chord of s): a vertex on one
           // of them moves by the joint error.
           Case{"on the x shell point, turned", Vec3(s, 0, 0), 0.02, Vec3(0), 1.0},
           Case{"on the y shell point, turned", Vec3(0, s, 0), 0.02, Vec3(0), 1.0},
           // Scaled joint: its frame's unit is 2, the shell point is at l = s / 2.
           Case{"on the x shell point of a scaled joint", Vec3(s / 2, 0, 0), 0.02, Vec3(0), 2.0},
       }) {
    SCOPED_TRACE(c.what);
    OneJoint r = one_joint(c.at, c.angle, c.shift, c.scale);
    MeshPoser poser(r.scene, r.meshes, SkinningMethod::lbs);
    const std::vector<double> times = {0};
    auto e = measure_vertex_error(poser, &r.scene.animations[0], &r.scene.animations[1], times);
    ASSERT_TRUE(e);
    ASSERT_GT(e->max_m, 0.0);
    const std::vector<double> joint = joint_errors(r.scene, r.scene.animations[0], r.scene.animations[1], times, s);
    const std::vector<double> bound = vertex_error_bound(poser, joint, s);
    EXPECT_NEAR(bound[0], e->max_m, 1e-12 * e->max_m) << "joint error " << joint[0];
  }
}

TEST(VertexErrorBound, IsLooseFarFromTheShell) {
  // A vertex 1 m out along x of a joint turned by 0.01 rad: it moves by the chord of 1 m; the
  // joint's worst point moves by the chord of 3 cm, and the bound multiplies it by
  // |1 - 1 / s| + 1 / s = 2 / s - 1: about twice the truth. (What a rig's long bones cost.)
  const double s = kDefaultShellM;
  OneJoint r = one_joint(Vec3(1, 0, 0), 0.01, Vec3(0));
  MeshPoser poser(r.scene, r.meshes, SkinningMethod::lbs);
  const std::vector<double> times = {0};
  auto e = measure_vertex_error(poser, &r.scene.animations[0], &r.scene.animations[1], times);
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->max_m, chord(1, 0.01), 1e-15);
  const std::vector<double> bound =
      vertex_error_bound(poser, joint_errors(r.scene, r.scene.animations[0], r.scene.animations[1], times, s), s);
  EXPECT_NEAR(bound[0], (2 / s - 1) * chord(s, 0.01), 1e-14);
  EXPECT_GT(bound[0], e->max_m);
}

}  // namespace
}  // namespace skelpipe
