#include "skelpipe/util/did_you_mean.h"

#include <algorithm>
#include <cstddef>

namespace skelpipe {

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  // Edit distance counting a swap of neighbouring letters as one edit (optimal string alignment),
  // so "wirte" -> "write" and "fsp" -> "fps"; a suggestion when at most a third of the word is
  // wrong. A truncated name ("resamp", "passthru": the start of a longer one) is suggested too.
  auto distance = [](std::string_view a, std::string_view b) {
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
      for (std::size_t j = 1; j <= b.size(); ++j) {
        d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1,
                            d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0u : 1u)});
        if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
          d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    return d[a.size()][b.size()];
  };
  std::string best;
  std::size_t best_d = word.size() / 3 + 1;
  for (const std::string& c : candidates) {
    std::size_t dist = distance(word, c);
    if (dist < best_d) {
      best_d = dist;
      best = c;
    }
  }
  if (best.empty() && word.size() >= 3) {
    // The longest common prefix, when it covers most of the word: "passthru" -> "passthrough".
    std::size_t best_prefix = 0;
    for (const std::string& c : candidates) {
      std::size_t k = 0;
      while (k < word.size() && k < c.size() && word[k] == c[k]) ++k;
      if (k > best_prefix && 3 * k >= 2 * word.size() && c.size() > word.size()) {
        best_prefix = k;
        best = c;
      }
    }
  }
  return best;
}

}  // namespace skelpipe
