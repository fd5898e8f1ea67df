#include "skelpipe/kin/jacobian.h"

#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "skelpipe/math/eigen.h"
#include "skelpipe/math/se3.h"
#include "support/math_samples.h"

namespace skelpipe {
namespace {

using samples::kPi;

// A chain written out by hand: a root frame in the world, then joints whose local rotation is
// exp(r_j) and local offset t_j (from the previous joint), then the effector's offset from the
// last joint. World transforms by plain products, independent of the code under test.
struct Chain {
  Se3 root;
  std::vector<Vec3> rotvec;  // r_j
  std::vector<Vec3> offset;  // t_j
  Se3 effector;              // last joint -> effector

  // World transform of the joints' parent frames and of the effector, with the root and joint
  // rotations given.
  Se3 effector_frame(const Se3& root_frame, const std::vector<So3>& local) const {
    Se3 w = root_frame;
    for (std::size_t j = 0; j < local.size(); ++j) w = w * Se3(local[j], offset[j]);
    return w * effector;
  }
  std::vector<So3> local_rotations() const {
    std::vector<So3> out;
    for (const Vec3& r : rotvec) out.push_back(So3::exp(r));
    return out;
  }
  std::vector<BallJoint> ball_joints() const {
    std::vector<BallJoint> out;
    Se3 w = root;
    for (std::size_t j = 0; j < rotvec.size(); ++j) {
      BallJoint b;
      b.parent_frame = w.rotation;
      b.centre = w * offset[j];
      b.rotvec = rotvec[j];
      out.push_back(b);
      w = w * Se3(So3::exp(rotvec[j]), offset[j]);
    }
    return out;
  }
};

// Chains whose joint angles are near 0, near pi, and in between.
std::vector<samples::Labeled<Chain>> chains() {
  const Vec3 skew = samples::unit(Vec3(0.3, -0.5, 0.8));
  const Se3 root(So3::exp(Vec3(0.4, -1.2, 0.3)), Vec3(0.5, 1.0, -0.2));
  const std::vector<Vec3> offsets = {Vec3(0, 0.4, 0), Vec3(0.1, 0.3, 0), Vec3(0, 0.25, 0.05)};
  const Se3 effector(So3::exp(Vec3(0, 0, 0.3)), Vec3(0, 0.1, 0.02));
  std::vector<samples::Labeled<Chain>> out = {
      {"all joints at 1e-9 rad", {root, {1e-9 * skew, Vec3(0, 1e-9, 0), Vec3(0.0)}, offsets, effector}},
      {"all joints near pi", {root, {(kPi - 1e-6) * skew, Vec3(kPi - 1e-6, 0, 0), (kPi - 1e-5) * samples::unit(Vec3(1, 1, 1))}, offsets, effector}},
      {"mixed", {root, {Vec3(0.3, 0.2, -0.1), (kPi - 1e-6) * skew, Vec3(0, 0, 0)}, offsets, effector}},
  };
  auto g = samples::rng(21);
  std::uniform_real_distribution<double> angle(0.0, kPi);
  for (int i = 0; i < 6; ++i) {
    Chain c{root, {}, offsets, effector};
    for (int j = 0; j < 3; ++j) c.rotvec.push_back(angle(g) * samples::random_unit_vector(g));
    out.push_back({samples::random_label("chain", i), c});
  }
  return out;
}

// The effector frame and a carried point after moving degree of freedom `dof` by h.
Se3 perturbed(const Chain& c, BallParametrisation p, Eigen::Index dof, double h) {
  Se3 root = c.root;
  std::vector<So3> local = c.local_rotations();
  if (dof < 6) {
    Vector6 xi = Vector6::Zero();
    xi(dof) = h;
    root = Se3::exp(to_twist(xi)) * root;
  } else {
    const auto j = static_cast<std::size_t>((dof - 6) / 3);
    Vec3 d(0.0);
    d[static_cast<int>((dof - 6) % 3)] = h;
    const So3 parent = c.ball_joints()[j].parent_frame;
    local[j] = p == BallParametrisation::increment ? So3::exp(parent.inverse() * d) * local[j]
                                                    : So3::exp(c.rotvec[j] + d);
  }
  return c.effector_frame(root, local);
}

TEST(ChainJacobian, FrameAndPointColumnsMatchCentralDifferences) {
  const double h = 1e-6;
  const Vec3 carried_local(0.05, -0.02, 0.1);  // a point fixed to the effector frame
  for (BallParametrisation p : {BallParametrisation::increment, BallParametrisation::exp_coords}) {
    for (const auto& [label, c] : chains()) {
      SCOPED_TRACE(label + (p == BallParametrisation::increment ? ", increment" : ", exp_coords"));
      const std::vector<BallJoint> joints = c.ball_joints();
      const ChainDofs dofs{true, joints, p};
      Eigen::Matrix<double, 6, Eigen::Dynamic> jf;
      Eigen::Matrix<double, 3, Eigen::Dynamic> jp;
      const Se3 at = c.effector_frame(c.root, c.local_rotations());
      const Vec3 point = at * carried_local;
      frame_jacobian(dofs, jf);
      point_jacobian(dofs, point, jp);
      ASSERT_EQ(jf.cols(), 6 + 9);
      ASSERT_EQ(jp.cols(), 6 + 9);
      for (Eigen::Index k = 0; k < jf.cols(); ++k) {
        SCOPED_TRACE("column " + std::to_string(k));
        const Se3 plus = perturbed(c, p, k, h), minus = perturbed(c, p, k, -h);
        const Vector6 numeric = (to_eigen((plus * at.inverse()).log()) - to_eigen((minus * at.inverse()).log())) / (2 * h);
        EXPECT_LE((numeric - jf.col(k)).norm(), 1e-8 * (1 + jf.col(k).norm()));
        const Eigen::Vector3d point_numeric = to_eigen((plus * carried_local - minus * carried_local) / (2 * h));
        EXPECT_LE((point_numeric - jp.col(k)).norm(), 1e-8 * (1 + jp.col(k).norm()));
      }
    }
  }
}

// Without a free root the ball columns come first, and the output keeps its storage when reused.
TEST(ChainJacobian, FixedRootHasOnlyBallColumns) {
  const Chain c = chains()[2].value;
  const std::vector<BallJoint> joints = c.ball_joints();
  Eigen::Matrix<double, 6, Eigen::Dynamic> with_root, without;
  frame_jacobian(ChainDofs{true, joints}, with_root);
  frame_jacobian(ChainDofs{false, joints}, without);
  ASSERT_EQ(without.cols(), 9);
  EXPECT_EQ(without, with_root.rightCols(9));
  const double* storage = without.data();
  frame_jacobian(ChainDofs{false, joints}, without);
  EXPECT_EQ(without.data(), storage);
}

}  // namespace
}  // namespace skelpipe
