// Key values as glTF stores them, and new keys written into a clip. Every stage that computes
// keys (resample, reduce, twists import, IK) goes through here, so that the scene in memory is the
// scene on disk and neighbouring rotation keys interpolate along the arc that was meant.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "skelpipe/model/scene.h"

namespace skelpipe {

// glTF stores key times and values as float32 (accessors of FLOAT): a value computed in double,
// rounded the way the writer will round it.
inline double as_float(double v) { return static_cast<double>(static_cast<float>(v)); }

// Finishes computed keys, `stride` doubles per key, in place, key by key: a rotation key (4
// components, x y z w) whose dot product with the previous finished key is negative is negated,
// so that slerp between them takes the short arc (glTF does not ask neighbouring keys to share a
// hemisphere, and a q / -q flip would make every engine turn the long way round); then every value
// is rounded to float32. For rotation keys stride must be 4 (CUBICSPLINE rotations keep their
// tangents' signs: they are not finished this way).
void finish_keys(std::span<double> values, std::size_t stride, bool rotation);

// The channel of `animation` that targets (node, path), made to play `sampler` (its values already
// finished). An existing channel keeps its place in the channel list; its sampler is replaced in
// place when no other channel shares it, otherwise the channel gets a new sampler (the others keep
// theirs). Without such a channel, a new channel and sampler are appended. Returns the sampler's
// index. Precondition: sampler.components fits the path (components_of).
int set_channel(Animation& animation, NodeId node, Path path, Sampler sampler);

}  // namespace skelpipe
