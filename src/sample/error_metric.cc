#include "skelpipe/sample/error_metric.h"

#include <algorithm>
#include <cmath>

#include "skelpipe/model/hierarchy.h"
#include "skelpipe/sample/sampler.h"

namespace skelpipe {

std::vector<NodeId> moved_nodes(const Scene& scene, const Animation& animation) {
  std::vector<bool> moved(scene.nodes.size(), false);
  for (const Channel& c : animation.channels)
    if (c.path != Path::weights && c.node.valid() &&
        static_cast<std::size_t>(c.node.value) < moved.size())
      moved[static_cast<std::size_t>(c.node.value)] = true;
  // Parents come first in topological order, so one pass hands "moved" down every chain.
  for (NodeId id : topological_order(scene)) {
    const Node& n = scene.node(id);
    if (n.parent.valid() && moved[static_cast<std::size_t>(n.parent.value)])
      moved[static_cast<std::size_t>(id.value)] = true;
  }
  std::vector<NodeId> out;
  for (std::size_t i = 0; i < moved.size(); ++i)
    if (moved[i]) out.push_back(NodeId(static_cast<std::int32_t>(i)));
  return out;
}

namespace {

// The distinct key-time lists of an animation's samplers. Samplers of one clip usually share
// their key times (one input accessor, read once per sampler): callers merge the distinct lists
// only, instead of sorting every key of every sampler.
std::vector<const KeyTimes*> distinct_key_times(const Animation& animation, std::size_t& total) {
  std::vector<const KeyTimes*> distinct;
  total = 0;
  for (const Sampler& s : animation.samplers) {
    if (s.times.empty()) continue;
    bool seen = false;
    for (const KeyTimes* d : distinct)
      if (d->size() == s.times.size() && d->front() == s.times.front() &&
          d->back() == s.times.back() && *d == s.times) {
        seen = true;
        break;
      }
    if (!seen) {
      distinct.push_back(&s.times);
      total += s.times.size();
    }
  }
  return distinct;
}

// `keys` (sorted, unique) with the midpoint between each two neighbours and, with `left_limits`,
// a point just before each key but the first.
std::vector<double> with_midpoints(const std::vector<double>& keys, bool left_limits) {
  std::vector<double> out;
  out.reserve(keys.size() * (left_limits ? 3 : 2));
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i > 0) {
      out.push_back(0.5 * (keys[i - 1] + keys[i]));
      if (left_limits) {
        const double before = keys[i] - kLeftLimitFraction * (keys[i] - keys[i - 1]);
        if (before > out.back() && before < keys[i]) out.push_back(before);
      }
    }
    out.push_back(keys[i]);
  }
  return out;
}

void sort_unique(std::vector<double>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

}  // namespace

std::vector<double> keys_and_midpoints(const Animation& animation) {
  std::size_t total = 0;
  const std::vector<const KeyTimes*> distinct = distinct_key_times(animation, total);
  std::vector<double> keys;
  keys.reserve(total);
  for (const KeyTimes* d : distinct) keys.insert(keys.end(), d->begin(), d->end());
  if (distinct.size() > 1) sort_unique(keys);
  return with_midpoints(keys, false);
}

std::vector<double> error_times(const Animation& reference, std::span<const double> candidate_keys) {
  std::size_t total = 0;
  const std::vector<const KeyTimes*> distinct = distinct_key_times(reference, total);
  std::vector<double> keys;
  keys.reserve(total + candidate_keys.size());
  for (const KeyTimes* d : distinct) keys.insert(keys.end(), d->begin(), d->end());
  const bool merge = distinct.size() > 1 || !candidate_keys.empty();
  keys.insert(keys.end(), candidate_keys.begin(), candidate_keys.end());
  // Inside a cubic segment the curve is a polynomial in time, not a chord: points across it.
  bool cubic = false, step = false;
  std::vector<const KeyTimes*> cubic_done;
  for (const Sampler& s : reference.samplers) {
    step = step || (s.interpolation == Interpolation::step && s.times.size() > 1);
    if (s.interpolation != Interpolation::cubic_spline || s.times.size() < 2) continue;
    if (std::find_if(cubic_done.begin(), cubic_done.end(),
                     [&](const KeyTimes* d) { return *d == s.times; }) != cubic_done.end())
      continue;
    cubic_done.push_back(&s.times);
    cubic = true;
    for (std::size_t k = 0; k + 1 < s.times.size(); ++k)
      for (std::size_t j = 1; j < kCubicSegmentPoints; ++j)
        keys.push_back(s.times[k] + (s.times[k + 1] - s.times[k]) * static_cast<double>(j) /
                                        static_cast<double>(kCubicSegmentPoints));
  }
  if (merge || cubic) sort_unique(keys);
  return with_midpoints(keys, step);
}

void node_points(const Mat4& w, double shell_m, Vec3 points[4]) {
  const Vec3 p(w[3]);
  points[0] = p;
  for (int k = 0; k < 3; ++k) {
    const Vec3 axis(w[k]);
    const double len = std::sqrt(axis.x * axis.x + axis.y * axis.y + axis.z * axis.z);
    points[k + 1] = len > 0 ? p + axis * (shell_m / len) : p;
  }
}

WorldErrorMeter::WorldErrorMeter(const Scene& scene, const Animation& reference,
                                 const Animation& candidate, std::vector<NodeId> nodes,
                                 double shell_m)
    : ref_(scene, &reference), cand_(scene, &candidate), nodes_(std::move(nodes)),
      shell_m_(shell_m), errors_(nodes_.size(), 0.0) {}

WorldErrorMeter::Sample WorldErrorMeter::at(double t) {
  ref_.sample(t, ref_pose_);
  cand_.sample(t, cand_pose_);
  ref_.world_transforms(ref_pose_, ref_world_);
  cand_.world_transforms(cand_pose_, cand_world_);
  Sample s;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const auto n = static_cast<std::size_t>(nodes_[i].value);
    Vec3 a[4], b[4];
    node_points(ref_world_[n], shell_m_, a);
    node_points(cand_world_[n], shell_m_, b);
    double e2 = 0;
    for (int k = 0; k < 4; ++k) {
      const Vec3 d = a[k] - b[k];
      e2 = std::max(e2, d.x * d.x + d.y * d.y + d.z * d.z);
    }
    const double e = std::sqrt(e2);
    errors_[i] = e;
    s.sum_m += e;
    if (e > s.max_m || !s.worst.valid()) {
      s.max_m = std::max(s.max_m, e);
      s.worst = nodes_[i];
    }
  }
  return s;
}

Peak find_peak(WorldErrorMeter& meter, double lo, double hi) {
  // Golden-section search for a maximum (Kiefer 1953), keeping the best sample seen.
  constexpr double kInvPhi = 0.6180339887498949;
  Peak best;
  double a = lo, b = hi;
  double x1 = b - kInvPhi * (b - a), x2 = a + kInvPhi * (b - a);
  WorldErrorMeter::Sample f1 = meter.at(x1), f2 = meter.at(x2);
  for (int i = 0; i < kPeakIterations; ++i) {
    if (f1.max_m >= f2.max_m) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - kInvPhi * (b - a);
      f1 = meter.at(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + kInvPhi * (b - a);
      f2 = meter.at(x2);
    }
  }
  best = f1.max_m >= f2.max_m ? Peak{x1, f1} : Peak{x2, f2};
  meter.at(best.time);
  return best;
}

ClipError measure_clip_error(const Scene& scene, const Animation& reference,
                             const Animation& candidate, std::span<const double> times,
                             double shell_m) {
  std::vector<NodeId> nodes = moved_nodes(scene, reference);
  for (NodeId n : moved_nodes(scene, candidate))
    if (!std::binary_search(nodes.begin(), nodes.end(), n)) nodes.push_back(n);
  std::sort(nodes.begin(), nodes.end());
  WorldErrorMeter meter(scene, reference, candidate, nodes, shell_m);
  ClipError out;
  double sum = 0;
  std::vector<double> err(times.size(), 0.0);
  auto take = [&out](const WorldErrorMeter::Sample& s, double t) {
    if (s.worst.valid() && (s.max_m > out.max_m || !out.worst_node.valid())) {
      out.max_m = std::max(out.max_m, s.max_m);
      out.worst_node = s.worst;
      out.worst_time_s = t;
    }
  };
  for (std::size_t i = 0; i < times.size(); ++i) {
    WorldErrorMeter::Sample s = meter.at(times[i]);
    sum += s.sum_m;
    err[i] = s.max_m;
    take(s, times[i]);
  }
  const double sampled_max = out.max_m;
  for (std::size_t i = 1; i + 1 < times.size(); ++i)
    if (err[i] > 0 && err[i] >= kPeakFraction * sampled_max && err[i] >= err[i - 1] &&
        err[i] >= err[i + 1]) {
      const Peak p = find_peak(meter, times[i - 1], times[i + 1]);
      take(p.sample, p.time);
    }
  out.samples = times.size() * nodes.size();
  out.mean_m = out.samples ? sum / static_cast<double>(out.samples) : 0.0;
  return out;
}

double max_weight_error(const Animation& reference, const Animation& candidate,
                        std::span<const double> times) {
  double worst = 0;
  std::vector<double> a, b;
  for (std::size_t ci = 0; ci < reference.channels.size() && ci < candidate.channels.size(); ++ci) {
    const Channel& c = reference.channels[ci];
    if (c.path != Path::weights) continue;
    const Sampler& sa = reference.samplers[static_cast<std::size_t>(c.sampler)];
    const Sampler& sb = candidate.samplers[static_cast<std::size_t>(candidate.channels[ci].sampler)];
    a.resize(static_cast<std::size_t>(sa.components));
    b.resize(static_cast<std::size_t>(sb.components));
    std::size_t ha = 0, hb = 0;
    for (double t : times) {
      evaluate(sa, false, t, a, &ha);
      evaluate(sb, false, t, b, &hb);
      for (std::size_t k = 0; k < a.size() && k < b.size(); ++k)
        worst = std::max(worst, std::abs(a[k] - b[k]));
    }
  }
  return worst;
}

}  // namespace skelpipe
