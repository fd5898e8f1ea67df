// IK solvers with known answers: planar arms (law of cosines), a frame target on a 3-link arm,
// the analytic two-bone solution against damped least squares, targets out of reach, straight
// (singular) legs, joint limits and two legs solved together.
#include "skelpipe/kin/ik_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

namespace skelpipe {
namespace {

constexpr double kPi = std::numbers::pi;

// A serial chain along +X: joint 0 at `base`, joint i at offset (lengths[i-1], 0, 0) from i-1.
std::vector<IkJoint> arm(const std::vector<double>& lengths, Se3 base = Se3::identity()) {
  std::vector<IkJoint> joints(lengths.size() + 1);
  joints[0].base = base;
  for (std::size_t i = 1; i < joints.size(); ++i) {
    joints[i].parent = static_cast<int>(i) - 1;
    joints[i].offset = Vec3(lengths[i - 1], 0, 0);
  }
  return joints;
}

Vec3 position(const std::vector<IkJoint>& joints, std::size_t j) {
  std::vector<Se3> world;
  ik_world_frames(joints, world);
  return world[j].translation;
}

Se3 frame(const std::vector<IkJoint>& joints, std::size_t j) {
  std::vector<Se3> world;
  ik_world_frames(joints, world);
  return world[j];
}

IkSettings tight() {
  IkSettings s;
  s.tolerance_m = 1e-10;
  s.max_iterations = 200;
  return s;
}

TEST(IkSolver, PlanarTwoLinkArmReachesItsTargetWithTheLawOfCosinesElbow) {
  const double l1 = 0.5, l2 = 0.4;
  for (const Vec3 target : {Vec3(0.6, 0.3, 0), Vec3(-0.2, 0.7, 0), Vec3(0.15, -0.4, 0)}) {
    SCOPED_TRACE(target.x);
    std::vector<IkJoint> joints = arm({l1, l2});
    joints[1].rotation = So3::from_angle_axis(0.3, Vec3(0, 0, 1));  // bent in the XY plane, elbow "left"
    IkSolver solver;
    const IkResult r = solver.solve_dls(joints, std::vector<IkTarget>{{2, target, std::nullopt, 1}}, tight());
    EXPECT_TRUE(r.converged);
    EXPECT_LT(glm::length(position(joints, 2) - target), 1e-9);
    EXPECT_NEAR(position(joints, 1).z, 0, 1e-9) << "the arm stays in its plane";
    // The elbow's angle is the law of cosines' (the chain's own redundancy cannot change it).
    const double d2 = glm::dot(target, target);
    const double expected = std::acos((d2 - l1 * l1 - l2 * l2) / (2 * l1 * l2));
    EXPECT_NEAR(joints[1].rotation.angle(), expected, 1e-8);
    EXPECT_NEAR(glm::length(position(joints, 1) - position(joints, 0)), l1, 1e-12);
    EXPECT_NEAR(glm::length(position(joints, 2) - position(joints, 1)), l2, 1e-12);
  }
}

TEST(IkSolver, ThreeLinkArmReachesAPositionAndTheLastLinksOrientation) {
  // The tip (joint 3) at `target` and the last link's frame (joint 2, whose +X is the link) turned
  // by phi: the wrist must sit at target - l3 (cos phi, sin phi), which makes the first two links
  // a 2-link problem with a known elbow angle.
  const double l1 = 0.5, l2 = 0.4, l3 = 0.2, phi = 0.8;
  const Vec3 target(0.55, 0.45, 0);
  const So3 orientation = So3::from_angle_axis(phi, Vec3(0, 0, 1));
  std::vector<IkJoint> joints = arm({l1, l2, l3});
  joints[1].rotation = So3::from_angle_axis(0.4, Vec3(0, 0, 1));
  joints[2].rotation = So3::from_angle_axis(0.2, Vec3(0, 0, 1));
  IkSolver solver;
  const Vec3 wrist = target - l3 * Vec3(std::cos(phi), std::sin(phi), 0);
  const std::vector<IkTarget> targets{{3, target, std::nullopt, 1}, {2, wrist, orientation, 1}};
  const IkResult r = solver.solve_dls(joints, targets, tight());
  EXPECT_TRUE(r.converged);
  EXPECT_LT(glm::length(position(joints, 3) - target), 1e-9);
  EXPECT_LT((orientation * frame(joints, 2).rotation.inverse()).angle(), 1e-9);
  EXPECT_LT(glm::length(position(joints, 2) - wrist), 1e-9);
  const double d2 = glm::dot(wrist, wrist);
  EXPECT_NEAR(joints[1].rotation.angle(), std::acos((d2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)), 1e-7);
}

// A leg hanging down -Y from a hip at (0, 1, 0): hip, knee (0.45 below), ankle (0.45 below).
std::vector<IkJoint> leg(double knee_bend) {
  std::vector<IkJoint> joints(3);
  joints[0].base = Se3(So3::identity(), Vec3(0, 1, 0));
  joints[1].parent = 0;
  joints[1].offset = Vec3(0, -0.45, 0);
  joints[1].rotation = So3::from_angle_axis(knee_bend, Vec3(1, 0, 0));
  joints[2].parent = 1;
  joints[2].offset = Vec3(0, -0.45, 0);
  return joints;
}

double interior_knee_angle(const std::vector<IkJoint>& joints) {
  const Vec3 a = position(joints, 0), b = position(joints, 1), c = position(joints, 2);
  return std::acos(glm::dot(glm::normalize(a - b), glm::normalize(c - b)));
}

TEST(TwoBoneIk, ReachesTheTargetWithTheKneeInItsPlane) {
  for (const Vec3 target : {Vec3(0.1, 0.25, 0.15), Vec3(-0.2, 0.4, -0.1), Vec3(0.05, 0.6, 0.3)}) {
    SCOPED_TRACE(target.x);
    std::vector<IkJoint> joints = leg(-0.3);  // knee bent forward (+Z)
    const Vec3 hip = position(joints, 0), old_knee = position(joints, 1);
    const double left = solve_two_bone(joints, 0, 1, 2, target, Vec3(0, 0, 1));
    EXPECT_EQ(left, 0);
    EXPECT_LT(glm::length(position(joints, 2) - target), 1e-12);
    EXPECT_NEAR(glm::length(position(joints, 1) - hip), 0.45, 1e-12);
    EXPECT_NEAR(glm::length(position(joints, 2) - position(joints, 1)), 0.45, 1e-12);
    // The new knee lies in the plane through hip, target and the old knee, on the old knee's side.
    const Vec3 normal = glm::normalize(glm::cross(target - hip, old_knee - hip));
    EXPECT_NEAR(glm::dot(position(joints, 1) - hip, normal), 0, 1e-12);
    const Vec3 u = glm::normalize(target - hip);
    auto side = [&](const Vec3& p) { return glm::dot((p - hip) - glm::dot(p - hip, u) * u, glm::cross(normal, u)); };
    EXPECT_GT(side(position(joints, 1)) * side(old_knee), 0);
  }
}

TEST(TwoBoneIk, AgreesWithDampedLeastSquaresOnWhatTheTargetDecides) {
  // Any solution that reaches the target has the same interior knee angle (law of cosines) and
  // bone lengths; the two methods differ only in the swivel about the hip-target line.
  const Vec3 target(0.1, 0.3, 0.2);
  std::vector<IkJoint> analytic = leg(-0.3), numeric = leg(-0.3);
  solve_two_bone(analytic, 0, 1, 2, target, Vec3(0, 0, 1));
  IkSolver solver;
  const IkResult r = solver.solve_dls(numeric, std::vector<IkTarget>{{2, target, std::nullopt, 1}}, tight());
  EXPECT_TRUE(r.converged);
  EXPECT_LT(glm::length(position(numeric, 2) - target), 1e-9);
  EXPECT_NEAR(interior_knee_angle(numeric), interior_knee_angle(analytic), 1e-7);
  EXPECT_NEAR(glm::length(position(numeric, 1) - position(numeric, 0)), 0.45, 1e-12);
  EXPECT_NEAR(glm::length(position(numeric, 2) - position(numeric, 1)), 0.45, 1e-12);
}

TEST(TwoBoneIk, SetsTheEffectorsWorldOrientation) {
  std::vector<IkJoint> joints = leg(-0.3);
  const So3 flat = So3::from_angle_axis(0.3, glm::normalize(Vec3(1, 2, 0)));
  solve_two_bone(joints, 0, 1, 2, Vec3(0.1, 0.25, 0.1), Vec3(0, 0, 1), flat);
  EXPECT_LT((flat * frame(joints, 2).rotation.inverse()).angle(), 1e-12);
}

TEST(TwoBoneIk, AnUnreachableTargetLeavesTheLegStraightTowardsIt) {
  std::vector<IkJoint> joints = leg(-0.3);
  const Vec3 hip = position(joints, 0), target = hip + Vec3(0.6, -0.8, 0);  // 1.0 away; the leg is 0.9
  const double left = solve_two_bone(joints, 0, 1, 2, target, Vec3(0, 0, 1));
  EXPECT_NEAR(left, 0.1, 1e-12);
  EXPECT_LT(glm::length(position(joints, 2) - (hip + 0.9 * glm::normalize(target - hip))), 1e-12);
}

TEST(TwoBoneIk, AStraightLegBendsTowardsThePole) {
  std::vector<IkJoint> joints = leg(0);  // straight: no bend plane of its own
  const Vec3 target(0, 0.4, 0);          // straight below the hip, 0.6 away
  solve_two_bone(joints, 0, 1, 2, target, Vec3(0, 0, 1));
  EXPECT_LT(glm::length(position(joints, 2) - target), 1e-12);
  EXPECT_GT(position(joints, 1).z, 0.1) << "the knee went forward, towards the pole";
  EXPECT_NEAR(position(joints, 1).x, 0, 1e-12);
}

TEST(TwoBoneIk, AThighOnTheHipTargetLineKeepsTheKneeOnItsSide) {
  // The thigh points straight at the target; the knee stands out +Z from the hip-foot line. The
  // knee must stay on that side (a flip would hyperextend it).
  std::vector<IkJoint> joints = leg(-0.6);  // knee bent: the foot comes forward (+Z)
  const Vec3 hip = position(joints, 0), knee = position(joints, 1), foot = position(joints, 2);
  const Vec3 target = hip + 0.8 * glm::normalize(knee - hip);  // on the thigh's line
  auto off_line = [&](const Vec3& p, const Vec3& from, const Vec3& to) {
    const Vec3 d = glm::normalize(to - from);
    return (p - from) - glm::dot(p - from, d) * d;
  };
  const double before = glm::dot(off_line(knee, hip, foot), Vec3(0, 0, 1));
  ASSERT_LT(before, 0) << "the knee stands out backwards from the hip-foot line as bent";
  solve_two_bone(joints, 0, 1, 2, target, Vec3(0, 0, 1));
  EXPECT_LT(glm::length(position(joints, 2) - target), 1e-12);
  EXPECT_LT(glm::dot(off_line(position(joints, 1), hip, target), Vec3(0, 0, 1)), 0) << "same side as before";
}

TEST(TwoBoneIk, ATargetAtTheHipWithEqualBonesStaysFinite) {
  std::vector<IkJoint> joints = leg(-0.3);
  solve_two_bone(joints, 0, 1, 2, position(joints, 0), Vec3(0, 0, 1));
  for (const IkJoint& j : joints) EXPECT_TRUE(std::isfinite(j.rotation.quat().w) && std::isfinite(j.rotation.quat().x));
  EXPECT_LT(glm::length(position(joints, 2) - position(joints, 0)), 1e-9);
}

TEST(IkSolver, AnUnreachableTargetEndsAtTheClosestPoint) {
  std::vector<IkJoint> joints = arm({0.5, 0.4});
  joints[1].rotation = So3::from_angle_axis(0.5, Vec3(0, 0, 1));
  const Vec3 target(0.3, 1.5, 0.2);
  IkSolver solver;
  IkSettings s = tight();
  const IkResult r = solver.solve_dls(joints, std::vector<IkTarget>{{2, target, std::nullopt, 1}}, s);
  EXPECT_FALSE(r.converged);
  EXPECT_LE(r.iterations, s.max_iterations);
  const Vec3 closest = 0.9 * glm::normalize(target);
  EXPECT_LT(glm::length(position(joints, 2) - closest), 1e-4);
  EXPECT_NEAR(r.max_position_error_m, glm::length(target) - 0.9, 1e-4);
}

TEST(IkSolver, AStraightLegDoesNotBlowUp) {
  // Straight and aimed at the target: no joint can move the foot along the leg to first order
  // (the Jacobian loses a rank). Out of reach straight ahead, and within reach straight ahead.
  for (const double distance : {1.2, 0.7}) {
    SCOPED_TRACE(distance);
    std::vector<IkJoint> joints = leg(0);
    const Vec3 target(0, 1 - distance, 0);
    IkSolver solver;
    IkSettings s = tight();
    const IkResult r = solver.solve_dls(joints, std::vector<IkTarget>{{2, target, std::nullopt, 1}}, s);
    EXPECT_LE(r.iterations, s.max_iterations);
    for (const IkJoint& j : joints) EXPECT_TRUE(std::isfinite(j.rotation.quat().w));
    EXPECT_NEAR(glm::length(position(joints, 1) - position(joints, 0)), 0.45, 1e-12);
    EXPECT_NEAR(glm::length(position(joints, 2) - position(joints, 1)), 0.45, 1e-12);
    EXPECT_LE(r.max_position_error_m, std::abs(distance - 0.9) + 1e-12) << "never further than it began";
  }
}

TEST(IkSolver, NoJointTurnsMoreThanTheStepCapPerIteration) {
  std::vector<IkJoint> joints = arm({0.5, 0.4});
  joints[1].rotation = So3::from_angle_axis(0.2, Vec3(0, 0, 1));
  IkSettings s;
  s.max_iterations = 1;  // one step exactly
  s.max_step_rad = 0.05;
  const std::vector<IkJoint> before = joints;
  IkSolver solver;
  solver.solve_dls(joints, std::vector<IkTarget>{{2, Vec3(-0.5, 0.5, 0), std::nullopt, 1}}, s);
  for (std::size_t j = 0; j < joints.size(); ++j)
    EXPECT_LE((joints[j].rotation * before[j].rotation.inverse()).angle(), 0.05 + 1e-12);
}

TEST(IkSolver, JointLimitsHoldInTheSolution) {
  // The knee may bend about X only, forwards, at most 60 deg; the target asks for more.
  std::vector<IkJoint> joints = leg(-0.3);
  const EulerSequence xyz = *EulerSequence::parse("XYZ");
  const double deg = kPi / 180;
  joints[1].limit = IkLimit{xyz, Vec3(-60 * deg, -1 * deg, -1 * deg), Vec3(0, 1 * deg, 1 * deg)};
  IkSolver solver;
  const IkResult r = solver.solve_dls(joints, std::vector<IkTarget>{{2, Vec3(0, 0.7, 0.1), std::nullopt, 1}}, tight());
  EXPECT_GE(r.joints_at_limit, 1);
  EXPECT_TRUE(joints[1].hit_limit);
  const Vec3 angles = so3_to_euler(xyz, joints[1].rotation).angles;
  EXPECT_GE(angles.x, -60 * deg - 1e-12);
  EXPECT_LE(angles.x, 1e-12);
  EXPECT_LE(std::abs(angles.y), 1 * deg + 1e-12);
  EXPECT_LE(std::abs(angles.z), 1 * deg + 1e-12);
  EXPECT_FALSE(r.converged) << "0.3 from the hip needs more than 60 deg of knee";
}

TEST(IkSolver, TwoLegsFromOnePelvisSolveTogether) {
  // Pelvis (may turn), two legs; both ankles get targets; the pelvis is shared by both chains.
  std::vector<IkJoint> joints(7);
  joints[0].base = Se3(So3::identity(), Vec3(0, 1, 0));
  for (int side : {0, 1}) {
    const int hip = 1 + 3 * side;
    joints[static_cast<std::size_t>(hip)].parent = 0;
    joints[static_cast<std::size_t>(hip)].offset = Vec3(side ? -0.1 : 0.1, 0, 0);
    joints[static_cast<std::size_t>(hip + 1)].parent = hip;
    joints[static_cast<std::size_t>(hip + 1)].offset = Vec3(0, -0.45, 0);
    joints[static_cast<std::size_t>(hip + 1)].rotation = So3::from_angle_axis(-0.3, Vec3(1, 0, 0));
    joints[static_cast<std::size_t>(hip + 2)].parent = hip + 1;
    joints[static_cast<std::size_t>(hip + 2)].offset = Vec3(0, -0.45, 0);
  }
  const std::vector<IkTarget> targets{{3, Vec3(0.15, 0.2, 0.1), std::nullopt, 1},
                                      {6, Vec3(-0.1, 0.25, -0.15), So3::from_angle_axis(0.2, Vec3(0, 1, 0)), 1}};
  IkSolver solver;
  const IkResult r = solver.solve_dls(joints, targets, tight());
  EXPECT_TRUE(r.converged);
  EXPECT_LT(glm::length(position(joints, 3) - targets[0].position), 1e-9);
  EXPECT_LT(glm::length(position(joints, 6) - targets[1].position), 1e-9);
  EXPECT_LT((*targets[1].orientation * frame(joints, 6).rotation.inverse()).angle(), 1e-9);
}

TEST(IkSolver, AJointNoTargetDependsOnStaysAsItWas) {
  std::vector<IkJoint> joints = arm({0.5, 0.4, 0.3});
  joints[3].rotation = So3::from_angle_axis(0.7, Vec3(0, 1, 0));  // beyond the effector (joint 2)
  const So3 before = joints[3].rotation;
  IkSolver solver;
  solver.solve_dls(joints, std::vector<IkTarget>{{2, Vec3(0.3, 0.6, 0), std::nullopt, 1}}, tight());
  EXPECT_TRUE(joints[3].rotation.quat() == before.quat());
}

}  // namespace
}  // namespace skelpipe
