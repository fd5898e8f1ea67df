// Keyframe interpolation exactly as glTF 2.0 Appendix C says. This is the one sampler every stage
// and report uses.
#pragma once

#include <cstddef>
#include <span>

#include "skelpipe/model/scene.h"

namespace skelpipe {

// The segment holding t: the largest k with times[k] <= t, clamped to [0, key_count - 1].
// `hint` (the previous answer, or 0) makes sequential lookups O(1); any value is safe.
std::size_t find_key(std::span<const double> times, double t, std::size_t hint = 0);

// Writes the value of `sampler` at time `t` (seconds) into `out` (sampler.components doubles):
// - STEP holds the key at or before t;
// - LINEAR lerps, or for rotations slerps along the shortest arc;
// - CUBICSPLINE is the cubic Hermite of Appendix C with tangents scaled by the key spacing;
// - before the first key and after the last, the end values.
// With `rotation` the result is a unit quaternion: Appendix C normalises CUBICSPLINE results, and
// STEP/LINEAR keys that are not unit (quantised data; io/ already stores read keys unit) are
// normalised before use, so slerp sees rotations.
void evaluate(const Sampler& sampler, bool rotation, double t, std::span<double> out,
              std::size_t* hint = nullptr);

}  // namespace skelpipe
