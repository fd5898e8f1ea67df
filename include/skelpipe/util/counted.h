// Counts in messages, said as people say them.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace skelpipe {

// "1 channel", "2 channels": `n`, then `noun` with an s unless `n` is 1.
inline std::string counted(std::size_t n, std::string_view noun) {
  return std::to_string(n) + " " + std::string(noun) + (n == 1 ? "" : "s");
}

}  // namespace skelpipe
