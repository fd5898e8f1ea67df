// "did you mean ...?" hints for names typed by people (options, stages, joints).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace skelpipe {

// The closest of `candidates` to `word` when it is close enough to be a likely typo, else empty.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace skelpipe
