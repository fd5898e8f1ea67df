// As-read detection: whether an animation of a Scene is still exactly what the reader made of the
// file, so that the writer can copy the file's own animation (its accessors, bytes and all)
// instead of writing new data. Takes a SourceDocument that open_document() returned and
// build_asset() completed (its animations' AnimationOrigin and its nodes as read are set). Also
// the hashes it and the writer use. Private to io/.
#pragma once

#include <cstdint>
#include <span>

#include "io/source_document.h"
#include "skelpipe/model/scene.h"

namespace skelpipe::io {

// A 64-bit fingerprint of the structure of `animation` only: name, samplers' interpolation,
// components and sizes, channels; no times or values.
std::uint64_t shape_fingerprint(const Animation& animation);

// True when `animation` is exactly what the reader made of animations[animation.source_index]:
// then the writer copies the file's own animation. The structure is compared first (an animation
// a stage rebuilt rarely has the shape it was read with); only an animation of the same shape is
// decoded again from the document (which keeps the file's bytes) and compared key for key. The
// reader keeps no copy or hash of what it read: hashing every key as it was read was a sixth of a
// `resample` run on the stress clip, for a comparison that resampled clips never need.
bool is_as_read(const SourceDocument& source, const Animation& animation);

// A 64-bit hash of the bytes of `values` (XXH64), fast enough for million-key arrays.
std::uint64_t hash_doubles(std::span<const double> values);

}  // namespace skelpipe::io
