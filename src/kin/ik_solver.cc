#include "skelpipe/kin/ik_solver.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "skelpipe/math/eigen.h"

namespace skelpipe {
namespace {

// The world frame joint j hangs from: its parent's, or its base.
const Se3& parent_frame(std::span<const IkJoint> joints, const std::vector<Se3>& world, std::size_t j) {
  return joints[j].parent < 0 ? joints[j].base : world[static_cast<std::size_t>(joints[j].parent)];
}

Eigen::Index rows_of(const IkTarget& t) { return t.orientation ? 6 : 3; }

// A rotation's angle within [0, pi], as So3::angle, for the orientation error.
double orientation_error(const So3& target, const So3& current) { return (target * current.inverse()).angle(); }

}  // namespace

// Clamps joint j's Euler angles into its limit; true when it had to.
bool project_onto_limit(IkJoint& j) {
  if (!j.limit) return false;
  const EulerDecomposition e = so3_to_euler(j.limit->sequence, j.rotation);
  const Vec3 clamped = glm::clamp(e.angles, j.limit->min_rad, j.limit->max_rad);
  if (clamped == e.angles) return false;
  j.rotation = euler_to_so3(j.limit->sequence, clamped);
  return true;
}

void ik_world_frames(std::span<const IkJoint> joints, std::vector<Se3>& world) {
  world.resize(joints.size());
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const Se3& p = parent_frame(joints, world, j);
    world[j] = Se3(p.rotation * joints[j].rotation, p.translation + p.rotation * joints[j].offset);
  }
}

double IkSolver::evaluate(std::span<const IkJoint> joints, std::span<const IkTarget> targets,
                          const IkSettings& settings, std::vector<Se3>& world, Eigen::VectorXd& residual) const {
  ik_world_frames(joints, world);
  Eigen::Index rows = 0;
  for (const IkTarget& t : targets) rows += rows_of(t);
  residual.resize(rows);
  Eigen::Index row = 0;
  for (const IkTarget& t : targets) {
    const Se3& e = world[static_cast<std::size_t>(t.joint)];
    const double w = std::sqrt(t.weight);
    residual.segment<3>(row) = w * to_eigen(t.position - e.translation);
    row += 3;
    if (t.orientation) {
      // The world rotation vector that turns the effector's frame onto the target's.
      residual.segment<3>(row) = w * settings.orientation_length_m * to_eigen((*t.orientation * e.rotation.inverse()).log());
      row += 3;
    }
  }
  return residual.squaredNorm();
}

void IkSolver::build_jacobian(std::span<const IkJoint> joints, std::span<const IkTarget> targets,
                              const IkSettings& settings) {
  const Eigen::Index cols = 3 * static_cast<Eigen::Index>(joints.size());
  jacobian_.setZero(residual_.size(), cols);
  point_columns_.resize(std::max(point_columns_.size(), targets.size()));
  frame_columns_.resize(std::max(frame_columns_.size(), targets.size()));
  Eigen::Index row = 0;
  std::size_t target = 0;
  for (const IkTarget& t : targets) {
    // The effector's chain, root first: every joint whose turn moves it (itself included: its
    // own turn moves no origin but turns its frame).
    chain_index_.clear();
    for (int j = t.joint; j >= 0; j = joints[static_cast<std::size_t>(j)].parent) chain_index_.push_back(j);
    std::reverse(chain_index_.begin(), chain_index_.end());
    chain_.resize(chain_index_.size());
    for (std::size_t i = 0; i < chain_index_.size(); ++i) {
      const auto j = static_cast<std::size_t>(chain_index_[i]);
      chain_[i] = BallJoint{world_[j].translation, parent_frame(joints, world_, j).rotation, Vec3(0.0)};
    }
    const ChainDofs dofs{false, chain_, BallParametrisation::increment};
    const double w = std::sqrt(t.weight);
    // One buffer per target: chains of different lengths would otherwise resize one buffer back
    // and forth, allocating every iteration.
    auto& point_columns = point_columns_[target];
    point_jacobian(dofs, world_[static_cast<std::size_t>(t.joint)].translation, point_columns);
    for (std::size_t i = 0; i < chain_index_.size(); ++i)
      jacobian_.block<3, 3>(row, 3 * chain_index_[i]) = w * point_columns.middleCols<3>(3 * static_cast<Eigen::Index>(i));
    row += 3;
    if (t.orientation) {
      auto& frame_columns = frame_columns_[target];
      frame_jacobian(dofs, frame_columns);
      const double wo = w * settings.orientation_length_m;
      for (std::size_t i = 0; i < chain_index_.size(); ++i)
        jacobian_.block<3, 3>(row, 3 * chain_index_[i]) =
            wo * frame_columns.block<3, 3>(3, 3 * static_cast<Eigen::Index>(i));
      row += 3;
    }
    ++target;
  }
}

IkResult IkSolver::solve_dls(std::span<IkJoint> joints, std::span<const IkTarget> targets,
                             const IkSettings& settings) {
  IkResult result;
  for (IkJoint& j : joints) j.hit_limit = false;
  const Eigen::Index n = 3 * static_cast<Eigen::Index>(joints.size());
  double cost = evaluate(joints, targets, settings, world_, residual_);
  const double orientation_tolerance = settings.tolerance_m / settings.orientation_length_m;
  auto converged = [&] {
    for (const IkTarget& t : targets) {
      const Se3& e = world_[static_cast<std::size_t>(t.joint)];
      if (glm::length(t.position - e.translation) > settings.tolerance_m) return false;
      if (t.orientation && orientation_error(*t.orientation, e.rotation) > orientation_tolerance) return false;
    }
    return true;
  };
  double lambda = -1;   // set from the first Jacobian's scale
  bool stalled = false;  // the cost cannot fall further from here
  while (!stalled && result.iterations < settings.max_iterations && !converged()) {
    build_jacobian(joints, targets, settings);
    const Eigen::Index m = jacobian_.rows();
    // The smaller of the two normal systems: (J^T J + lambda I) d = J^T e, or, with fewer rows
    // than unknowns, d = J^T (J J^T + lambda I)^-1 e (the same d).
    const bool dual = m < n;
    if (dual) normal_.noalias() = jacobian_ * jacobian_.transpose();
    else normal_.noalias() = jacobian_.transpose() * jacobian_;
    if (lambda < 0) lambda = 1e-3 * std::max(normal_.diagonal().maxCoeff(), 1e-12);
    bool accepted = false;
    while (!accepted && !stalled && result.iterations < settings.max_iterations) {
      ++result.iterations;
      normal_.diagonal().array() += lambda;
      ldlt_.compute(normal_);
      if (dual) {
        rhs_ = ldlt_.solve(residual_);
        step_.noalias() = jacobian_.transpose() * rhs_;
      } else {
        rhs_.noalias() = jacobian_.transpose() * residual_;
        step_ = ldlt_.solve(rhs_);
      }
      normal_.diagonal().array() -= lambda;
      // No joint turns more than max_step_rad: the whole step shrinks, keeping its direction.
      double largest = 0;
      for (Eigen::Index k = 0; k < n; k += 3) largest = std::max(largest, step_.segment<3>(k).norm());
      if (!std::isfinite(largest)) {  // a singular system even with damping: stop where we are
        stalled = true;
        break;
      }
      if (largest > settings.max_step_rad) step_ *= settings.max_step_rad / largest;
      trial_rotations_.resize(joints.size());
      trial_limited_.resize(joints.size());
      for (std::size_t j = 0; j < joints.size(); ++j) {
        trial_rotations_[j] = joints[j].rotation;
        const Vec3 d = to_glm(Eigen::Vector3d(step_.segment<3>(3 * static_cast<Eigen::Index>(j))));
        const So3& parent = parent_frame(joints, world_, j).rotation;
        joints[j].rotation = So3::exp(parent.inverse() * d) * joints[j].rotation;
        trial_limited_[j] = project_onto_limit(joints[j]);
      }
      const double trial_cost = evaluate(joints, targets, settings, trial_world_, trial_residual_);
      if (trial_cost < cost) {
        accepted = true;
        const double gain = cost - trial_cost;
        cost = trial_cost;
        std::swap(world_, trial_world_);
        residual_.swap(trial_residual_);
        for (std::size_t j = 0; j < joints.size(); ++j)
          if (trial_limited_[j]) joints[j].hit_limit = true;  // only steps that are kept count
        lambda = std::max(lambda / 3, 1e-15);
        // The step no longer changes anything (a target out of reach, held at the closest point).
        stalled = largest < 1e-12 || gain <= 1e-15 * cost;
      } else {
        for (std::size_t j = 0; j < joints.size(); ++j) joints[j].rotation = trial_rotations_[j];
        lambda *= 4;
        stalled = lambda > 1e12 * std::max(normal_.diagonal().maxCoeff(), 1e-12);
      }
    }
  }
  result.converged = converged();
  for (const IkTarget& t : targets) {
    const Se3& e = world_[static_cast<std::size_t>(t.joint)];
    result.max_position_error_m = std::max(result.max_position_error_m, glm::length(t.position - e.translation));
    if (t.orientation)
      result.max_orientation_error_rad =
          std::max(result.max_orientation_error_rad, orientation_error(*t.orientation, e.rotation));
  }
  for (const IkJoint& j : joints) result.joints_at_limit += j.hit_limit ? 1 : 0;
  return result;
}

namespace {

// The world frame of joint j alone (its ancestors walked, nothing stored).
Se3 frame_of(std::span<const IkJoint> joints, int j) {
  if (j < 0) return Se3::identity();
  const IkJoint& joint = joints[static_cast<std::size_t>(j)];
  const Se3 p = joint.parent < 0 ? joint.base : frame_of(joints, joint.parent);
  return Se3(p.rotation * joint.rotation, p.translation + p.rotation * joint.offset);
}

}  // namespace

double solve_two_bone(std::span<IkJoint> joints, int hip, int knee, int effector, const Vec3& target,
                      const Vec3& pole, const std::optional<So3>& orientation) {
  const auto h = static_cast<std::size_t>(hip), k = static_cast<std::size_t>(knee),
             e = static_cast<std::size_t>(effector);
  const Se3 hip_frame = frame_of(joints, hip);
  const Se3 knee_frame(hip_frame.rotation * joints[k].rotation,
                       hip_frame.translation + hip_frame.rotation * joints[k].offset);
  const Vec3 a = hip_frame.translation, b = knee_frame.translation,
             c = knee_frame.translation + knee_frame.rotation * joints[e].offset;
  const double l1 = glm::length(b - a), l2 = glm::length(c - b);
  const Vec3 to_target = target - a;
  const double reach = glm::length(to_target);
  // The direction from hip to target; a target at the hip itself keeps the current direction.
  const Vec3 u = reach > 1e-12 ? to_target / reach : glm::normalize(c - a);
  const double d = std::clamp(reach, std::abs(l1 - l2), l1 + l2);
  // The knee's side of the hip-target line, in the plane through hip, target and knee.
  auto across = [&u](const Vec3& v) { return v - glm::dot(v, u) * u; };  // v's part off the hip-target line
  Vec3 side = across(b - a);
  if (glm::length(side) < 1e-9 * std::max(l1, 1e-12)) {
    // The knee on the hip-target line: its side of the current hip-effector line, else the pole.
    const Vec3 hip_effector = glm::length(c - a) > 1e-12 ? glm::normalize(c - a) : u;
    const Vec3 bent = (b - a) - glm::dot(b - a, hip_effector) * hip_effector;
    side = glm::length(across(bent)) > 1e-9 * std::max(l1, 1e-12) ? across(bent) : across(pole);
  }
  side = glm::normalize(side);
  // Law of cosines: the angle at the hip between the hip-target line and the thigh.
  // (d = 0: equal bones folded onto the hip; any angle reaches, and 90 deg keeps the knee to its side.)
  const double cos_hip = d > 0 ? std::clamp((l1 * l1 + d * d - l2 * l2) / (2 * l1 * d), -1.0, 1.0) : 0.0;
  const Vec3 knee_at = a + l1 * (cos_hip * u + std::sqrt(1 - cos_hip * cos_hip) * side);
  const Vec3 effector_at = a + d * u;
  // Hip: the smallest turn that carries the thigh onto hip -> new knee; then the knee: the
  // smallest turn that carries the (turned) shin onto new knee -> new effector.
  const So3 turn_hip = rotation_between(b - a, knee_at - a);
  const So3 turn_knee = rotation_between(turn_hip * (c - b), effector_at - knee_at);
  const So3 hip_world = turn_hip * hip_frame.rotation;
  joints[h].rotation = joints[h].rotation * hip_frame.rotation.inverse() * hip_world;  // A_p^-1 hip_world
  const So3 knee_world = turn_knee * turn_hip * knee_frame.rotation;
  joints[k].rotation = hip_world.inverse() * knee_world;
  if (orientation) joints[e].rotation = knee_world.inverse() * *orientation;
  return std::max(0.0, reach - (l1 + l2)) + std::max(0.0, std::abs(l1 - l2) - reach);
}

}  // namespace skelpipe
