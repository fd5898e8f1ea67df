#include "skelpipe/kin/contacts.h"

#include <algorithm>
#include <cassert>

#include <glm/geometric.hpp>

namespace skelpipe {
namespace {

// The q-quantile of `values` (nearest rank; `scratch` is reused).
double quantile(std::span<const double> values, double q, std::vector<double>& scratch) {
  scratch.assign(values.begin(), values.end());
  const auto k = static_cast<std::size_t>(q * static_cast<double>(scratch.size() - 1) + 0.5);
  std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(k), scratch.end());
  return scratch[k];
}

}  // namespace

void effector_speeds(std::span<const double> times, std::span<const Vec3> positions, std::vector<double>& speed) {
  assert(times.size() == positions.size());
  const std::size_t n = times.size();
  speed.assign(n, 0.0);
  if (n < 2) return;
  for (std::size_t f = 0; f < n; ++f) {
    const std::size_t a = f == 0 ? 0 : f - 1, b = f + 1 == n ? f : f + 1;
    speed[f] = glm::length(positions[b] - positions[a]) / (times[b] - times[a]);
  }
}

Contacts detect_contacts(std::span<const double> times, std::span<const Vec3> positions, const Vec3& up,
                         double rig_height, const ContactDetection& detection) {
  assert(detection.exit_factor >= 1 && "a contact is left above its entry thresholds");
  Contacts out;
  const std::size_t n = times.size();
  if (n == 0) return out;
  std::vector<double> speed, height(n), scratch;
  effector_speeds(times, positions, speed);
  for (std::size_t f = 0; f < n; ++f) height[f] = glm::dot(positions[f], up);
  out.floor_m = *std::min_element(height.begin(), height.end());
  for (double& h : height) h -= out.floor_m;
  out.max_height_m = detection.max_height_m ? *detection.max_height_m
                                            : std::max(0.05 * rig_height, 0.25 * quantile(height, 0.9, scratch));
  out.max_speed_mps = detection.max_speed_mps ? *detection.max_speed_mps
                                              : std::max(0.1 * rig_height, 0.25 * quantile(speed, 0.9, scratch));
  const double leave_speed = detection.exit_factor * out.max_speed_mps;
  const double leave_height = detection.exit_factor * out.max_height_m;
  bool in = false;
  ContactInterval current;
  auto close = [&](std::size_t last) {
    current.last = last;
    if (times[current.last] - times[current.first] + 1e-9 >= detection.min_duration_s) out.intervals.push_back(current);
    in = false;
  };
  for (std::size_t f = 0; f < n; ++f) {
    if (in && (speed[f] > leave_speed || height[f] > leave_height)) close(f - 1);
    if (!in && speed[f] <= out.max_speed_mps && height[f] <= out.max_height_m) {
      in = true;
      current.first = f;
    }
  }
  if (in) close(n - 1);
  return out;
}

}  // namespace skelpipe
