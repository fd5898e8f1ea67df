// Stage `resample`: puts every channel of a clip onto one time grid (i / fps, or explicit times).
//
// Values at the new times come from the one sampler (sample/sampler.h: STEP, LINEAR with slerp,
// CUBICSPLINE Hermite, clamped ends), so sampling the output at its own key times gives exactly
// what sampling the input there gives (up to float32 storage). The output is LINEAR (with
// `keep`, STEP channels stay STEP); rotations are made to share a hemisphere key to key
// (dot >= 0), so every engine's slerp takes the short arc. The clip's last key time is always an
// output time, so its duration never changes. With `measure_error` the output's world-space error
// against the input is measured over the whole clip as `reduce` measures it (error_times() of the
// input and the output's times, then find_peak(); sample/error_metric.h). Conventions:
// math/conventions.h.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/model/scene.h"
#include "skelpipe/sample/error_metric.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {

// Keys per channel path, counted once per sampler (a sampler shared by two channels counts once,
// under the path of its first channel). Indexed by Path.
struct PathKeyCounts {
  std::array<std::size_t, 4> keys{};
  std::size_t& operator[](Path p) { return keys[static_cast<std::size_t>(p)]; }
  std::size_t operator[](Path p) const { return keys[static_cast<std::size_t>(p)]; }
  std::size_t total() const { return keys[0] + keys[1] + keys[2] + keys[3]; }
};
PathKeyCounts count_keys(const Animation& animation);

// The path of the first channel that uses each sampler; nullopt for a sampler no channel uses.
// Indexed by sampler.
std::vector<std::optional<Path>> sampler_paths(const Animation& animation);

// The animations a stage works on: all when `selectors` is empty; otherwise each selector is an
// animation's name or its index ("0", "walk"). A selector that matches nothing is an error that
// lists the animations the file has. The result is sorted and has no duplicates.
Result<std::vector<std::size_t>> select_animations(const Scene& scene,
                                                   std::span<const std::string> selectors);

enum class ResampleInterpolation {
  linear,  // every resampled channel becomes LINEAR
  keep,    // STEP channels stay STEP; LINEAR and CUBICSPLINE become LINEAR
};

struct ResampleOptions {
  double fps = 30.0;           // output rate (Hz), > 0; not used when `times` is given
  std::vector<double> times;   // explicit output times (s), strictly increasing; empty: the grid
  double start_s = 0.0;        // first output time (s); 0 is where players start a clip
  double end_s = kClipEnd;     // last output time (s); clamped to the clip's last key
  ResampleInterpolation interpolation = ResampleInterpolation::linear;
  bool skins_only = false;     // leave channels on nodes that are no skin's joint untouched
  // Measure the world-space error of the output against the input (ResampleResult::error):
  // over the whole clip, as `reduce` measures it (sample/error_metric.h, error_times()); costs
  // about as much as the resampling of a LINEAR clip, ten times more for CUBICSPLINE.
  bool measure_error = false;
  double shell_m = kDefaultShellM;  // the measurement's virtual points (m), >= 0
  // "The clip's last key" (shown as `inf` by `skelpipe stages resample`).
  static constexpr double kClipEnd = std::numeric_limits<double>::infinity();
};

// Most output key times resample_times() makes, and most values (times x components of the
// resampled samplers) resample_clip() allocates: a request beyond them is refused, naming the
// option and the count, before anything is allocated.
inline constexpr double kMaxResampleTimes = 1e7;
inline constexpr double kMaxResampleValues = 2e8;

// The output times for `clip`: with `times` empty, start + i / fps for i = 0, 1, ... up to the end
// time, then the end time itself (a grid time within a thousandth of a frame of the end is
// replaced by it, never doubled); with `times`, those within [start, end], then the end time.
// The end time is min(end_s, clip's last key). Each time is rounded to float32 (how glTF stores
// it) before use, so the values are exact at the times that are written. The first output time
// is `start_s` (0 by default, where glTF players start a clip, whatever the first key's time);
// the last is the clip's last key time unless `end_s` is earlier, so by default the output's
// duration (its last key time) is the input's. Errors: start or end not a number, start infinite,
// start after the end time, more than kMaxResampleTimes times.
Result<std::vector<double>> resample_times(const Animation& clip, const ResampleOptions& options);

struct ResampleResult {
  Animation animation;              // the resampled clip (same name, channels, source_index)
  PathKeyCounts keys_before, keys_after;
  std::size_t samplers_resampled = 0;
  std::size_t samplers_kept = 0;    // one-key (constant) samplers, or skins_only leftovers
  std::size_t times = 0;            // output times
  std::optional<ClipError> error;   // with measure_error: output against input, in world space
  double max_weight_error = 0;      // with measure_error: largest morph weight error
};

// Resamples the samplers of `clip` (an animation of `scene`) onto resample_times(). A sampler
// with a single key is constant and stays as it is; with `skins_only`, so do samplers no joint's
// channel uses. Output values are rounded to float32, so the scene equals what a writer stores
// and a read back returns. Morph weights are resampled like translations (lerp).
Result<ResampleResult> resample_clip(const Scene& scene, const Animation& clip,
                                     const ResampleOptions& options);

}  // namespace skelpipe
