#include "skelpipe/sample/error_metric.h"

#include <algorithm>
#include <cmath>

#include "skelpipe/model/hierarchy.h"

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

std::vector<double> keys_and_midpoints(const Animation& animation) {
  // Samplers of one clip usually share their key times (one input accessor, read once per
  // sampler): merge the distinct lists only, instead of sorting every key of every sampler.
  std::vector<const KeyTimes*> distinct;
  std::size_t total = 0;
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
  std::vector<double> keys;
  keys.reserve(total);
  for (const KeyTimes* d : distinct) keys.insert(keys.end(), d->begin(), d->end());
  if (distinct.size() > 1) {
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  }
  std::vector<double> out;
  out.reserve(keys.size() * 2);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i > 0) out.push_back(0.5 * (keys[i - 1] + keys[i]));
    out.push_back(keys[i]);
  }
  return out;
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
  for (double t : times) {
    WorldErrorMeter::Sample s = meter.at(t);
    sum += s.sum_m;
    if (s.worst.valid() && (s.max_m > out.max_m || !out.worst_node.valid())) {
      out.max_m = std::max(out.max_m, s.max_m);
      out.worst_node = s.worst;
      out.worst_time_s = t;
    }
  }
  out.samples = times.size() * nodes.size();
  out.mean_m = out.samples ? sum / static_cast<double>(out.samples) : 0.0;
  return out;
}

}  // namespace skelpipe
