// Test helpers for the error bound of `reduce` and `resample`: a clip whose chord is exact where a
// sparse measurement looks, and a dense measurement of the whole clip to hold the figures against.
#pragma once

#include <algorithm>
#include <vector>

#include "skelpipe/sample/error_metric.h"
#include "support/scene_builder.h"

namespace skelpipe::testing {

// The error measured here at 1000 points per segment between the reference's keys plus a point
// just before each key (the left limit of a STEP jump): the whole clip, independent of the times
// the stage measures at.
inline double dense(const Scene& scene, const Animation& ref, const Animation& cand, double shell) {
  std::vector<double> keys;
  for (const Sampler& s : ref.samplers) keys.insert(keys.end(), s.times.begin(), s.times.end());
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<double> times;
  for (std::size_t k = 0; k + 1 < keys.size(); ++k) {
    for (int j = 0; j < 1000; ++j) times.push_back(keys[k] + (keys[k + 1] - keys[k]) * j / 1000.0);
    times.push_back(keys[k + 1] - 1e-7 * (keys[k + 1] - keys[k]));
  }
  times.push_back(keys.back());
  return measure_clip_error(scene, ref, cand, times, shell).max_m;
}

// An ease-in/out CUBICSPLINE (zero tangents): between keys it is 3u^2 - 2u^3 of the step, which
// equals the chord at the keys and halfway between them, and is off it by up to 0.0962 of the
// step at u = 0.211. The root translates 0.1 m back and forth along x, and turns by 0.5 rad
// about z back and forth; a tip 1 m above it.
inline Scene ease_in_out(double seconds_per_key = 0.5) {
  SceneBuilder b;
  NodeId root = b.node("root");
  NodeId tip = b.node("tip", root, trs(Vec3(0, 1, 0)));
  b.skin("s", {root, tip});
  Animation& a = b.animation("ease");
  std::vector<double> times, tv, rv;
  for (int k = 0; k <= 6; ++k) {
    times.push_back(k * seconds_per_key);
    tv.insert(tv.end(), {0, 0, 0, k % 2 ? 0.1 : 0.0, 0, 0, 0, 0, 0});
    const Quat q = quat_about_z(k % 2 ? 0.0 : 0.5);
    rv.insert(rv.end(), {0, 0, 0, 0, q.x, q.y, q.z, q.w, 0, 0, 0, 0});
  }
  SceneBuilder::channel(a, root, Path::translation, cubic(times, tv, 3));
  SceneBuilder::channel(a, tip, Path::rotation, cubic(times, rv, 4));
  return b.build();
}

}  // namespace skelpipe::testing
