// Strong index types. A skin's joint index and a glTF node index are both small integers; mixing
// them is the classic skinning bug, so they are different types that do not convert.
#pragma once

#include <compare>
#include <cstdint>

namespace skelpipe {

template <typename Tag>
struct Index {
  std::int32_t value = -1;
  constexpr Index() = default;
  constexpr explicit Index(std::int32_t v) : value(v) {}
  constexpr bool valid() const { return value >= 0; }
  constexpr auto operator<=>(const Index&) const = default;
};

using NodeId = Index<struct NodeTag>;    // index into Scene::nodes (= glTF nodes[])
using JointId = Index<struct JointTag>;  // index into Skin::joints

}  // namespace skelpipe
