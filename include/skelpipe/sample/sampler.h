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

// The CUBICSPLINE curve between two keys, each stored as glTF has it (in-tangent, value,
// out-tangent: 3 * components doubles), `td` seconds apart, at u in [0, 1]: Appendix C's Hermite
// with the tangents scaled by td, normalised with `rotation`. evaluate() uses it for neighbouring
// keys; `reduce` for keys that have dropped keys between them (glTF tangents are derivatives per
// second, so a kept key's tangents stay valid over a longer segment).
void cubic_segment(const double* key0, const double* key1, std::size_t components, double td,
                   double u, bool rotation, std::span<double> out);

}  // namespace skelpipe
