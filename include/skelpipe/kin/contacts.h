// Contact detection for foot locking: the frames where an effector (a foot) stands on the
// ground, from its speed and its height above the lowest point it reaches.
//
// For each frame f: speed v_f = |p_{f+1} - p_{f-1}| / (t_{f+1} - t_{f-1}) (one-sided at the ends),
// height h_f = dot(p_f, up) - floor, floor = the lowest height over the clip. A contact begins at a
// frame below both thresholds and lasts while neither exceeds `exit_factor` times its threshold
// (hysteresis: a foot hovering at the threshold does not flicker in and out); intervals shorter
// than `min_duration_s` are dropped.
//
// Automatic thresholds follow the clip and the rig's size, so a rig in centimetres or a slow
// clip needs no tuning: with H the rig's height (sample/pose.h skeleton_height) and the
// effector's speed distribution over the clip,
//   max_height = max(0.05 H, 0.25 x (the 90th percentile of h))
//   max_speed  = max(0.1 H/s, 0.25 x (the 90th percentile of v))
// (a human of H = 1.8 m: planted feet below 9 cm and 0.18 m/s or a quarter of the swing speed,
// whichever is larger). The thresholds used are returned, to show in the report.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "skelpipe/math/types.h"

namespace skelpipe {

struct ContactDetection {
  std::optional<double> max_speed_mps;   // nullopt: automatic (above)
  std::optional<double> max_height_m;    // nullopt: automatic
  double min_duration_s = 0.1;
  double exit_factor = 1.5;              // leave above this times a threshold; >= 1
};

struct ContactInterval {
  std::size_t first = 0, last = 0;       // frames, inclusive
};

struct Contacts {
  double max_speed_mps = 0, max_height_m = 0;  // the thresholds used
  double floor_m = 0;                          // the lowest height, the plane the foot stands on
  std::vector<ContactInterval> intervals;      // in time order, disjoint
};

// `times` strictly increasing, one position per time, `up` a unit vector, `rig_height` > 0.
Contacts detect_contacts(std::span<const double> times, std::span<const Vec3> positions, const Vec3& up,
                         double rig_height, const ContactDetection& detection);

// The effector's speed at each frame, as detect_contacts measures it (into `speed`, resized).
void effector_speeds(std::span<const double> times, std::span<const Vec3> positions, std::vector<double>& speed);

}  // namespace skelpipe
