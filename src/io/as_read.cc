// As-read detection: is an animation still what the reader made of the file? (contract:
// io/as_read.h).
#include "io/as_read.h"

#include <bit>
#include <string>
#include <vector>

#include "io/scene_build.h"

namespace skelpipe::io {

using nlohmann::json;

std::uint64_t hash_doubles(std::span<const double> values) {
  // XXH64 (Yann Collet's xxHash, 64-bit variant) over the values' bytes: four independent lanes of
  // multiply-rotate rounds, ~10 GB/s here. The per-word splitmix chain it replaced was a quarter of
  // a `resample` run on the stress clip; weaker fast mixes are not an option, since a plain
  // xor-multiply lane cannot see two sign flips cancel (a stage negating quaternion keys).
  constexpr std::uint64_t kP1 = 0x9E3779B185EBCA87ull, kP2 = 0xC2B2AE3D27D4EB4Full,
                          kP3 = 0x165667B19E3779F9ull, kP4 = 0x85EBCA77C2B2AE63ull,
                          kP5 = 0x27D4EB2F165667C5ull;
  auto round = [](std::uint64_t acc, std::uint64_t word) {
    return std::rotl(acc + word * kP2, 31) * kP1;
  };
  auto merge = [&round](std::uint64_t acc, std::uint64_t lane) { return (acc ^ round(0, lane)) * kP1 + kP4; };
  const double* p = values.data();
  const std::size_t n = values.size();
  std::size_t i = 0;
  std::uint64_t h;
  if (n >= 4) {
    std::uint64_t v1 = kP1 + kP2, v2 = kP2, v3 = 0, v4 = 0 - kP1;
    for (; i + 4 <= n; i += 4) {
      v1 = round(v1, std::bit_cast<std::uint64_t>(p[i]));
      v2 = round(v2, std::bit_cast<std::uint64_t>(p[i + 1]));
      v3 = round(v3, std::bit_cast<std::uint64_t>(p[i + 2]));
      v4 = round(v4, std::bit_cast<std::uint64_t>(p[i + 3]));
    }
    h = std::rotl(v1, 1) + std::rotl(v2, 7) + std::rotl(v3, 12) + std::rotl(v4, 18);
    h = merge(merge(merge(merge(h, v1), v2), v3), v4);
  } else {
    h = kP5;
  }
  h += n * sizeof(double);
  for (; i < n; ++i) h = std::rotl(h ^ round(0, std::bit_cast<std::uint64_t>(p[i])), 27) * kP1 + kP4;
  h ^= h >> 33;
  h *= kP2;
  h ^= h >> 29;
  h *= kP3;
  h ^= h >> 32;
  return h;
}

namespace {

// A 64-bit fingerprint of the structure of `animation`: splitmix64-style mixing over its name,
// each sampler's interpolation, components and array sizes, and its channels.
std::uint64_t shape_of(const Animation& animation) {
  std::uint64_t h = 0x9E3779B97F4A7C15ull;
  auto mix = [&h](std::uint64_t v) {
    h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
    h ^= h >> 31;
  };
  for (char c : animation.name) mix(static_cast<unsigned char>(c));
  mix(animation.samplers.size());
  for (const Sampler& s : animation.samplers) {
    mix(static_cast<std::uint64_t>(s.interpolation));
    mix(static_cast<std::uint64_t>(s.components));
    mix(s.times.size());
    mix(s.values.size());
  }
  mix(animation.channels.size());
  for (const Channel& c : animation.channels) {
    mix(static_cast<std::uint64_t>(c.node.value));
    mix(static_cast<std::uint64_t>(c.path));
    mix(static_cast<std::uint64_t>(c.sampler));
  }
  return h;
}

}  // namespace

std::uint64_t shape_fingerprint(const Animation& animation) { return shape_of(animation); }

bool is_as_read(const SourceDocument& source, const Animation& animation) {
  const int ai = animation.source_index;
  if (ai < 0 || static_cast<std::size_t>(ai) >= source.animations.size()) return false;
  if (shape_of(animation) != source.animations[static_cast<std::size_t>(ai)].shape) return false;
  const json& src = source.json["animations"][static_cast<std::size_t>(ai)];
  TimesCache times_cache(source.model.accessors.size());
  count_inputs(src, times_cache);
  AnimationOrigin origin;
  std::vector<std::string> warnings;  // said when it was read
  auto again = read_animation(src, static_cast<std::size_t>(ai), source, source.nodes,
                              times_cache, origin, warnings);
  return again && *again == animation;
}

}  // namespace skelpipe::io
