#include "skelpipe/kin/exp_coords.h"

#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

namespace skelpipe {

Vec3 nearest_rotation_vector(const So3& r, const Vec3& previous) { return nearest_representative(r.log(), previous); }

Vec3 nearest_representative(const Vec3& v, const Vec3& previous) {
  constexpr double kTwoPi = 2 * std::numbers::pi;
  // The common case first, a continuous track: k below is 0 when previous . n lies within pi of
  // theta, tested without a division or a rounding as |previous . v - theta^2| < pi theta (with a
  // margin, so that the exact test below decides every case near the boundary).
  if (const double theta_sq = glm::dot(v, v); theta_sq > 0) {
    if (std::abs(glm::dot(previous, v) - theta_sq) < 0.99 * std::numbers::pi * std::sqrt(theta_sq)) return v;
  }
  const double theta = glm::length(v);
  if (theta == 0) {
    const double p = glm::length(previous);
    const double k = std::round(p / kTwoPi);
    return k == 0 ? v : (k * kTwoPi / p) * previous;
  }
  const Vec3 n = v / theta;
  // The perpendicular part of previous is the same for every representative: only the angle
  // along n moves, and the nearest is theta + 2 pi k nearest to previous . n.
  const double along = glm::dot(previous, n);
  const double k = std::round((along - theta) / kTwoPi);
  return k == 0 ? v : (theta + k * kTwoPi) * n;
}

}  // namespace skelpipe
