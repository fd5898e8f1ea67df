// mesh/skinning.h: linear blend skinning by known answers and by glm's inverse transpose, dual
// quaternions against LBS where both must agree (rigid single influences, stretch only), the
// hemisphere of the first influence, and the candy-wrapper twist that tells the two apart.
#include "skelpipe/mesh/skinning.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "skelpipe/math/quat.h"
#include "skelpipe/math/so3.h"

#include "support/math_matchers.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

constexpr double kPi = std::numbers::pi;

Mat4 translation(const Vec3& t) {
  Mat4 m(1.0);
  m[3] = Vec4(t, 1.0);
  return m;
}
Mat4 rotation(const Vec3& rotvec) { return Mat4(So3::exp(rotvec).matrix()); }
Mat4 scaling(const Vec3& s) { return Mat4(Mat3(s.x, 0, 0, 0, s.y, 0, 0, 0, s.z)); }
Mat4 rigid(const Vec3& rotvec, const Vec3& t) { return translation(t) * rotation(rotvec); }

// A mesh whose vertices each have one set of four influences.
struct Mesh {
  std::vector<Vec3> positions, normals;
  std::vector<std::uint16_t> joints;
  std::vector<double> weights;
  void add(const Vec3& p, const Vec3& n, std::array<std::uint16_t, 4> j, std::array<double, 4> w) {
    positions.push_back(p);
    normals.push_back(n);
    joints.insert(joints.end(), j.begin(), j.end());
    weights.insert(weights.end(), w.begin(), w.end());
  }
};

struct Posed {
  std::vector<Vec3> positions, normals;
};

Posed lbs(std::span<const Mat4> matrices, const Mesh& m) {
  Posed out{std::vector<Vec3>(m.positions.size()), std::vector<Vec3>(m.normals.size())};
  skin_lbs({.matrices = matrices, .positions = m.positions, .normals = m.normals, .sets = 1, .joints = m.joints,
            .weights = m.weights, .out_positions = out.positions, .out_normals = out.normals});
  return out;
}

Posed dqs(std::span<const Mat4> matrices, const Mesh& m) {
  std::vector<DqsJoint> joints;
  EXPECT_EQ(prepare_dqs(matrices, joints), std::nullopt);
  Posed out{std::vector<Vec3>(m.positions.size()), std::vector<Vec3>(m.normals.size())};
  skin_dqs({.matrices = matrices, .positions = m.positions, .normals = m.normals, .sets = 1, .joints = m.joints,
            .weights = m.weights, .out_positions = out.positions, .out_normals = out.normals},
           joints);
  return out;
}

Vec3 apply(const Mat4& m, const Vec3& p) { return Vec3(m * Vec4(p, 1.0)); }

// A normal for a sample point: its direction, or +Y at the origin.
Vec3 normal_at(const Vec3& p) { return glm::length(p) > 0 ? glm::normalize(p) : Vec3(0, 1, 0); }

// Every vertex of `got` where `want` has it: positions within tol (relative to 1 + |bind position|),
// normals within 1e-12.
void expect_same_pose(const Posed& got, const Posed& want, const Mesh& m, double tol) {
  for (std::size_t v = 0; v < m.positions.size(); ++v) {
    SCOPED_TRACE(v);
    EXPECT_VEC3_NEAR(got.positions[v], want.positions[v], tol * (1 + glm::length(m.positions[v])));
    EXPECT_VEC3_NEAR(got.normals[v], want.normals[v], 1e-12);
  }
}

TEST(JointMatrices, AreWorldTimesInverseBind) {
  const std::vector<Mat4> world = {rigid(Vec3(0.1, 0.2, 0.3), Vec3(1, 2, 3)), scaling(Vec3(2, 3, 4))};
  const std::vector<Mat4> ibm = {translation(Vec3(-1, 0, 0)), rotation(Vec3(0, 0, kPi / 2))};
  std::vector<Mat4> out(2);
  joint_matrices(world, ibm, out);
  for (std::size_t j = 0; j < 2; ++j) EXPECT_MAT4_NEAR(out[j], world[j] * ibm[j], 0.0);
}

TEST(SkinLbs, OneJointTranslatedMovesTheVertexByItsTranslation) {
  Mesh m;
  m.add(Vec3(1, 2, 3), Vec3(0, 0, 1), {0, 0, 0, 0}, {1, 0, 0, 0});
  const std::vector<Mat4> matrices = {translation(Vec3(10, -20, 0.5))};
  const Posed p = lbs(matrices, m);
  EXPECT_VEC3_NEAR(p.positions[0], Vec3(11, -18, 3.5), 1e-15);
  EXPECT_VEC3_NEAR(p.normals[0], Vec3(0, 0, 1), 1e-15);  // a translation turns no normal
}

TEST(SkinLbs, OneJointRotatedTurnsPositionAndNormal) {
  Mesh m;
  m.add(Vec3(1, 0, 0), Vec3(1, 0, 0), {1, 0, 0, 0}, {1, 0, 0, 0});
  // Joint 1 turns 90 deg about +Z: +X goes to +Y.
  const std::vector<Mat4> matrices = {Mat4(1.0), rigid(Vec3(0, 0, kPi / 2), Vec3(0, 0, 5))};
  const Posed p = lbs(matrices, m);
  EXPECT_VEC3_NEAR(p.positions[0], Vec3(0, 1, 5), 1e-15);
  EXPECT_VEC3_NEAR(p.normals[0], Vec3(0, 1, 0), 1e-15);
}

TEST(SkinLbs, TwoJointsHalfAndHalfAverageTheirPositions) {
  Mesh m;
  m.add(Vec3(1, 1, 0), Vec3(0, 1, 0), {0, 1, 0, 0}, {0.5, 0.5, 0, 0});
  const std::vector<Mat4> matrices = {translation(Vec3(2, 0, 0)), translation(Vec3(0, 4, 0))};
  const Posed p = lbs(matrices, m);
  EXPECT_VEC3_NEAR(p.positions[0], Vec3(2, 3, 0), 1e-15);
  // 90 deg apart about Z: the matrices' mean is a rotation by 45 deg times cos(45 deg).
  const std::vector<Mat4> turned = {Mat4(1.0), rotation(Vec3(0, 0, kPi / 2))};
  const Posed q = lbs(turned, m);
  EXPECT_VEC3_NEAR(q.positions[0], 0.5 * (Vec3(1, 1, 0) + Vec3(-1, 1, 0)), 1e-15);
  EXPECT_VEC3_NEAR(q.normals[0], glm::normalize(Vec3(-1, 1, 0)), 1e-15);
}

TEST(SkinLbs, WeightsAreNotRenormalised) {
  Mesh m;
  m.add(Vec3(2, 0, 0), Vec3(1, 0, 0), {0, 0, 0, 0}, {0.25, 0, 0, 0});
  const std::vector<Mat4> matrices = {translation(Vec3(0, 8, 0))};
  EXPECT_VEC3_NEAR(lbs(matrices, m).positions[0], Vec3(0.5, 2, 0), 1e-15);
}

TEST(SkinLbs, AllWeightsZeroGoesToTheOrigin) {
  Mesh m;
  m.add(Vec3(3, 4, 5), Vec3(0, 1, 0), {0, 1, 0, 0}, {0, 0, 0, 0});
  const std::vector<Mat4> matrices = {translation(Vec3(1, 1, 1)), translation(Vec3(2, 2, 2))};
  const Posed p = lbs(matrices, m);
  EXPECT_VEC3_NEAR(p.positions[0], Vec3(0.0), 0.0);
  EXPECT_VEC3_NEAR(p.normals[0], Vec3(0.0), 0.0);  // singular blend: zero, not NaN
  const Posed d = dqs(matrices, m);
  EXPECT_VEC3_NEAR(d.positions[0], Vec3(0.0), 0.0);
  EXPECT_VEC3_NEAR(d.normals[0], Vec3(0.0), 0.0);
}

// A zero weight is never looked up: joint 2 lies past the span's end, where the backing array
// holds a NaN matrix; reading it would make the vertex NaN (0 * NaN is NaN).
TEST(SkinLbs, AZeroWeightOnAJointPastTheEndCostsNothing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Mat4> backing = {translation(Vec3(1, 0, 0)), translation(Vec3(0, 1, 0)), Mat4(nan)};
  const std::span<const Mat4> matrices(backing.data(), 2);
  Mesh m;
  m.add(Vec3(0, 0, 1), Vec3(0, 0, 1), {2, 0, 1, 2}, {0, 0.5, 0.5, 0});
  const Posed p = lbs(matrices, m);
  EXPECT_VEC3_NEAR(p.positions[0], Vec3(0.5, 0.5, 1), 1e-15);
  EXPECT_VEC3_NEAR(p.normals[0], Vec3(0, 0, 1), 1e-15);
  // Likewise for DQS: a NaN DqsJoint past the end of the span it is given.
  std::vector<DqsJoint> dq;
  ASSERT_EQ(prepare_dqs(matrices, dq), std::nullopt);
  dq.push_back({Quat::xyzw(nan, nan, nan, nan), Quat::xyzw(nan, nan, nan, nan), Mat3(nan)});
  Posed d{std::vector<Vec3>(1), std::vector<Vec3>(1)};
  skin_dqs({.matrices = matrices, .positions = m.positions, .normals = m.normals, .sets = 1, .joints = m.joints,
            .weights = m.weights, .out_positions = d.positions, .out_normals = d.normals},
           std::span<const DqsJoint>(dq.data(), 2));
  EXPECT_VEC3_NEAR(d.positions[0], Vec3(0.5, 0.5, 1), 1e-15);
  EXPECT_VEC3_NEAR(d.normals[0], Vec3(0, 0, 1), 1e-15);
}

TEST(SkinLbs, ReadsEveryInfluenceSet) {
  // Two sets: the vertex's weight is on set 1's second slot.
  const std::vector<Vec3> positions = {Vec3(1, 0, 0)};
  const std::vector<std::uint16_t> joints = {0, 0, 0, 0, 0, 1, 0, 0};
  const std::vector<double> weights = {0.5, 0, 0, 0, 0, 0.5, 0, 0};
  const std::vector<Mat4> matrices = {Mat4(1.0), translation(Vec3(0, 0, 2))};
  std::vector<Vec3> out(1), out_dqs(1);
  const SkinningJob job{.matrices = matrices, .positions = positions, .normals = {}, .sets = 2, .joints = joints,
                        .weights = weights, .out_positions = out, .out_normals = {}};
  skin_lbs(job);
  EXPECT_VEC3_NEAR(out[0], Vec3(1, 0, 1), 1e-15);
  std::vector<DqsJoint> d;
  ASSERT_EQ(prepare_dqs(matrices, d), std::nullopt);
  SkinningJob job_dqs = job;
  job_dqs.out_positions = out_dqs;
  skin_dqs(job_dqs, d);
  EXPECT_VEC3_NEAR(out_dqs[0], Vec3(1, 0, 1), 1e-15);
}

// Normals turn by the inverse transpose of the blended 3x3 part (glTF 2.0 3.7.3.3), here a
// rotation times a non-uniform scale, blended with a second joint: compared with glm's
// inverse(transpose(M)) and unit length.
TEST(SkinLbs, NormalsTurnByTheInverseTransposeUnderNonUniformScale) {
  const std::vector<Mat4> matrices = {
      rigid(Vec3(0.3, -0.2, 0.9), Vec3(1, 2, 3)) * scaling(Vec3(3, 0.5, 1.5)),
      rigid(Vec3(-0.6, 0.1, 0.2), Vec3(0, -1, 0)) * scaling(Vec3(0.2, 2, 1))};
  Mesh m;
  for (const auto& [label, n] : samples::points()) {
    if (glm::length(n) < 1e-3) continue;
    m.add(Vec3(0.1, 0.2, 0.3) + n, glm::normalize(n), {0, 1, 0, 0}, {0.7, 0.3, 0, 0});
    m.add(n, glm::normalize(n), {1, 0, 0, 0}, {1, 0, 0, 0});
  }
  const Posed p = lbs(matrices, m);
  for (std::size_t v = 0; v < m.positions.size(); ++v) {
    SCOPED_TRACE(v);
    const double w0 = m.weights[4 * v], w1 = m.weights[4 * v + 1];
    const Mat4 blend = w0 * matrices[m.joints[4 * v]] + w1 * matrices[m.joints[4 * v + 1]];
    EXPECT_VEC3_NEAR(p.positions[v], apply(blend, m.positions[v]), 1e-12 * (1 + glm::length(m.positions[v])));
    const Vec3 want = glm::normalize(glm::inverse(glm::transpose(Mat3(blend))) * m.normals[v]);
    EXPECT_VEC3_NEAR(p.normals[v], want, 1e-13);
    EXPECT_NEAR(glm::length(p.normals[v]), 1.0, 1e-14);
  }
}

// Under a mirroring blend (det < 0) the normal keeps det's sign (skinning.h): it stays the
// normal of the posed triangle by the right-hand rule, which is the inverse transpose's negative.
TEST(SkinLbs, AMirroringBlendKeepsTheNormalOfThePosedTriangle) {
  const std::vector<Mat4> matrices = {rigid(Vec3(0.2, 0.4, 0.1), Vec3(1, 0, 0)) * scaling(Vec3(-1, 2, 1))};
  Mesh m;
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);  // counter-clockwise about +Z
  for (const Vec3& p : {a, b, c}) m.add(p, Vec3(0, 0, 1), {0, 0, 0, 0}, {1, 0, 0, 0});
  const Posed p = lbs(matrices, m);
  const Vec3 face = glm::normalize(glm::cross(p.positions[1] - p.positions[0], p.positions[2] - p.positions[0]));
  EXPECT_VEC3_NEAR(p.normals[0], face, 1e-14);
  EXPECT_VEC3_NEAR(p.normals[0], -glm::normalize(glm::inverse(glm::transpose(Mat3(matrices[0]))) * Vec3(0, 0, 1)),
                   1e-14);
}

// Rigid joint matrices, each vertex on one joint: DQS is exactly a rigid motion, as LBS.
TEST(SkinDqs, EqualsLbsForRigidSingleInfluenceVertices) {
  std::vector<Mat4> matrices;
  for (const auto& [label, r] : samples::rotations())
    matrices.push_back(translation(Vec3(0.5, -2, 3) * (1.0 + static_cast<double>(matrices.size()) / 10)) *
                       Mat4(r.matrix()));
  Mesh m;
  for (std::size_t j = 0; j < matrices.size(); ++j)
    for (const auto& [label, p] : samples::points()) {
      const Vec3 n = normal_at(p);
      // The weight on one of four slots; the others name other joints with weight 0.
      const auto k = static_cast<int>(j % 4);
      std::array<std::uint16_t, 4> js = {0, 1, 2, 3};
      std::array<double, 4> ws = {0, 0, 0, 0};
      js[static_cast<std::size_t>(k)] = static_cast<std::uint16_t>(j);
      ws[static_cast<std::size_t>(k)] = 1;
      m.add(p, n, js, ws);
    }
  expect_same_pose(dqs(matrices, m), lbs(matrices, m), m, 1e-12);
}

// Scale and shear are taken apart from the rigid part: one joint with a uniform or non-uniform
// scale (and a rotation and translation) poses its own vertices as LBS does, normals included;
// and two joints that differ in stretch only blend it as LBS does.
TEST(SkinDqs, EqualsLbsUnderUniformAndNonUniformScale) {
  for (const Vec3& s : {Vec3(2.5, 2.5, 2.5), Vec3(0.5, 3, 1.25)}) {
    SCOPED_TRACE(s.y);
    const Mat4 motion = rigid(Vec3(0.4, -1.1, 0.7), Vec3(0.3, 1.5, -2));
    // Scale in the joint's frame (glTF's T R S), and scale before an ibm rotation (a stretch along
    // skew axes: S is not diagonal then).
    const std::vector<Mat4> matrices = {motion * scaling(s), motion * scaling(s) * rotation(Vec3(0.3, 0.2, -0.5)),
                                        motion};
    Mesh m;
    for (const auto& [label, p] : samples::points()) {
      const Vec3 n = normal_at(p);
      m.add(p, n, {0, 0, 0, 0}, {1, 0, 0, 0});
      m.add(p, n, {1, 0, 0, 0}, {1, 0, 0, 0});
      m.add(p, n, {0, 2, 0, 0}, {0.6, 0.4, 0, 0});  // same rigid part, stretch blended
    }
    expect_same_pose(dqs(matrices, m), lbs(matrices, m), m, 1e-11);
  }
}

// Weights that do not sum to 1 (CesiumMan's sum to 0.18 at worst): LBS scales the blend by their
// sum, as glTF's formula says; DQS normalises the rigid part, and divides the stretch blend by
// the sum alike, so the vertex moves as with the weights renormalised.
TEST(SkinDqs, RenormalisesWeightsThatDoNotSumToOne) {
  const std::vector<Mat4> matrices = {rigid(Vec3(0.1, 0.5, -0.2), Vec3(1, 2, 3)),
                                      rigid(Vec3(-0.3, 0.2, 0.4), Vec3(0, 1, -1)) * scaling(Vec3(1.5, 0.5, 2))};
  Mesh scaled, normal;
  for (const auto& [label, p] : samples::points()) {
    const Vec3 n = normal_at(p);
    scaled.add(p, n, {0, 0, 0, 0}, {0.18, 0, 0, 0});
    normal.add(p, n, {0, 0, 0, 0}, {1, 0, 0, 0});
    scaled.add(p, n, {0, 1, 0, 0}, {0.3, 0.2, 0, 0});
    normal.add(p, n, {0, 1, 0, 0}, {0.6, 0.4, 0, 0});
  }
  expect_same_pose(dqs(matrices, scaled), dqs(matrices, normal), scaled, 1e-12);
  const Posed l = lbs(matrices, scaled);
  EXPECT_VEC3_NEAR(l.positions[2], 0.18 * apply(matrices[0], scaled.positions[2]), 1e-12);
}

// A joint matrix is the same whether its rotation was written as q or -q; what DQS must handle is
// two joints whose quaternions land in opposite hemispheres. Turns of 170 and 190 deg about Z are
// 20 deg apart, but their unit quaternions with w >= 0 have a negative dot product: blended
// without the first influence's hemisphere they would cancel to about the identity. Half and
// half, the vertex must turn by 180 deg, in either influence order.
TEST(SkinDqs, BlendsInTheHemisphereOfTheFirstInfluence) {
  const Quat q170 = So3::exp(Vec3(0, 0, 170 * kPi / 180)).quat();
  const Quat q190 = So3::exp(Vec3(0, 0, 190 * kPi / 180)).quat();
  EXPECT_MAT3_NEAR(to_matrix(q190), to_matrix(-q190), 1e-15);
  const std::vector<Mat4> matrices = {Mat4(to_matrix(q170)), Mat4(to_matrix(-q190)), Mat4(to_matrix(q190))};
  std::vector<DqsJoint> joints;
  ASSERT_EQ(prepare_dqs(matrices, joints), std::nullopt);
  // Joints 1 and 2 are one matrix: whichever quaternion prepare_dqs picks, it picks one.
  EXPECT_QUAT_NEAR(joints[1].real, joints[2].real, 1e-15);
  Mesh m;
  m.add(Vec3(1, 0, 0), Vec3(1, 0, 0), {0, 1, 0, 0}, {0.5, 0.5, 0, 0});
  m.add(Vec3(1, 0, 0), Vec3(1, 0, 0), {2, 0, 0, 0}, {0.5, 0.5, 0, 0});
  m.add(Vec3(0, 2, 0), Vec3(0, 1, 0), {0, 2, 0, 0}, {0.5, 0.5, 0, 0});
  const Posed d = dqs(matrices, m);
  EXPECT_VEC3_NEAR(d.positions[0], Vec3(-1, 0, 0), 1e-12);
  EXPECT_VEC3_NEAR(d.positions[1], Vec3(-1, 0, 0), 1e-12);
  EXPECT_VEC3_NEAR(d.positions[2], Vec3(0, -2, 0), 1e-12);
  EXPECT_VEC3_NEAR(d.normals[0], Vec3(-1, 0, 0), 1e-12);
  // LBS averages the matrices: the same direction, shrunk by cos(10 deg).
  const Posed l = lbs(matrices, m);
  EXPECT_VEC3_NEAR(l.positions[0], Vec3(-std::cos(10 * kPi / 180), 0, 0), 1e-12);
}

// The candy wrapper (Kavan et al. 2008, figure 1): a cylinder along X, skinned to two joints by a
// smooth ramp, the second joint twisted 180 deg about the cylinder's axis. LBS collapses the
// middle ring to the axis; DQS keeps every ring's radius. The axis runs through (0, 1, -2), not the
// origin, so the rotation's translation part is exercised too.
TEST(SkinDqs, KeepsTheRadiusOfATwistedCylinderWhereLbsCollapses) {
  const Vec3 axis_point(0, 1, -2);
  const double radius = 0.25, length = 2.0;
  const int rings = 21, around = 16;
  Mesh m;
  std::vector<double> ring_x;
  for (int i = 0; i < rings; ++i) {
    const double x = length * i / (rings - 1);
    ring_x.push_back(x);
    // smoothstep from x = 0.5 to 1.5: w1 = 0.5 at the middle ring
    const double u = std::clamp((x - 0.5) / 1.0, 0.0, 1.0), w1 = u * u * (3 - 2 * u);
    for (int k = 0; k < around; ++k) {
      const double a = 2 * kPi * k / around;
      const Vec3 radial(0, std::cos(a), std::sin(a));
      m.add(axis_point + Vec3(x, 0, 0) + radius * radial, radial, {0, 1, 0, 0}, {1 - w1, w1, 0, 0});
    }
  }
  // Joint 1 sits at the middle of the cylinder (its inverse bind matrix takes the mesh there) and
  // is posed twisted by 180 deg about X.
  const Mat4 bind1 = translation(axis_point + Vec3(1, 0, 0));
  const std::vector<Mat4> world = {Mat4(1.0), bind1 * rotation(Vec3(kPi, 0, 0))};
  const std::vector<Mat4> ibm = {Mat4(1.0), glm::inverse(bind1)};
  std::vector<Mat4> matrices(2);
  joint_matrices(world, ibm, matrices);
  const Posed l = lbs(matrices, m), d = dqs(matrices, m);
  auto ring_radius = [&](const Posed& p, int i) {
    double r_min = 1e300, r_max = 0;
    for (int k = 0; k < around; ++k) {
      const Vec3 q = p.positions[static_cast<std::size_t>(i * around + k)] - axis_point;
      const double r = std::hypot(q.y, q.z);
      r_min = std::min(r_min, r), r_max = std::max(r_max, r);
      EXPECT_NEAR(q.x, ring_x[static_cast<std::size_t>(i)], 1e-12) << "ring " << i << " left its plane";
    }
    return std::pair(r_min, r_max);
  };
  const int middle = rings / 2;
  EXPECT_LT(ring_radius(l, middle).second, 1e-12) << "LBS collapses the middle ring onto the axis";
  for (int i = 0; i < rings; ++i) {
    SCOPED_TRACE(i);
    const auto [r_min, r_max] = ring_radius(d, i);
    EXPECT_NEAR(r_min, radius, 0.02 * radius);
    EXPECT_NEAR(r_max, radius, 0.02 * radius);
  }
  // The ends are rigid: DQS and LBS agree there.
  for (int k = 0; k < around; ++k) {
    EXPECT_VEC3_NEAR(d.positions[static_cast<std::size_t>(k)], l.positions[static_cast<std::size_t>(k)], 1e-12);
    const auto last = static_cast<std::size_t>((rings - 1) * around + k);
    EXPECT_VEC3_NEAR(d.positions[last], l.positions[last], 1e-12);
  }
}

TEST(PrepareDqs, ReturnsTheFirstMirroredOrSingularJoint) {
  std::vector<DqsJoint> joints;
  const std::vector<Mat4> fine = {Mat4(1.0), rigid(Vec3(0, 1, 0), Vec3(1, 2, 3)) * scaling(Vec3(1, 2, 3))};
  EXPECT_EQ(prepare_dqs(fine, joints), std::nullopt);
  ASSERT_EQ(joints.size(), 2u);
  EXPECT_ROT_NEAR(joints[1].real, So3::exp(Vec3(0, 1, 0)).quat(), 1e-12);
  EXPECT_MAT3_NEAR(joints[1].stretch, Mat3(1, 0, 0, 0, 2, 0, 0, 0, 3), 1e-12);
  const std::vector<Mat4> mirrored = {Mat4(1.0), Mat4(1.0), rigid(Vec3(0.2, 0, 0), Vec3(1, 0, 0)) * scaling(Vec3(1, -1, 1)),
                                      scaling(Vec3(-1, -1, -1))};
  EXPECT_EQ(prepare_dqs(mirrored, joints), std::optional<std::size_t>(2));
  const std::vector<Mat4> singular = {Mat4(1.0), scaling(Vec3(1, 0, 1))};
  EXPECT_EQ(prepare_dqs(singular, joints), std::optional<std::size_t>(1));
}

}  // namespace
}  // namespace skelpipe
