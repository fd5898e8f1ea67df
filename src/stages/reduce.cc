// Stage `reduce`: error-bounded keyframe reduction, measured in world space.
#include "skelpipe/stages/reduce.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "skelpipe/math/slerp.h"
#include "skelpipe/model/hierarchy.h"
#include "skelpipe/mesh/vertex_error.h"
#include "skelpipe/model/written_keys.h"
#include "skelpipe/sample/clip_frames.h"
#include "skelpipe/sample/error_metric.h"
#include "skelpipe/stages/vertex_error_report.h"
#include "skelpipe/sample/pose.h"
#include "skelpipe/sample/sampler.h"

namespace skelpipe {
namespace {

// Step 1's per-track budgets: a node gets kBudgetScale * tolerance / L^kChainExponent, L being
// the longest chain of animated nodes through it. Exponent 1 and scale 1 would make the triangle
// inequality hold along every chain (step 1 alone would meet the bound, with lever arms taken at
// their longest); but errors of different tracks rarely line up and rarely act at full lever arm,
// so that keeps about 20% more keys than needed. Step 2 puts back the few keys that matter.
// Tuned on PAB_Man, CMU_01_01, Boxing_Toes, CesiumMan and the stress clip: exponent 0 and scale 1
// keep ~5% fewer keys but put back 10-100x more in step 2 (3x the run time on the stress clip).
constexpr double kChainExponent = 0.5;
constexpr double kBudgetScale = 2.0;
// The first step's per-track tolerances come from the geometry (lever arms, parent scales) at
// this many times spread over the clip, not at every time: step 2 measures the truth anyway.
constexpr std::size_t kGeometrySamples = 64;
// Measured errors are compared against tolerance_m * (1 - kMargin): an independent
// implementation of the same forward kinematics rounds differently in the last bits.
constexpr double kMargin = 1e-6;
// A flattened CUBICSPLINE track's points are dense enough that the chord between neighbours
// is within this fraction of the track's tolerance (by the bound of cubic_bend()).
constexpr double kFlattenShare = 0.25;
constexpr std::size_t kMaxFlattenPoints = 1024;  // per segment, from the bound
constexpr int kMaxFlattenDepth = 24;              // halvings of an interval that the check adds
constexpr std::size_t kMaxFlattenSplits = 16384;  // halvings per segment
// Points all flattened tracks of a clip may take together (times and values: about 0.8 GB at
// 4 components): a tolerance far below what the clip can hold is refused, not allocated.
constexpr std::size_t kMaxFlattenedPoints = 20'000'000;
// A track that deviates from constant by less than this fraction of its budget takes none of
// the budget of its node (a translation channel that only repeats the rest offset).
constexpr double kNegligibleShare = 1e-3;

Quat quat_at(const double* v) { return Quat::xyzw(v[0], v[1], v[2], v[3]); }

// One reducible sampler: candidate keys (the original keys, or for a flattened CUBICSPLINE the
// points of the curve flatten_cubic() chose, as dense as its bend needs) and which are kept.
struct Track {
  std::size_t sampler = 0;
  Path path = Path::translation;
  bool rotation = false;
  bool step = false;       // output STEP (else LINEAR)
  std::size_t comps = 0;
  // Candidates: views of the input sampler's keys, or of own_* for a flattened CUBICSPLINE.
  std::span<const double> times, values;
  std::vector<double> own_times, own_values;
  std::vector<NodeId> nodes;          // every channel's target
  double tol = 0;                     // local tolerance: rad, parent-frame units, or weight
  double cos_half_tol = 1;            // rotation: |dot| >= this <=> angle <= tol
  std::vector<std::size_t> kept;      // candidate indices, ascending
  bool dropped = false;               // drop_rest: constant and equal to the rest pose
  std::vector<double> rest;           // the node's rest value, written while `dropped`
  // keep_cubic: the candidates are a CUBICSPLINE sampler's keys, written back with their tangents.
  // `values` then holds the keys' values (unit for a rotation), `cubic_keys` the keys as stored
  // (in-tangent, value, out-tangent), `midpoints` the curve halfway between neighbouring keys,
  // which a piece must fit too (a cubic can bulge between keys that agree).
  bool cubic = false;
  bool flatten = false;               // a CUBICSPLINE sampler written as LINEAR points of its curve
  std::span<const double> cubic_keys;
  std::vector<double> midpoints;
  mutable std::vector<double> scratch;  // comps doubles: a piece's value

  std::size_t count() const { return times.size(); }
  const double* value(std::size_t k) const { return values.data() + k * comps; }
  const double* cubic_key(std::size_t k) const { return cubic_keys.data() + k * 3 * comps; }
  const double* midpoint(std::size_t k) const { return midpoints.data() + k * comps; }
};

// The distance between two values of a track, in its unit: the angle between two rotations, the
// length of a translation or scale difference, the largest morph weight difference.
double distance(const Track& t, const double* x, const double* y) {
  if (t.rotation) return 2 * std::acos(std::min(1.0, std::abs(dot(quat_at(x), quat_at(y)))));
  double e = 0;
  for (std::size_t c = 0; c < t.comps; ++c) {
    const double d = x[c] - y[c];
    e = t.path == Path::weights ? std::max(e, std::abs(d)) : e + d * d;
  }
  return t.path == Path::weights ? e : std::sqrt(e);
}

// A cubic track's piece (a, b) at `time`: the Hermite curve between the kept keys a and b with
// their own tangents, into t.scratch.
const double* cubic_piece(const Track& t, std::size_t a, std::size_t b, double time) {
  const double span = t.times[b] - t.times[a];
  cubic_segment(t.cubic_key(a), t.cubic_key(b), t.comps, span, (time - t.times[a]) / span,
                t.rotation, t.scratch);
  return t.scratch.data();
}

double midpoint_time(const Track& t, std::size_t k) { return 0.5 * (t.times[k] + t.times[k + 1]); }

// The error, in the track's unit, at candidate k of the piece of curve that keeps candidates a
// and b (a < k < b) and drops those between: a chord (LINEAR) or, with `hold` or for STEP, the
// value of a held. The same interpolation the sampler applies (math/slerp.h for rotations).
double deviation(const Track& t, std::size_t a, std::size_t b, std::size_t k, bool hold) {
  if (t.cubic && !hold) return distance(t, cubic_piece(t, a, b, t.times[k]), t.value(k));
  const double* va = t.value(a);
  const double* vk = t.value(k);
  hold = hold || t.step;
  if (t.rotation) {
    Quat q = quat_at(va);
    if (!hold) {
      const double u = (t.times[k] - t.times[a]) / (t.times[b] - t.times[a]);
      q = slerp(q, quat_at(t.value(b)), u);
    }
    const double d = std::min(1.0, std::abs(dot(q, quat_at(vk))));
    return 2 * std::acos(d);
  }
  const double* vb = t.value(b);
  const double u = hold ? 0.0 : (t.times[k] - t.times[a]) / (t.times[b] - t.times[a]);
  double e = 0;
  for (std::size_t c = 0; c < t.comps; ++c) {
    const double d = va[c] + u * (vb[c] - va[c]) - vk[c];
    e = t.path == Path::weights ? std::max(e, std::abs(d)) : e + d * d;
  }
  return t.path == Path::weights ? e : std::sqrt(e);
}

// Whether every candidate strictly between a and b is within tolerance of the piece (a, b).
// Rotations compare |dot| against cos(tol / 2): no acos per key.
bool piece_fits(const Track& t, std::size_t a, std::size_t b) {
  if (t.cubic) {
    if (b == a + 1) return true;  // the curve's own segment
    for (std::size_t k = a; k < b; ++k) {
      if (k > a && distance(t, cubic_piece(t, a, b, t.times[k]), t.value(k)) > t.tol) return false;
      if (distance(t, cubic_piece(t, a, b, midpoint_time(t, k)), t.midpoint(k)) > t.tol)
        return false;
    }
    return true;
  }
  const double* va = t.value(a);
  const double* vb = t.value(b);
  const double span = t.times[b] - t.times[a];
  if (t.rotation) {
    const Quat qa = quat_at(va), qb = quat_at(vb);
    for (std::size_t k = a + 1; k < b; ++k) {
      const Quat q = t.step ? qa : slerp(qa, qb, (t.times[k] - t.times[a]) / span);
      if (std::abs(dot(q, quat_at(t.value(k)))) < t.cos_half_tol) return false;
    }
    return true;
  }
  const double tol2 = t.tol * t.tol;
  for (std::size_t k = a + 1; k < b; ++k) {
    const double u = t.step ? 0.0 : (t.times[k] - t.times[a]) / span;
    const double* vk = t.value(k);
    double e = 0;
    for (std::size_t c = 0; c < t.comps; ++c) {
      const double d = va[c] + u * (vb[c] - va[c]) - vk[c];
      if (t.path == Path::weights) {
        if (std::abs(d) > t.tol) return false;
      } else {
        e += d * d;
      }
    }
    if (e > tol2) return false;
  }
  return true;
}

// Largest deviation of any candidate from the first one: 0 for an exactly constant track.
double deviation_from_constant(const Track& t) {
  double e = 0;
  for (std::size_t k = 1; k < t.count(); ++k) e = std::max(e, deviation(t, 0, 0, k, true));
  if (t.cubic)
    for (std::size_t k = 0; k + 1 < t.count(); ++k)
      e = std::max(e, distance(t, t.value(0), t.midpoint(k)));
  return e;
}

// Greedy decimation: from each kept key, the farthest next key whose piece fits. The reach is
// found by doubling, then bisection, so a segment of L keys costs O(L log L) checks and a long
// quiet stretch is not O(L^2). A piece that fits is only ever accepted after being checked.
void decimate(Track& t, double max_gap_s) {
  const std::size_t n = t.count();
  t.kept.clear();
  t.kept.push_back(0);
  if (n <= 1) return;
  auto ok = [&](std::size_t a, std::size_t b) {
    if (max_gap_s > 0 && b > a + 1 && t.times[b] - t.times[a] > max_gap_s) return false;
    return piece_fits(t, a, b);
  };
  std::size_t a = 0;
  while (a < n - 1) {
    std::size_t good = a + 1, bad = n;  // good fits (a neighbour always does); bad does not
    for (std::size_t step = 1;; step *= 2) {
      const std::size_t b = std::min(a + 1 + step, n - 1);
      if (b <= good) break;
      if (!ok(a, b)) {
        bad = b;
        break;
      }
      good = b;
      if (b == n - 1) break;
    }
    while (bad != n && bad - good > 1) {
      const std::size_t mid = good + (bad - good) / 2;
      if (ok(a, mid)) good = mid;
      else bad = mid;
    }
    t.kept.push_back(good);
    a = good;
  }
}

// The reduced sampler of a track: its kept candidates (a rest track: the node's rest value).
void write_sampler(const Track& t, Sampler& s) {
  if (t.cubic && t.kept.size() > 1) {
    // The kept keys as stored. (One key left is a constant: written as one LINEAR key below,
    // since glTF wants two keys or more of a CUBICSPLINE sampler.)
    s.interpolation = Interpolation::cubic_spline;
    s.components = static_cast<int>(t.comps);
    const std::size_t stride = 3 * t.comps;
    std::vector<double> times(t.kept.size());
    s.values.resize(t.kept.size() * stride);
    for (std::size_t i = 0; i < t.kept.size(); ++i) {
      times[i] = t.times[t.kept[i]];
      std::copy_n(t.cubic_key(t.kept[i]), stride, s.values.data() + i * stride);
    }
    s.times = std::move(times);
    return;
  }
  s.interpolation = t.step ? Interpolation::step : Interpolation::linear;
  s.components = static_cast<int>(t.comps);
  std::vector<double> times(t.kept.size());
  s.values.resize(t.kept.size() * t.comps);
  for (std::size_t i = 0; i < t.kept.size(); ++i) {
    times[i] = t.times[t.kept[i]];
    std::copy_n(t.value(t.kept[i]), t.comps, s.values.data() + i * t.comps);
  }
  s.times = std::move(times);
  if (t.dropped) std::copy(t.rest.begin(), t.rest.end(), s.values.begin());
  // As the writer stores them (float32), so that what is measured is what is written: a key
  // read from normalised integers, or a rotation the reader made unit, is not a float.
  for (double& v : s.values) v = as_float(v);
}

// The kept piece (kept[i], kept[i + 1]) strictly holding `time` that drops some candidate, or
// nullopt (nothing to put back there). A one-key track is one piece over its whole range.
std::optional<std::size_t> piece_at(const Track& t, double time) {
  if (t.count() < 2 || !(time > t.times.front()) || !(time < t.times.back())) return std::nullopt;
  if (t.kept.size() == 1) return std::size_t{0};
  auto it = std::upper_bound(t.kept.begin(), t.kept.end(), time,
                             [&](double x, std::size_t k) { return x < t.times[k]; });
  if (it == t.kept.begin() || it == t.kept.end()) return std::nullopt;
  const std::size_t i = static_cast<std::size_t>(it - t.kept.begin()) - 1;
  if (t.kept[i + 1] - t.kept[i] < 2) return std::nullopt;
  return i;
}

// Puts back the worst-approximated candidate of piece i (and, for a one-key track, its last
// candidate, so that it becomes an ordinary chain of pieces). Returns the time range in which
// the reduced curve changed.
std::pair<double, double> split_piece(Track& t, std::size_t i) {
  const bool constant = t.kept.size() == 1;
  const std::size_t a = t.kept[i];
  const std::size_t b = constant ? t.count() - 1 : t.kept[i + 1];
  std::size_t worst = a + 1;
  double worst_e = -1;
  for (std::size_t k = a + 1; k < b; ++k) {
    const double e = deviation(t, a, b, k, constant);
    if (e > worst_e) {
      worst_e = e;
      worst = k;
    }
  }
  const bool was_dropped = t.dropped;
  t.dropped = false;  // it is no longer the rest value
  if (constant) {
    t.kept = {0, worst, t.count() - 1};
    t.kept.erase(std::unique(t.kept.begin(), t.kept.end()), t.kept.end());
    // A track that stood for the rest value changes at every time, its first key's and those
    // before it included; a constant one changes after its first key only.
    constexpr double kInf = std::numeric_limits<double>::infinity();
    return {was_dropped ? -kInf : t.times.front(), kInf};
  }
  t.kept.insert(t.kept.begin() + static_cast<std::ptrdiff_t>(i) + 1, worst);
  return {t.times[a], t.times[b]};
}

// Bound on |second derivative| (per s^2, in the track's unit) of CUBICSPLINE segment k of `s`
// (tangents m0 = out-tangent of k, m1 = in-tangent of k + 1). The Hermite basis' second
// derivatives are linear in u, so each component's is largest at u = 0 or 1 (Appendix C).
// Rotations: the angle is about twice the quaternion's change, and normalising the curve adds
// the centripetal term |q'|^2; the bound is a guide for the density, the measurement decides.
double cubic_bend(const Sampler& s, bool rotation, Path path, std::size_t k) {
  const std::size_t c = static_cast<std::size_t>(s.components);
  const double* k0 = s.values.data() + k * 3 * c;
  const double* k1 = k0 + 3 * c;
  const double h = s.times[k + 1] - s.times[k];
  double a0 = 0, a1 = 0, speed = 0, len0 = 0, len1 = 0;
  for (std::size_t i = 0; i < c; ++i) {
    const double p0 = k0[c + i], m0 = k0[2 * c + i], p1 = k1[c + i], m1 = k1[i];
    const double d0 = (-6 * p0 - 4 * h * m0 + 6 * p1 - 2 * h * m1) / (h * h);
    const double d1 = (6 * p0 + 2 * h * m0 - 6 * p1 + 4 * h * m1) / (h * h);
    // |d/du h00| <= 1.5, |d/du h10|, |d/du h11| <= 1 on [0, 1].
    const double v = 1.5 * std::abs(p1 - p0) / h + std::abs(m0) + std::abs(m1);
    if (path == Path::weights) {
      a0 = std::max(a0, std::abs(d0));
      a1 = std::max(a1, std::abs(d1));
    } else {
      a0 += d0 * d0;
      a1 += d1 * d1;
      speed += v * v;
      len0 += p0 * p0;
      len1 += p1 * p1;
    }
  }
  if (path == Path::weights) return std::max(a0, a1);
  const double bend = std::sqrt(std::max(a0, a1));
  if (!rotation) return bend;
  const double shortest = std::max(0.25, std::sqrt(std::min(len0, len1)));
  return 2 * (bend + 2 * speed) / shortest;
}

// A flattened CUBICSPLINE track's candidates: per segment of length h, n points of the curve
// (n = ceil(h sqrt(bend / (8 tol))), the chord error bound, at most kMaxFlattenPoints), at times
// rounded to float32 as they will be stored, values rounded likewise, neighbouring rotations in
// one hemisphere.
// `budget`: points still allowed over all the clip's flattened tracks; false when this track
// would take more (its points are then incomplete and must not be used).
bool flatten_cubic(Track& t, const Sampler& s, double tol, std::size_t& budget) {
  t.own_times.clear();
  std::vector<double> a(t.comps), b(t.comps), mid(t.comps), chord(t.comps);
  // The distance of the chord of segment k between u0 and u1 from the curve halfway between
  // them (where a chord of a cubic is farthest from it, to first order).
  auto chord_error = [&](std::size_t k, double u0, double u1) {
    const double h = s.times[k + 1] - s.times[k];
    const double* k0 = s.values.data() + k * 3 * t.comps;
    const double* k1 = k0 + 3 * t.comps;
    cubic_segment(k0, k1, t.comps, h, u0, t.rotation, a);
    cubic_segment(k0, k1, t.comps, h, u1, t.rotation, b);
    cubic_segment(k0, k1, t.comps, h, 0.5 * (u0 + u1), t.rotation, mid);
    if (t.rotation) {
      const Quat q = slerp(quat_at(a.data()), quat_at(b.data()), 0.5);
      chord = {q.x, q.y, q.z, q.w};
    } else {
      for (std::size_t c = 0; c < t.comps; ++c) chord[c] = 0.5 * (a[c] + b[c]);
    }
    return distance(t, chord.data(), mid.data());
  };
  bool over = false;
  auto push = [&](double time) {
    time = as_float(time);
    if (!t.own_times.empty() && time <= t.own_times.back()) return;
    if (budget == 0) {
      over = true;
      return;
    }
    --budget;
    t.own_times.push_back(time);
  };
  for (std::size_t k = 0; k + 1 < s.key_count(); ++k) {
    const double h = s.times[k + 1] - s.times[k];
    const double bend = cubic_bend(s, t.rotation, t.path, k);
    const double want = tol > 0 ? std::ceil(h * std::sqrt(bend / (8 * tol))) : 1.0;
    const auto n = static_cast<std::size_t>(std::clamp(std::isfinite(want) ? want : 1.0, 1.0,
                                                       static_cast<double>(kMaxFlattenPoints)));
    // The bound is a guide (a rotation's curve can pass near a zero quaternion, where it turns
    // fast): each interval is checked and halved where it falls short, down to what float32
    // key times can tell apart.
    std::size_t splits = kMaxFlattenSplits;  // per segment: a tolerance below float32 precision
    auto refine = [&](auto& self, double u0, double u1, int depth) -> void {
      const double um = 0.5 * (u0 + u1);
      if (over) return;
      if (depth < kMaxFlattenDepth && splits > 0 &&
          as_float(s.times[k] + h * um) > as_float(s.times[k] + h * u0) &&
          chord_error(k, u0, u1) > tol) {
        --splits;
        self(self, u0, um, depth + 1);
        self(self, um, u1, depth + 1);
        return;
      }
      push(s.times[k] + h * u0);
    };
    for (std::size_t j = 0; j < n; ++j)
      refine(refine, static_cast<double>(j) / static_cast<double>(n),
             static_cast<double>(j + 1) / static_cast<double>(n), 0);
  }
  if (over) return false;
  if (s.times.back() > t.own_times.back()) t.own_times.push_back(s.times.back());
  t.own_values.resize(t.own_times.size() * t.comps);
  std::size_t hint = 0;
  for (std::size_t i = 0; i < t.own_times.size(); ++i) {
    double* v = t.own_values.data() + i * t.comps;
    evaluate(s, t.rotation, t.own_times[i], std::span<double>(v, t.comps), &hint);
  }
  finish_keys(t.own_values, t.comps, t.rotation);
  t.times = t.own_times;
  t.values = t.own_values;
  return true;
}

// Geometry behind the per-track tolerances, from the original clip at a few times.
struct Geometry {
  std::vector<double> reach;         // farthest measured point the node moves (m), per node
  std::vector<double> parent_scale;  // largest axis length of the parent's world matrix
  std::vector<double> min_scale;     // smallest |local scale| component
};

Geometry measure_geometry(const Scene& scene, const Animation& clip,
                          const std::vector<NodeId>& moved, const std::vector<double>& times,
                          double shell_m) {
  const std::size_t n = scene.nodes.size();
  Geometry g{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0),
             std::vector<double>(n, std::numeric_limits<double>::infinity())};
  const std::size_t count = std::min(times.size(), kGeometrySamples);
  std::vector<NodeId> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = NodeId(static_cast<std::int32_t>(i));
  // One time at a time, into the same frames: every node is measured, so holding all the times at
  // once would cost count x nodes matrices.
  ClipFrames frames;
  for (std::size_t s = 0; s < count; ++s) {
    const double at = times[count > 1 ? s * (times.size() - 1) / (count - 1) : 0];
    sample_clip(scene, &clip, std::span<const double>(&at, 1), all, frames,
                ClipFrameParts{.world_rotations = false});
    const Mat4* world = frames.model_T_node.data();
    for (NodeId m : moved) {
      Vec3 pts[4];
      node_points(world[static_cast<std::size_t>(m.value)], shell_m, pts);
      for (NodeId a = m; a.valid(); a = scene.node(a).parent) {
        const auto ai = static_cast<std::size_t>(a.value);
        const Vec3 pa(world[ai][3]);
        for (const Vec3& p : pts) g.reach[ai] = std::max(g.reach[ai], glm::length(p - pa));
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      const NodeId parent = scene.nodes[i].parent;
      double ps = 1.0;
      if (parent.valid()) {
        const Mat4& w = world[static_cast<std::size_t>(parent.value)];
        ps = std::max({glm::length(Vec3(w[0])), glm::length(Vec3(w[1])), glm::length(Vec3(w[2]))});
      }
      g.parent_scale[i] = std::max(g.parent_scale[i], ps);
      const Vec3 sc = glm::abs(frames.scale[i]);
      g.min_scale[i] = std::min({g.min_scale[i], sc.x, sc.y, sc.z});
    }
  }
  return g;
}

// Local tolerance of a TRS track on `node` with a world budget (m).
double local_tolerance(const Track& t, std::size_t node, const Geometry& g, double budget_m) {
  switch (t.path) {
    case Path::rotation:
      // A local rotation error of angle d moves every point below by at most d * distance.
      return g.reach[node] > 0 ? std::min(std::numbers::pi, budget_m / g.reach[node])
                               : std::numbers::pi;
    case Path::translation:
      return budget_m / std::max(g.parent_scale[node], 1e-12);
    case Path::scale: {
      // A scale error ds moves a point at local distance r by ds * r (times the parent scale).
      const double local_reach = g.reach[node] / std::max(g.min_scale[node], 1e-12);
      return local_reach > 0 ? budget_m / local_reach : std::numeric_limits<double>::infinity();
    }
    case Path::weights: break;
  }
  return 0;
}

// Whether a constant track equals the node's rest value for its path, within its tolerance.
bool equals_rest(const Track& t, const Node& node) {
  const double* v = t.value(0);
  switch (t.path) {
    case Path::rotation: {
      const double d = std::min(1.0, std::abs(dot(node.rotation, quat_at(v))));
      return d >= t.cos_half_tol;
    }
    case Path::translation: return glm::length(node.translation - Vec3(v[0], v[1], v[2])) <= t.tol;
    case Path::scale: return glm::length(node.scale - Vec3(v[0], v[1], v[2])) <= t.tol;
    case Path::weights: {
      for (std::size_t c = 0; c < t.comps; ++c) {
        const double rest = c < node.weights.size() ? node.weights[c] : 0.0;
        if (std::abs(rest - v[c]) > t.tol) return false;
      }
      return true;
    }
  }
  return false;
}

}  // namespace

Result<ReduceResult> reduce_clip(const Scene& scene, const Animation& clip,
                                 const ReduceOptions& options) {
  ReduceResult result;
  result.keys_before = count_keys(clip);
  const double tol = options.tolerance_of_height > 0
                         ? options.tolerance_of_height * skeleton_height(scene)
                         : options.tolerance_m;
  result.tolerance_m = tol;

  // The output is built track by track (copying the clip first would copy every key once more).
  Animation& red = result.animation;
  red.name = clip.name;
  red.channels = clip.channels;
  red.source_index = clip.source_index;
  red.samplers.resize(clip.samplers.size());
  // Step 1 takes its geometry at the keys and midpoints; step 2 measures at error_times().
  const std::vector<double> geo_times = keys_and_midpoints(clip);
  if (clip.channels.empty() || geo_times.empty()) {
    red = clip;
    result.keys_after = result.keys_before;
    return result;
  }
  const double tol_measured = tol * (1 - kMargin);
  const std::vector<NodeId> moved = moved_nodes(scene, clip);

  // Tracks: one per sampler that a channel uses.
  std::vector<Track> tracks;
  std::vector<int> track_of_sampler(clip.samplers.size(), -1);
  for (const Channel& c : clip.channels) {
    const auto k = static_cast<std::size_t>(c.sampler);
    if (track_of_sampler[k] < 0) {
      track_of_sampler[k] = static_cast<int>(tracks.size());
      const Sampler& s = clip.samplers[k];
      Track t;
      t.sampler = k;
      t.path = c.path;
      t.rotation = c.path == Path::rotation;
      t.comps = static_cast<std::size_t>(s.components);
      t.step = s.interpolation == Interpolation::step;
      if (s.interpolation == Interpolation::cubic_spline && options.keep_cubic && s.key_count() > 1) {
        // Candidates: the keys themselves, their values made unit for a rotation as the curve
        // is, and the curve halfway between neighbours.
        t.cubic = true;
        t.cubic_keys = s.values;
        t.scratch.resize(t.comps);
        t.own_values.resize(s.key_count() * t.comps);
        for (std::size_t i = 0; i < s.key_count(); ++i)
          evaluate(s, t.rotation, s.times[i], std::span<double>(t.own_values).subspan(i * t.comps, t.comps));
        t.midpoints.resize((s.key_count() - 1) * t.comps);
        std::size_t hint = 0;
        for (std::size_t i = 0; i + 1 < s.key_count(); ++i)
          evaluate(s, t.rotation, 0.5 * (s.times[i] + s.times[i + 1]),
                   std::span<double>(t.midpoints).subspan(i * t.comps, t.comps), &hint);
      } else if (s.interpolation == Interpolation::cubic_spline && s.key_count() > 1) {
        // Flattened: candidates are points of the curve, as dense as its bend needs for the
        // track's tolerance (flatten_cubic(), once the tolerances are known).
        t.flatten = true;
      } else if (s.interpolation == Interpolation::cubic_spline) {
        // One CUBICSPLINE key: its value (not its tangents), normalised for a rotation.
        t.own_times = s.times;
        t.own_values.assign(s.value(0).begin(), s.value(0).end());
        if (t.rotation) {
          const Quat q = quat_at(t.own_values.data()).normalized();
          t.own_values = {as_float(q.x), as_float(q.y), as_float(q.z), as_float(q.w)};
        }
      }
      // LINEAR and STEP candidates are the input's own keys, viewed, not copied.
      if (!t.flatten) t.times = t.own_times.empty() ? std::span<const double>(s.times) : std::span<const double>(t.own_times);
      if (!t.flatten)
        t.values = t.own_values.empty() ? std::span<const double>(s.values) : std::span<const double>(t.own_values);
      tracks.push_back(std::move(t));
    }
    tracks[static_cast<std::size_t>(track_of_sampler[k])].nodes.push_back(c.node);
  }

  // Step 1: per-track tolerances from the hierarchy, then each track on its own.
  const Geometry geo = measure_geometry(scene, clip, moved, geo_times, options.shell_m);
  const std::size_t node_count = scene.nodes.size();
  std::vector<int> animated(node_count, 0);  // TRS tracks per node
  for (const Track& t : tracks)
    if (t.path != Path::weights)
      for (NodeId n : t.nodes) ++animated[static_cast<std::size_t>(n.value)];
  const std::vector<NodeId> order = topological_order(scene);
  std::vector<int> up(node_count, 0), longest(node_count, 0);
  std::vector<bool> is_moved(node_count, false);
  for (NodeId m : moved) is_moved[static_cast<std::size_t>(m.value)] = true;
  for (NodeId id : order) {
    const Node& n = scene.node(id);
    const auto i = static_cast<std::size_t>(id.value);
    up[i] = (n.parent.valid() ? up[static_cast<std::size_t>(n.parent.value)] : 0) + (animated[i] > 0);
  }
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const auto i = static_cast<std::size_t>(it->value);
    if (is_moved[i]) longest[i] = std::max(longest[i], up[i]);
    const NodeId parent = scene.node(*it).parent;
    if (parent.valid()) {
      auto& lp = longest[static_cast<std::size_t>(parent.value)];
      lp = std::max(lp, longest[i]);
    }
  }
  // A node's share of the tolerance, split between its tracks that are not (nearly) constant.
  std::vector<double> node_budget(node_count, 0.0);
  for (std::size_t i = 0; i < node_count; ++i)
    node_budget[i] = kBudgetScale * tol /
                     std::pow(static_cast<double>(std::max(1, longest[i])), kChainExponent);
  // Flattened CUBICSPLINE tracks: points of the curve, for a tolerance that takes the node's
  // whole share split between all its tracks (at most what decimate() gets below).
  std::vector<double> flat_times;
  std::size_t flatten_budget = kMaxFlattenedPoints;
  for (Track& t : tracks) {
    if (!t.flatten) continue;
    double tol_flat = t.path == Path::weights ? options.weights_tolerance
                                              : std::numeric_limits<double>::infinity();
    if (t.path != Path::weights)
      for (NodeId n : t.nodes) {
        const auto i = static_cast<std::size_t>(n.value);
        tol_flat = std::min(tol_flat, local_tolerance(t, i, geo, node_budget[i] / std::max(1, animated[i])));
      }
    if (!flatten_cubic(t, clip.samplers[t.sampler], kFlattenShare * tol_flat, flatten_budget))
      return fail("CUBICSPLINE sampler ", t.sampler, ": flattening it to LINEAR within a tolerance of ",
                  tol, " m would take more than ", kMaxFlattenedPoints,
                  " points over the clip; raise tolerance_m, or keep the curves with keep_cubic");
    flat_times.insert(flat_times.end(), t.own_times.begin(), t.own_times.end());
  }
  std::sort(flat_times.begin(), flat_times.end());
  flat_times.erase(std::unique(flat_times.begin(), flat_times.end()), flat_times.end());
  std::vector<double> eval = error_times(clip, flat_times);
  result.evaluation_times = eval.size();
  std::vector<int> busy(node_count, 0);  // tracks per node that need a share
  std::vector<double> const_dev(tracks.size(), 0.0);
  for (std::size_t ti = 0; ti < tracks.size(); ++ti) {
    Track& t = tracks[ti];
    if (t.path == Path::weights) continue;
    const_dev[ti] = deviation_from_constant(t);
    bool negligible = true;
    for (NodeId n : t.nodes) {
      const auto i = static_cast<std::size_t>(n.value);
      if (const_dev[ti] > kNegligibleShare * local_tolerance(t, i, geo, node_budget[i])) negligible = false;
    }
    if (!negligible)
      for (NodeId n : t.nodes) ++busy[static_cast<std::size_t>(n.value)];
  }
  for (std::size_t ti = 0; ti < tracks.size(); ++ti) {
    Track& t = tracks[ti];
    if (t.path == Path::weights) {
      t.tol = options.weights_tolerance;
    } else {
      t.tol = std::numeric_limits<double>::infinity();
      for (NodeId n : t.nodes) {
        const auto i = static_cast<std::size_t>(n.value);
        const double share = node_budget[i] / std::max(1, busy[i]);
        t.tol = std::min(t.tol, local_tolerance(t, i, geo, share));
      }
    }
    t.cos_half_tol = t.rotation ? std::cos(std::min(t.tol, std::numbers::pi) / 2) : 1.0;
    const bool constant = t.path == Path::weights ? deviation_from_constant(t) <= t.tol
                                                  : const_dev[ti] <= t.tol;
    if (constant) {
      t.kept = {0};
      ++result.constant_tracks;
      // A rest track is written as the rest value itself while it is measured, so dropping its
      // channel afterwards changes nothing that was measured. Not on a node given as a matrix:
      // without channels the sampler would use the matrix, not its decomposition.
      if (options.drop_rest && t.nodes.size() == 1 && !scene.node(t.nodes[0]).matrix &&
          equals_rest(t, scene.node(t.nodes[0]))) {
        const Node& node = scene.node(t.nodes[0]);
        t.dropped = true;
        switch (t.path) {
          case Path::translation: t.rest = {node.translation.x, node.translation.y, node.translation.z}; break;
          case Path::rotation: t.rest = {node.rotation.x, node.rotation.y, node.rotation.z, node.rotation.w}; break;
          case Path::scale: t.rest = {node.scale.x, node.scale.y, node.scale.z}; break;
          case Path::weights:
            t.rest.assign(t.comps, 0.0);
            for (std::size_t c = 0; c < t.comps && c < node.weights.size(); ++c) t.rest[c] = node.weights[c];
            break;
        }
      }
    } else {
      decimate(t, options.max_gap_s);
    }
  }
  // glTF needs one channel per animation: if every track is rest, the first one stays.
  if (std::all_of(tracks.begin(), tracks.end(), [](const Track& t) { return t.dropped; }))
    tracks.front().dropped = false;
  // The clip's last key time is its duration: if every track became constant, keep the end.
  {
    const double end = clip.end_time();
    bool reaches = false;
    for (const Track& t : tracks)
      if (!t.dropped && t.times[t.kept.back()] >= end) reaches = true;
    if (!reaches)
      for (Track& t : tracks)
        if (!t.dropped && t.count() > 1 && t.times.back() >= end) {
          t.kept.push_back(t.count() - 1);
          break;
        }
  }
  for (const Track& t : tracks) write_sampler(t, red.samplers[t.sampler]);
  for (std::size_t k = 0; k < clip.samplers.size(); ++k)
    if (track_of_sampler[k] < 0) red.samplers[k] = clip.samplers[k];  // no channel uses it

  // Step 2: measure the whole clip in world space; put keys back where it is over tolerance.
  std::vector<std::vector<std::size_t>> tracks_of_node(node_count);
  for (std::size_t ti = 0; ti < tracks.size(); ++ti)
    if (tracks[ti].path != Path::weights)
      for (NodeId n : tracks[ti].nodes) tracks_of_node[static_cast<std::size_t>(n.value)].push_back(ti);
  std::vector<double> err(eval.size(), 0.0), sum(eval.size(), 0.0);
  std::vector<NodeId> worst(eval.size());
  std::vector<char> dirty(eval.size(), 1);
  Peak peak;  // the largest error found between evaluation times
  auto mark_dirty = [&](std::pair<double, double> range) {
    auto lo = std::upper_bound(eval.begin(), eval.end(), range.first);
    auto hi = std::lower_bound(eval.begin(), eval.end(), range.second);
    for (auto it = lo; it < hi; ++it) dirty[static_cast<std::size_t>(it - eval.begin())] = 1;
  };
  auto restore = [&](std::size_t ti, std::size_t piece) {
    Track& t = tracks[ti];
    const std::pair<double, double> range = split_piece(t, piece);
    write_sampler(t, red.samplers[t.sampler]);
    ++result.keys_restored;
    return range;
  };
  {
    WorldErrorMeter meter(scene, clip, red, moved, options.shell_m);
    // The track to repair for node n at time `time` (the meter's state): the largest estimated
    // contribution (local error times its lever arm) among the tracks of n and its ancestors
    // that have a key to put back there.
    auto choose = [&](NodeId n, double time) -> std::optional<std::pair<std::size_t, std::size_t>> {
      const Pose& rp = meter.reference_pose();
      const Pose& cp = meter.candidate_pose();
      const std::vector<Mat4>& rw = meter.reference_world();
      const Vec3 pn(rw[static_cast<std::size_t>(n.value)][3]);
      double best = 0;
      std::optional<std::pair<std::size_t, std::size_t>> choice;
      for (NodeId a = n; a.valid(); a = scene.node(a).parent) {
        const auto ai = static_cast<std::size_t>(a.value);
        const double arm = glm::length(pn - Vec3(rw[ai][3])) + options.shell_m;
        for (std::size_t ti : tracks_of_node[ai]) {
          const Track& t = tracks[ti];
          double e = 0;
          switch (t.path) {
            case Path::rotation: {
              const double d = std::min(1.0, std::abs(dot(rp.rotation[ai], cp.rotation[ai])));
              e = 2 * std::acos(d) * arm;
              break;
            }
            case Path::translation:
              e = glm::length(rp.translation[ai] - cp.translation[ai]) * geo.parent_scale[ai];
              break;
            case Path::scale:
              e = glm::length(rp.scale[ai] - cp.scale[ai]) * arm / std::max(geo.min_scale[ai], 1e-12);
              break;
            case Path::weights: break;
          }
          if (!(e > best)) continue;
          if (auto piece = piece_at(t, time)) {
            best = e;
            choice = std::make_pair(ti, *piece);
          }
        }
      }
      return choice;
    };
    auto settle = [&] {
      for (bool again = true; again;) {
        again = false;
        ++result.passes;
        for (std::size_t e = 0; e < eval.size(); ++e) {
          if (!dirty[e]) continue;
          dirty[e] = 0;
          const WorldErrorMeter::Sample s = meter.at(eval[e]);
          err[e] = s.max_m;
          sum[e] = s.sum_m;
          worst[e] = s.worst;
          if (s.max_m <= tol_measured) continue;
          auto fix = choose(s.worst, eval[e]);
          if (!fix) continue;  // nothing left to put back: reported below
          mark_dirty(restore(fix->first, fix->second));
          dirty[e] = 1;
          again = true;
        }
      }
    };
    settle();
    // Between evaluation times: each local maximum near the largest is searched (find_peak()). A
    // peak over the tolerance becomes an evaluation time and gets a key put back; the peaks of
    // the final round count in the figures.
    for (bool again = true; again;) {
      again = false;
      peak = Peak{};
      const double sampled = *std::max_element(err.begin(), err.end());
      for (std::size_t e = 1; e + 1 < eval.size() && !again; ++e) {
        if (!(err[e] > 0 && err[e] >= kPeakFraction * sampled && err[e] >= err[e - 1] &&
              err[e] >= err[e + 1]))
          continue;
        const Peak p = find_peak(meter, eval[e - 1], eval[e + 1]);
        if (p.sample.max_m > tol_measured && p.time != eval[e]) {
          if (auto fix = choose(p.sample.worst, p.time)) {
            const std::size_t at = e + (p.time > eval[e] ? 1 : 0);
            const auto pos = static_cast<std::ptrdiff_t>(at);
            eval.insert(eval.begin() + pos, p.time);
            err.insert(err.begin() + pos, p.sample.max_m);
            sum.insert(sum.begin() + pos, p.sample.sum_m);
            worst.insert(worst.begin() + pos, p.sample.worst);
            dirty.insert(dirty.begin() + pos, 1);
            mark_dirty(restore(fix->first, fix->second));
            again = true;
            break;
          }
        }
        if (p.sample.worst.valid() && p.sample.max_m > peak.sample.max_m) peak = p;
      }
      if (again) settle();
    }
  }
  // Morph weights: no world position; each track against weights_tolerance at every time.
  std::vector<double> a, b;
  for (std::size_t ti = 0; ti < tracks.size(); ++ti) {
    Track& t = tracks[ti];
    if (t.path != Path::weights) continue;
    const Sampler& original = clip.samplers[t.sampler];
    a.resize(t.comps);
    b.resize(t.comps);
    const double wtol = options.weights_tolerance * (1 - kMargin);
    for (std::size_t e = 0; e < eval.size();) {
      evaluate(original, false, eval[e], a);
      evaluate(red.samplers[t.sampler], false, eval[e], b);
      double d = 0;
      for (std::size_t c = 0; c < t.comps; ++c) d = std::max(d, std::abs(a[c] - b[c]));
      if (d > wtol) {
        if (auto piece = piece_at(t, eval[e])) {
          // Put a key back, then measure the changed range again.
          const std::pair<double, double> range = restore(ti, *piece);
          e = std::min(e, static_cast<std::size_t>(
                              std::upper_bound(eval.begin(), eval.end(), range.first) - eval.begin()));
          continue;
        }
      }
      ++e;
    }
  }
  result.max_weight_error = max_weight_error(clip, red, eval);  // the figure, over the final clip

  // Figures over the final clip.
  double total = 0;
  for (std::size_t e = 0; e < eval.size(); ++e) {
    total += sum[e];
    if (worst[e].valid() && (err[e] > result.max_error_m || !result.worst_node.valid())) {
      result.max_error_m = std::max(result.max_error_m, err[e]);
      result.worst_node = worst[e];
      result.worst_time_s = eval[e];
    }
  }
  if (peak.sample.max_m > result.max_error_m) {
    result.max_error_m = peak.sample.max_m;
    result.worst_node = peak.sample.worst;
    result.worst_time_s = peak.time;
  }
  const std::size_t samples = eval.size() * moved.size();
  result.mean_error_m = samples ? total / static_cast<double>(samples) : 0.0;
  result.within_tolerance = result.max_error_m <= tol && result.max_weight_error <= options.weights_tolerance;

  // Channels of rest tracks go, then the samplers nothing uses any more.
  if (options.drop_rest) {
    std::vector<Channel> channels;
    for (const Channel& c : red.channels)
      if (!tracks[static_cast<std::size_t>(track_of_sampler[static_cast<std::size_t>(c.sampler)])].dropped)
        channels.push_back(c);
    if (channels.empty()) channels.push_back(red.channels.front());  // glTF: at least one channel
    result.rest_tracks_dropped = red.channels.size() - channels.size();
    red.channels = std::move(channels);
    std::vector<int> remap(red.samplers.size(), -1);
    for (const Channel& c : red.channels) remap[static_cast<std::size_t>(c.sampler)] = 0;
    std::vector<Sampler> samplers;
    for (std::size_t k = 0; k < red.samplers.size(); ++k)
      if (remap[k] == 0 || track_of_sampler[k] < 0) {
        remap[k] = static_cast<int>(samplers.size());
        samplers.push_back(std::move(red.samplers[k]));
      }
    for (Channel& c : red.channels) c.sampler = remap[static_cast<std::size_t>(c.sampler)];
    red.samplers = std::move(samplers);
  }
  result.keys_after = count_keys(red);
  return result;
}

namespace {

}  // namespace

double joint_tolerance_for_vertices(const MeshPoser& poser, double tolerance_vertex_m, double shell_m) {
  const std::vector<double> unit(poser.scene().nodes.size(), 1.0);
  const std::vector<double> lever = vertex_error_bound(poser, unit, shell_m);
  const double worst = lever.empty() ? 0 : *std::max_element(lever.begin(), lever.end());
  return worst > 0 ? tolerance_vertex_m / worst : std::numeric_limits<double>::infinity();
}

namespace {

class ReduceStage final : public Stage {
 public:
  // `tolerance_vertex_m` > 0: also a vertex tolerance; `joint_tolerance_given`: tolerance_m or
  // tolerance_of_height was set (else the vertex tolerance alone decides).
  ReduceStage(ReduceOptions options, std::vector<std::string> animations, double tolerance_vertex_m,
              bool joint_tolerance_given)
      : options_(options),
        animations_(std::move(animations)),
        tolerance_vertex_m_(tolerance_vertex_m),
        joint_tolerance_given_(joint_tolerance_given) {}

  Status run(Job& job, RunContext& ctx) const override {
    if (!job.asset) return fail("reduce: no scene loaded (the pipeline must start with load)");
    Scene& scene = job.asset->scene;
    auto selected = select_animations(scene, animations_);
    if (!selected) return selected.error().at(job.input.string());
    const VertexErrorProbe probe = VertexErrorProbe::before(*job.asset, *selected, ctx.report);
    const double height = skeleton_height(scene);
    ReduceOptions options = options_;
    if (tolerance_vertex_m_ > 0) {
      if (probe.meshes().empty()) {
        ctx.report.warn("REDUCE_NO_SKINNED_MESH", "",
                        "tolerance_vertex_m is given, but no node has a mesh and a skin: the joint tolerance "
                        "alone applies");
      } else {
        const MeshPoser poser(scene, probe.meshes(), SkinningMethod::lbs);
        const double from_vertices = joint_tolerance_for_vertices(poser, tolerance_vertex_m_, options.shell_m);
        double joint = std::numeric_limits<double>::infinity();
        if (joint_tolerance_given_)
          joint = options.tolerance_of_height > 0 ? options.tolerance_of_height * height : options.tolerance_m;
        options.tolerance_of_height = 0;
        options.tolerance_m = std::min(joint, from_vertices);
        ctx.report.figures.push_back({"tolerance_vertex_m", tolerance_vertex_m_, "m"});
        ctx.report.figures.push_back({"tolerance_from_vertices_m", from_vertices, "m"});
      }
    }
    PathKeyCounts before, after;
    double max_error = 0;
    std::size_t reduced = 0;
    auto figure = [&ctx](std::string name, double value, std::string unit = {}) {
      ctx.report.figures.push_back({std::move(name), value, std::move(unit)});
    };
    for (std::size_t i : *selected) {
      Animation& a = scene.animations[i];
      if (a.channels.empty()) continue;
      auto r = reduce_clip(scene, a, options);
      const std::string where = "animations[" + std::to_string(i) + "] \"" + a.name + "\"";
      if (!r) return r.error().at(job.input.string() + ": " + where);
      const std::string clip_path = "animations[" + std::to_string(i) + "]", at = clip_path + ".";
      for (Path p : {Path::translation, Path::rotation, Path::scale, Path::weights}) {
        before[p] += r->keys_before[p];
        after[p] += r->keys_after[p];
        if (r->keys_before[p] == 0) continue;
        const std::string path(to_string(p));
        figure(at + path + ".keys_before", static_cast<double>(r->keys_before[p]));
        figure(at + path + ".keys_after", static_cast<double>(r->keys_after[p]));
      }
      figure(at + "keys_before", static_cast<double>(r->keys_before.total()));
      figure(at + "keys_after", static_cast<double>(r->keys_after.total()));
      figure(at + "tolerance_m", r->tolerance_m, "m");
      figure(at + "max_error_m", r->max_error_m, "m");
      figure(at + "mean_error_m", r->mean_error_m, "m");
      figure(at + "max_error_of_height", r->max_error_m / height);
      figure(at + "mean_error_of_height", r->mean_error_m / height);
      figure(at + "worst_node", r->worst_node.value);
      ctx.report.figures.back().label = report_node_name(scene, r->worst_node);
      figure(at + "worst_time_s", r->worst_time_s, "s");
      if (r->keys_before[Path::weights] > 0) figure(at + "max_weight_error", r->max_weight_error);
      figure(at + "constant_tracks", static_cast<double>(r->constant_tracks));
      if (options.drop_rest) figure(at + "rest_channels_dropped", static_cast<double>(r->rest_tracks_dropped));
      figure(at + "keys_restored", static_cast<double>(r->keys_restored));
      if (!r->within_tolerance)
        ctx.report.warn("REDUCE_ABOVE_TOLERANCE", clip_path,
                        fail("\"", a.name, "\": measured error ", r->max_error_m, " m (weights ",
                             r->max_weight_error, ") stays above the tolerance ", r->tolerance_m,
                             " m with every key kept (float32 precision)")
                            .message());
      // Flattening a cubic curve into LINEAR keys within the tolerance can take more keys than the
      // curve had: say so, and what keeps the curve instead.
      const bool cubic = std::any_of(a.samplers.begin(), a.samplers.end(), [](const Sampler& s) {
        return s.interpolation == Interpolation::cubic_spline;
      });
      if (cubic && !options.keep_cubic && r->keys_after.total() > r->keys_before.total())
        ctx.report.warn(
            "REDUCE_CUBIC_TAKES_MORE_KEYS", clip_path,
            "\"" + a.name + "\": flattening CUBICSPLINE to LINEAR within the tolerance takes " +
            std::to_string(r->keys_after.total()) + " keys, more than the " +
            std::to_string(r->keys_before.total()) + " of the source; keep_cubic (--keep-cubic) keeps the curves");
      max_error = std::max(max_error, r->max_error_m);
      a = std::move(r->animation);
      ++reduced;
    }
    figure("animations_reduced", static_cast<double>(reduced));
    for (Path p : {Path::translation, Path::rotation, Path::scale, Path::weights}) {
      const std::string path(to_string(p));
      figure(path + ".keys_before", static_cast<double>(before[p]));
      figure(path + ".keys_after", static_cast<double>(after[p]));
    }
    figure("keys_before", static_cast<double>(before.total()));
    figure("keys_after", static_cast<double>(after.total()));
    figure("max_error_m", max_error, "m");
    figure("skeleton_height_m", height, "m");
    if (Status s = probe.report(*job.asset, ctx.report); !s) return s.error().at(job.input.string());
    return Status::ok();
  }

 private:
  ReduceOptions options_;
  std::vector<std::string> animations_;
  double tolerance_vertex_m_ = 0;
  bool joint_tolerance_given_ = true;
};

}  // namespace

StageInfo reduce_stage_info() {
  return {"reduce",
          "Drop keyframes while every joint stays within tolerance_m in world space (measured over "
          "the whole clip).",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            ReduceOptions o;
            std::vector<std::string> animations;
            in.read("tolerance_m", o.tolerance_m,
                    {.doc = "largest world-space error of any joint or shell point",
                     .unit = "m", .min = 1e-9});
            in.read("tolerance_of_height", o.tolerance_of_height,
                    {.doc = "the tolerance as a fraction of the rig's height (+Y extent of the "
                            "joints at rest), instead of tolerance_m (rigs not in metres)",
                     .min = 0, .min_exclusive = true});
            in.read("shell_m", o.shell_m,
                    {.doc = "distance of the virtual points along each joint's local axes "
                            "(catches rotation error on end joints)",
                     .unit = "m", .min = 0});
            in.read("max_gap_s", o.max_gap_s,
                    {.doc = "longest time between two kept keys of a track (0: no cap; "
                            "constant tracks keep one key)",
                     .unit = "s", .min = 0});
            in.read("weights_tolerance", o.weights_tolerance,
                    {.doc = "largest morph weight error (weights have no position)",
                     .min = 0, .min_exclusive = true});
            in.read("keep_cubic", o.keep_cubic,
                    {.doc = "CUBICSPLINE channels stay CUBICSPLINE: keys are dropped and the kept "
                            "ones keep their tangents (default: flattened to LINEAR keys)"});
            in.read("drop_rest", o.drop_rest,
                    {.doc = "remove channels that are constant and equal to the node's rest "
                            "value"});
            in.read("animations", animations,
                    {.doc = "animations to reduce, by name or index (default: all)"});
            double tolerance_vertex_m = 0;
            in.read("tolerance_vertex_m", tolerance_vertex_m,
                    {.doc = "largest skinned-vertex error: the joint tolerance is made small enough to "
                            "guarantee it (with tolerance_m too: the stricter); 0: none",
                     .unit = "m", .min = 0});
            if (Status s = in.finish(); !s) return s.error();
            if (tolerance_vertex_m > 0 && o.shell_m == 0)
              return in.error("tolerance_vertex_m", "needs shell_m > 0: without the shell points the joint error "
                                                    "does not bound rotations, so nothing bounds the vertices");
            if (in.given("tolerance_m") && in.given("tolerance_of_height"))
              return in.error("tolerance_of_height",
                              "give either tolerance_m or tolerance_of_height, not both");
            const bool joint_given = in.given("tolerance_m") || in.given("tolerance_of_height");
            return std::unique_ptr<Stage>(
                std::make_unique<ReduceStage>(o, animations, tolerance_vertex_m, joint_given));
          }};
}

}  // namespace skelpipe
