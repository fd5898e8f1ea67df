#include "skelpipe/model/scene.h"

#include <algorithm>
#include <limits>

namespace skelpipe {

double Animation::start_time() const {
  double t = std::numeric_limits<double>::infinity();
  for (const Sampler& s : samplers)
    if (!s.times.empty()) t = std::min(t, s.times.front());
  return t == std::numeric_limits<double>::infinity() ? 0.0 : t;
}

double Animation::end_time() const {
  double t = -std::numeric_limits<double>::infinity();
  for (const Sampler& s : samplers)
    if (!s.times.empty()) t = std::max(t, s.times.back());
  return t == -std::numeric_limits<double>::infinity() ? 0.0 : t;
}

std::vector<double> Animation::key_times() const {
  std::vector<double> times;
  for (const Sampler& s : samplers) times.insert(times.end(), s.times.begin(), s.times.end());
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

std::string_view to_string(Path path) {
  switch (path) {
    case Path::translation: return "translation";
    case Path::rotation: return "rotation";
    case Path::scale: return "scale";
    case Path::weights: return "weights";
  }
  return "?";
}

std::string_view to_string(Interpolation interpolation) {
  switch (interpolation) {
    case Interpolation::step: return "STEP";
    case Interpolation::linear: return "LINEAR";
    case Interpolation::cubic_spline: return "CUBICSPLINE";
  }
  return "?";
}

int components_of(Path path, const Node& target) {
  switch (path) {
    case Path::translation:
    case Path::scale: return 3;
    case Path::rotation: return 4;
    case Path::weights: return target.morph_target_count;
  }
  return 0;
}

}  // namespace skelpipe
