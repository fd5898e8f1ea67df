// What an Asset as read says beyond its Scene, for inspect, sample and validate: the file's
// accessors and channels, clip times over pass-through channels, source channel indices. Declared
// in skelpipe/io/gltf_reader.h (the public queries of the reader); each takes an Asset that
// read_gltf() returned or one built in code (no source: empty answers), and decodes nothing but
// key times.
#include "skelpipe/io/gltf_reader.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <utility>

#include "io/accessor.h"
#include "io/source_document.h"

namespace skelpipe::io {

using nlohmann::json;

std::vector<AccessorInfo> describe_accessors(const Asset& asset) {
  std::vector<AccessorInfo> out;
  if (!asset.source) return out;
  static const char* kTypes[] = {"?", "SCALAR", "VEC2", "VEC3", "VEC4"};
  const auto& accessors = asset.source->model.accessors;
  for (std::size_t i = 0; i < accessors.size(); ++i) {
    const tinygltf::Accessor& a = accessors[i];
    AccessorInfo info;
    info.index = static_cast<int>(i);
    info.component_type = component_type_name(a.componentType);
    switch (a.type) {
      case TINYGLTF_TYPE_MAT2: info.type = "MAT2"; break;
      case TINYGLTF_TYPE_MAT3: info.type = "MAT3"; break;
      case TINYGLTF_TYPE_MAT4: info.type = "MAT4"; break;
      default: {
        int c = components_of_type(a.type);
        info.type = c >= 1 && c <= 4 ? kTypes[c] : "?";
      }
    }
    info.normalized = a.normalized;
    info.sparse = a.sparse.isSparse;
    info.count = a.count;
    out.push_back(std::move(info));
  }
  return out;
}

int passthrough_channel_count(const Asset& asset, int source_index) {
  if (!asset.source || source_index < 0 ||
      static_cast<std::size_t>(source_index) >= asset.source->animations.size())
    return 0;
  return static_cast<int>(asset.source->animations[static_cast<std::size_t>(source_index)].passthrough.size());
}

namespace {

// animations[source_index] of the document, or null when there is no such object.
const json* source_animation(const Asset& asset, int source_index) {
  if (!asset.source || source_index < 0) return nullptr;
  auto it = asset.source->json.find("animations");
  if (it == asset.source->json.end() || !it->is_array() ||
      static_cast<std::size_t>(source_index) >= it->size() ||
      static_cast<std::size_t>(source_index) >= asset.source->animations.size())
    return nullptr;
  const json& a = (*it)[static_cast<std::size_t>(source_index)];
  return a.is_object() ? &a : nullptr;
}

// The integer member `key` of `j`, or -1 when absent or not a non-negative integer.
int index_member(const json& j, const char* key) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned() ||
      it->get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    return -1;
  return static_cast<int>(it->get<std::uint64_t>());
}

// The key times of channels[channel] of source animation `anim`, or nullopt when its sampler or
// input is missing, cannot be decoded, or holds non-finite times.
std::optional<std::vector<double>> channel_times(const Asset& asset, const json& anim,
                                                 std::size_t channel, ChannelInfo* info = nullptr) {
  const json& ch = anim["channels"][channel];
  if (!ch.is_object()) return std::nullopt;
  const int sampler = index_member(ch, "sampler");
  auto samplers = anim.find("samplers");
  if (sampler < 0 || samplers == anim.end() || !samplers->is_array() ||
      static_cast<std::size_t>(sampler) >= samplers->size())
    return std::nullopt;
  const json& smp = (*samplers)[static_cast<std::size_t>(sampler)];
  if (!smp.is_object()) return std::nullopt;
  if (info) {
    info->interpolation = "LINEAR";
    if (auto i = smp.find("interpolation"); i != smp.end() && i->is_string())
      info->interpolation = i->get<std::string>();
    info->input = index_member(smp, "input");
    info->output = index_member(smp, "output");
  }
  auto t = read_accessor(*asset.source, index_member(smp, "input"), "time");
  if (!t || t->values.empty() || first_non_finite(t->values) != t->values.size()) return std::nullopt;
  return std::move(t->values);
}

// What channels[channel] of source animation `anim` says; of the data only its key times are
// decoded.
ChannelInfo channel_info(const Asset& asset, const json& anim, std::size_t channel) {
  ChannelInfo info;
  info.channel = static_cast<int>(channel);
  const json& ch = anim["channels"][channel];
  if (!ch.is_object()) return info;
  if (auto t = ch.find("target"); t != ch.end() && t->is_object()) {
    info.node = index_member(*t, "node");
    if (auto p = t->find("path"); p != t->end() && p->is_string()) info.path = p->get<std::string>();
    if (auto e = t->find("extensions"); e != t->end() && e->is_object())
      if (auto k = e->find("KHR_animation_pointer"); k != e->end() && k->is_object())
        if (auto p = k->find("pointer"); p != k->end() && p->is_string())
          info.pointer = p->get<std::string>();
  }
  const auto times = channel_times(asset, anim, channel, &info);
  if (times) {
    info.keys = times->size();
    auto [lo, hi] = std::minmax_element(times->begin(), times->end());
    info.start = *lo;
    info.end = *hi;
  }
  info.bytes = accessor_bytes(asset, info.input) + accessor_bytes(asset, info.output);
  return info;
}

// Calls `f` with the key times of each channel of `animation`'s source animation that skelpipe
// passes through (those that can be decoded).
template <typename F>
void for_each_passthrough_times(const Asset& asset, const Animation& animation, F f) {
  const json* anim = source_animation(asset, animation.source_index);
  if (!anim) return;
  for (int c : asset.source->animations[static_cast<std::size_t>(animation.source_index)].passthrough)
    if (auto times = channel_times(asset, *anim, static_cast<std::size_t>(c))) f(*times);
}

}  // namespace

ClipTimes clip_times(const Asset& asset, const Animation& animation) {
  ClipTimes out;
  for (const Sampler& s : animation.samplers) out.has_keys = out.has_keys || !s.times.empty();
  if (out.has_keys) {
    out.start = animation.start_time();
    out.end = animation.end_time();
  }
  for_each_passthrough_times(asset, animation, [&out](const std::vector<double>& times) {
    auto [lo, hi] = std::minmax_element(times.begin(), times.end());
    out.start = out.has_keys ? std::min(out.start, *lo) : *lo;
    out.end = out.has_keys ? std::max(out.end, *hi) : *hi;
    out.has_keys = true;
  });
  return out;
}

std::vector<double> clip_key_times(const Asset& asset, const Animation& animation) {
  std::vector<double> out = animation.key_times();
  const std::size_t modeled = out.size();
  for_each_passthrough_times(asset, animation, [&out](const std::vector<double>& times) {
    out.insert(out.end(), times.begin(), times.end());
  });
  if (out.size() == modeled) return out;
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<ChannelInfo> describe_channels(const Asset& asset, int source_index) {
  std::vector<ChannelInfo> out;
  const json* anim = source_animation(asset, source_index);
  if (!anim) return out;
  auto channels = anim->find("channels");
  if (channels == anim->end() || !channels->is_array()) return out;
  const AnimationOrigin& origin = asset.source->animations[static_cast<std::size_t>(source_index)];
  for (std::size_t c = 0; c < channels->size(); ++c) {
    out.push_back(channel_info(asset, *anim, c));
    out.back().modeled = std::find(origin.passthrough.begin(), origin.passthrough.end(),
                                   static_cast<int>(c)) == origin.passthrough.end();
  }
  return out;
}

std::size_t accessor_bytes(const Asset& asset, int index) {
  if (!asset.source || index < 0 ||
      static_cast<std::size_t>(index) >= asset.source->model.accessors.size())
    return 0;
  const tinygltf::Accessor& a = asset.source->model.accessors[static_cast<std::size_t>(index)];
  const std::size_t element = static_cast<std::size_t>(components_of_type(a.type)) *
                              static_cast<std::size_t>(component_size(a.componentType));
  std::size_t bytes = a.bufferView >= 0 ? a.count * element : 0;
  if (a.sparse.isSparse)
    bytes += static_cast<std::size_t>(a.sparse.count) *
             (element + static_cast<std::size_t>(component_size(a.sparse.indices.componentType)));
  return bytes;
}

int source_channel_index(const Asset& asset, int animation, int channel) {
  if (!asset.source || animation < 0 ||
      static_cast<std::size_t>(animation) >= asset.scene.animations.size())
    return channel;
  const int source = asset.scene.animations[static_cast<std::size_t>(animation)].source_index;
  if (source < 0 || static_cast<std::size_t>(source) >= asset.source->animations.size()) return channel;
  const auto& map = asset.source->animations[static_cast<std::size_t>(source)].channel_source;
  if (channel < 0 || static_cast<std::size_t>(channel) >= map.size()) return channel;
  return map[static_cast<std::size_t>(channel)];
}

}  // namespace skelpipe::io
