#include "skelpipe/model/written_keys.h"

#include "skelpipe/error.h"

namespace skelpipe {

void finish_keys(std::span<double> values, std::size_t stride, bool rotation) {
  SKELPIPE_ASSERT(stride > 0 && values.size() % stride == 0, "finish_keys: values are not whole keys");
  SKELPIPE_ASSERT(!rotation || stride == 4, "finish_keys: rotation keys have 4 components");
  for (std::size_t at = 0; at < values.size(); at += stride) {
    double* v = values.data() + at;
    if (rotation && at > 0) {
      const double* p = v - stride;
      if (p[0] * v[0] + p[1] * v[1] + p[2] * v[2] + p[3] * v[3] < 0)
        for (std::size_t j = 0; j < 4; ++j) v[j] = -v[j];
    }
    for (std::size_t j = 0; j < stride; ++j) v[j] = as_float(v[j]);
  }
}

int set_channel(Animation& animation, NodeId node, Path path, Sampler sampler) {
  for (Channel& c : animation.channels) {
    if (c.node != node || c.path != path) continue;
    int users = 0;
    for (const Channel& other : animation.channels) users += other.sampler == c.sampler;
    if (users == 1 && c.sampler >= 0 && static_cast<std::size_t>(c.sampler) < animation.samplers.size()) {
      animation.samplers[static_cast<std::size_t>(c.sampler)] = std::move(sampler);
      return c.sampler;
    }
    animation.samplers.push_back(std::move(sampler));
    c.sampler = static_cast<int>(animation.samplers.size() - 1);
    return c.sampler;
  }
  animation.samplers.push_back(std::move(sampler));
  const int index = static_cast<int>(animation.samplers.size() - 1);
  animation.channels.push_back(Channel{node, path, index});
  return index;
}

}  // namespace skelpipe
