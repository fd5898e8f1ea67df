// Stage `ik`: foot locking, reach targets and joint limits (stages/ik.h has the contract).
#include "skelpipe/stages/ik.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <span>
#include <tuple>

#include <glm/geometric.hpp>

#include "skelpipe/kin/ik_solver.h"
#include "skelpipe/kin/skeleton.h"
#include "skelpipe/model/hierarchy.h"
#include "skelpipe/model/written_keys.h"
#include "skelpipe/math/slerp.h"
#include "skelpipe/sample/clip_frames.h"
#include "skelpipe/sample/pose.h"
#include "skelpipe/sample/sampler.h"
#include "skelpipe/stages/resample.h"
#include "skelpipe/stages/twists.h"
#include "skelpipe/stages/vertex_error_report.h"

namespace skelpipe {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180;
const Vec3 kUp(0, 1, 0);  // glTF's +Y
// The skating ratio's thresholds for a human of 1.8 m (motion-generation papers), scaled by H / 1.8.
constexpr double kSkateHeightM = 0.05, kSkateSpeedMps = 0.5, kHumanHeightM = 1.8;
// The solver's orientation weighting (IkSettings::orientation_length_m) for a 1.8 m human.
constexpr double kOrientationLengthM = 0.1;
// The largest blend weight: a window's frame is never taken for a solved one (w == 1).
const double kBelowOne = std::nextafter(1.0, 0.0);
// A frame this close to a blend window's outer bound lies outside it (s).
constexpr double kWindowBoundS = 1e-6;

Vec3 horizontal(const Vec3& v) { return v - glm::dot(v, kUp) * kUp; }

bool parse_index(std::string_view text, std::size_t& out) {
  if (text.empty()) return false;
  auto r = std::from_chars(text.data(), text.data() + text.size(), out);
  return r.ec == std::errc() && r.ptr == text.data() + text.size();
}

// Joint `text` (a name, or a node index) of skeleton `k`, for option `what`.
Result<int> find_joint(const Scene& scene, const Skeleton& k, const std::string& text, const std::string& what) {
  for (std::size_t j = 0; j < k.size(); ++j)
    if (k.names[j] == text) return static_cast<int>(j);
  std::size_t node = 0;
  if (parse_index(text, node)) {
    for (std::size_t j = 0; j < k.size(); ++j)
      if (static_cast<std::size_t>(k.nodes[j].value) == node) return static_cast<int>(j);
    if (node < scene.nodes.size())
      return fail(what, ": node ", node, " \"", scene.nodes[node].name, "\" is not a joint of skin ", k.skin, " \"",
                  scene.skins[static_cast<std::size_t>(k.skin)].name, "\"");
    return fail(what, ": no node ", node, " (the file has ", scene.nodes.size(), " nodes)");
  }
  std::string hint = did_you_mean(text, k.names);
  return fail(what, ": \"", text, "\" is not a joint of skin ", k.skin, " \"",
              scene.skins[static_cast<std::size_t>(k.skin)].name, "\"",
              hint.empty() ? std::string() : " (did you mean \"" + hint + "\"?)");
}

// Node `text` (a name or an index) of the scene.
Result<NodeId> find_node(const Scene& scene, const std::string& text, const std::string& what) {
  std::vector<std::string> names;
  for (std::size_t n = 0; n < scene.nodes.size(); ++n) {
    if (scene.nodes[n].name == text) return NodeId(static_cast<std::int32_t>(n));
    names.push_back(scene.nodes[n].name);
  }
  std::size_t index = 0;
  if (parse_index(text, index) && index < scene.nodes.size()) return NodeId(static_cast<std::int32_t>(index));
  std::string hint = did_you_mean(text, names);
  return fail(what, ": no node \"", text, "\" (by name or index)",
              hint.empty() ? std::string() : " (did you mean \"" + hint + "\"?)");
}

std::string constraint_path(std::size_t c, IkConstraintKind kind) {
  return "constraints[" + std::to_string(c) + "]." +
         (kind == IkConstraintKind::lock_contacts ? "lock_contacts" : "reach");
}

// One constraint, resolved against the skeleton.
struct Resolved {
  const IkConstraint* spec = nullptr;
  int effector = -1, root = -1;  // skeleton joints
  std::vector<int> chain;        // root .. effector
  double length = 0;             // the chain's bone lengths, summed (at rest)
  NodeId target_node;            // reach: node / joint target
};

// The options resolved against one skin, once per file.
struct Plan {
  Skeleton k;
  std::vector<Resolved> constraints;
  std::vector<int> joints;                  // union of the chains, parent-first
  std::vector<int> slot_of;                 // skeleton joint -> index in `joints`, -1
  std::vector<std::optional<IkLimit>> limit;  // per union joint
  int root = -1;                            // adjust_height: the chain roots' common ancestor
};

Result<Plan> make_plan(const Scene& scene, const IkOptions& o) {
  Plan p;
  int skin = -1;
  if (!o.skin.empty()) {
    if (scene.skins.empty()) return fail("ik: skin \"", o.skin, "\": the file has no skin (no joints to solve for)");
    const std::vector<std::string> selector{o.skin};
    auto s = select_skins(scene, selector);
    if (!s) return s.error();
    skin = s->front();
  } else {
    if (scene.skins.empty()) return fail("ik: the file has no skin (no joints to solve for)");
    for (std::size_t s = 0; s < scene.skins.size() && skin < 0; ++s) {
      auto k = make_skeleton(scene, static_cast<int>(s));
      if (!k) return k.error();
      if (find_joint(scene, *k, o.constraints.front().effector, "")) skin = static_cast<int>(s);
    }
    if (skin < 0) skin = 0;  // the error below names the joint and the skin
  }
  auto k = make_skeleton(scene, skin);
  if (!k) return k.error();
  p.k = std::move(*k);
  const Skeleton& sk = p.k;
  auto joint_length = [&](int j) {  // the bone from j's parent joint to j; 0 for a root
    const int parent = sk.parent[static_cast<std::size_t>(j)];
    if (parent < 0) return 0.0;
    const Vec3 a(sk.rest_world[static_cast<std::size_t>(parent)][3]), b(sk.rest_world[static_cast<std::size_t>(j)][3]);
    return glm::length(b - a);
  };
  std::vector<char> in_chain(sk.size(), 0);
  for (std::size_t c = 0; c < o.constraints.size(); ++c) {
    const IkConstraint& spec = o.constraints[c];
    const std::string at = constraint_path(c, spec.kind);
    Resolved r;
    r.spec = &spec;
    auto e = find_joint(scene, sk, spec.effector, at + ".effector");
    if (!e) return e.error();
    auto root = find_joint(scene, sk, spec.chain_root, at + ".chain_root");
    if (!root) return root.error();
    r.effector = *e;
    r.root = *root;
    for (int j = r.effector;; j = sk.parent[static_cast<std::size_t>(j)]) {
      if (j < 0)
        return fail(at, ".chain_root: \"", sk.names[static_cast<std::size_t>(r.root)],
                    "\" is not an ancestor of the effector \"", sk.names[static_cast<std::size_t>(r.effector)],
                    "\" (the effector's ancestors in the skin: ", [&] {
                      std::string list;
                      for (int a = sk.parent[static_cast<std::size_t>(r.effector)]; a >= 0; a = sk.parent[static_cast<std::size_t>(a)])
                        list += (list.empty() ? "\"" : ", \"") + sk.names[static_cast<std::size_t>(a)] + "\"";
                      return list.empty() ? std::string("none") : list;
                    }(), ")");
      r.chain.push_back(j);
      if (j == r.root) break;
      r.length += joint_length(j);
    }
    std::reverse(r.chain.begin(), r.chain.end());
    if (o.solver.method == IkMethod::two_bone && r.chain.size() != 3)
      return fail(at, ": solver.method two_bone needs a hip-knee-ankle chain of 3 joints, but \"",
                  sk.names[static_cast<std::size_t>(r.root)], "\" .. \"", sk.names[static_cast<std::size_t>(r.effector)],
                  "\" has ", r.chain.size(), " (use method dls)");
    if (spec.kind == IkConstraintKind::reach && spec.target != IkTargetKind::position) {
      if (spec.target == IkTargetKind::node) {
        auto n = find_node(scene, spec.target_name, at + ".target.node");
        if (!n) return n.error();
        r.target_node = *n;
      } else {
        auto j = find_joint(scene, sk, spec.target_name, at + ".target.joint");
        if (!j) return j.error();
        r.target_node = sk.nodes[static_cast<std::size_t>(*j)];
      }
    }
    for (int j : r.chain) in_chain[static_cast<std::size_t>(j)] = 1;
    p.constraints.push_back(std::move(r));
  }
  if (o.solver.method == IkMethod::two_bone)
    for (std::size_t a = 0; a < p.constraints.size(); ++a)
      for (std::size_t b = a + 1; b < p.constraints.size(); ++b)
        for (int j : p.constraints[a].chain)
          if (std::find(p.constraints[b].chain.begin(), p.constraints[b].chain.end(), j) != p.constraints[b].chain.end())
            return fail(constraint_path(b, p.constraints[b].spec->kind), ": solver.method two_bone solves each chain "
                        "alone, but this chain shares joint \"", sk.names[static_cast<std::size_t>(j)], "\" with ",
                        constraint_path(a, p.constraints[a].spec->kind), " (use method dls)");
  p.slot_of.assign(sk.size(), -1);
  for (int j : sk.order)
    if (in_chain[static_cast<std::size_t>(j)]) {
      p.slot_of[static_cast<std::size_t>(j)] = static_cast<int>(p.joints.size());
      p.joints.push_back(j);
    }
  p.limit.assign(p.joints.size(), std::nullopt);
  for (std::size_t l = 0; l < o.limits.size(); ++l) {
    const IkJointLimit& lim = o.limits[l];
    const std::string at = "limits[" + std::to_string(l) + "].joint";
    auto j = find_joint(scene, sk, lim.joint, at);
    if (!j) return j.error();
    const int slot = p.slot_of[static_cast<std::size_t>(*j)];
    if (slot < 0)
      return fail(at, ": \"", sk.names[static_cast<std::size_t>(*j)], "\" is in no constraint's chain (nothing turns it)");
    p.limit[static_cast<std::size_t>(slot)] = IkLimit{lim.sequence, lim.min_deg * kRadPerDeg, lim.max_deg * kRadPerDeg};
  }
  if (o.adjust_height) {
    // The nearest joint above every chain root (the hips above two legs; never a chain root
    // itself, which would pull a hip out of its socket).
    auto ancestors = [&](int j) {
      std::vector<int> up;
      for (j = sk.parent[static_cast<std::size_t>(j)]; j >= 0; j = sk.parent[static_cast<std::size_t>(j)]) up.push_back(j);
      return up;
    };
    std::vector<int> common = ancestors(p.constraints.front().root);
    for (const Resolved& r : p.constraints) {
      const std::vector<int> mine = ancestors(r.root);
      std::erase_if(common, [&](int j) { return std::find(mine.begin(), mine.end(), j) == mine.end(); });
    }
    if (common.empty()) {
      std::string roots;
      for (const Resolved& r : p.constraints)
        roots += (roots.empty() ? "\"" : ", \"") + sk.names[static_cast<std::size_t>(r.root)] + "\"";
      return fail("root.adjust_height: the chain roots (", roots,
                  ") have no common ancestor joint to lower (a chain root is never lowered itself; start the "
                  "chains below the hips)");
    }
    p.root = common.front();
  }
  return p;
}

// A node list for sample_clip, each node once.
struct NodeSlots {
  std::vector<NodeId> nodes;
  int add(NodeId n) {
    for (std::size_t i = 0; i < nodes.size(); ++i)
      if (nodes[i] == n) return static_cast<int>(i);
    nodes.push_back(n);
    return static_cast<int>(nodes.size() - 1);
  }
};

// One blend window's share of a frame: the contact edge whose solved displacement it eases, and
// its weight (0 <= w < 1; scheduled once the edge is solved).
struct Ease {
  int edge = -1;  // 2 h: held[h].first (the window before contact h), 2 h + 1: held[h].last (after it)
  double w = 0;
};

// One blend window, between its contact edge (w = 1) and its far end `far` (w = 0), the frames
// strictly between them its own; or, when it runs past the clip's first or last frame, `far` is
// that frame (inside the window) and `beyond_s` > 0 the window's time past it.
struct Window {
  std::size_t far = 0;
  double beyond_s = 0;
  std::size_t frames = 0;  // frames inside
};

// Per constraint and frame: how much it is active, and its target.
struct Track {
  std::vector<double> w;          // 1: the target is solved for; [0, 1): a blend window (or inactive)
  std::vector<Vec3> position;     // at w == 1
  std::vector<So3> orientation;   // at w == 1, used when `oriented`
  bool oriented = false;
  // lock_contacts, per frame: the windows it lies in (the contact before it and the one after
  // it at most; edge -1: none).
  std::vector<std::array<Ease, 2>> ease;
  std::vector<Window> windows;    // lock_contacts, per edge (as Ease::edge)
  Contacts contacts;              // lock_contacts: as detected (or given)
  std::vector<ContactInterval> held;  // the intervals held (detected ones fitted to the leg)
  std::size_t frames_trimmed = 0, contacts_dropped = 0;  // detected contacts' frames not held

  std::size_t edge_frame(int edge) const {
    const ContactInterval& i = held[static_cast<std::size_t>(edge / 2)];
    return edge % 2 ? i.last : i.first;
  }
  // Frame f lies in a blend window (whatever its weight).
  bool in_window(std::size_t f) const { return !ease.empty() && w[f] < 1 && ease[f][0].edge >= 0; }
};

double slide(std::span<const ContactInterval> intervals, std::span<const Vec3> p) {
  double worst = 0;
  for (const ContactInterval& i : intervals)
    for (std::size_t f = i.first; f <= i.last; ++f)
      worst = std::max(worst, glm::length(horizontal(p[f] - p[i.first])));
  return worst;
}

// The effector's horizontal speed (its positions' components orthogonal to +Y) at each frame:
// central differences, one-sided at the ends (effector_speeds).
std::vector<double> horizontal_speeds(std::span<const double> t, std::span<const Vec3> p) {
  std::vector<Vec3> flat(p.size());
  for (std::size_t f = 0; f < p.size(); ++f) flat[f] = horizontal(p[f]);
  std::vector<double> v;
  effector_speeds(t, flat, v);
  return v;
}

double skating_ratio(std::span<const Vec3> p, std::span<const double> speed, double floor, double scale) {
  if (p.empty()) return 0;
  std::size_t skating = 0;
  for (std::size_t f = 0; f < p.size(); ++f)
    if (glm::dot(p[f], kUp) - floor < kSkateHeightM * scale && speed[f] > kSkateSpeedMps * scale) ++skating;
  return static_cast<double>(skating) / static_cast<double>(p.size());
}

// "3.2 cm", "9.37 m": centimetres below a metre, where a foot's shortfall usually lies.
std::string distance_text(double d) {
  char text[64];
  if (d >= 1) std::snprintf(text, sizeof text, "%.3g m", d);
  else std::snprintf(text, sizeof text, "%.2g cm", d * 100);
  return text;
}

// The targets of every constraint over the clip's frames. `src` is the source's world track of
// each constraint's effector (position, rotation), frame-major per constraint.
Result<std::vector<Track>> make_tracks(const Scene& scene, const Animation& clip, const Plan& plan,
                                       std::span<const double> times, const ClipFrames& frames,
                                       std::span<const int> effector_slot, std::span<const int> target_slot,
                                       std::span<const int> chain_root_slot, bool trim_unreachable, double height,
                                       const std::string& where, const std::string& path,
                                       std::vector<IkWarning>& warnings) {
  const std::size_t F = times.size();
  std::vector<Track> tracks(plan.constraints.size());
  std::vector<Vec3> p(F);
  for (std::size_t c = 0; c < plan.constraints.size(); ++c) {
    const IkConstraint& spec = *plan.constraints[c].spec;
    Track& tr = tracks[c];
    tr.w.assign(F, 0.0);
    tr.position.assign(F, Vec3(0.0));
    tr.oriented = spec.orientation;
    if (tr.oriented) tr.orientation.assign(F, So3());
    const auto es = static_cast<std::size_t>(effector_slot[c]);
    for (std::size_t f = 0; f < F; ++f) p[f] = frames.world_position[frames.at(f, es)];
    auto source_rotation = [&](std::size_t f) { return So3::from_quat(frames.world_rotation[frames.at(f, es)]); };
    if (spec.kind == IkConstraintKind::lock_contacts) {
      tr.contacts = detect_contacts(times, p, kUp, height, spec.detect);
      if (!spec.contact_frames.empty()) {
        tr.contacts.intervals.clear();
        for (const NumberRange& r : spec.contact_frames) {
          if (r.last >= static_cast<double>(F) || r.first != std::floor(r.first) || r.last != std::floor(r.last))
            return fail(where, ": ", constraint_path(c, spec.kind), ".frames: [", r.first, ", ", r.last,
                        "] must be whole frame indices of the clip's ", F, " frames (0 .. ", F - 1, ")");
          tr.contacts.intervals.push_back({static_cast<std::size_t>(r.first), static_cast<std::size_t>(r.last)});
        }
        std::sort(tr.contacts.intervals.begin(), tr.contacts.intervals.end(),
                  [](const ContactInterval& a, const ContactInterval& b) { return a.first < b.first; });
      }
      // The contacts held: each detected one fitted to the leg, its held point and rotation.
      std::vector<Vec3> held_position;
      std::vector<So3> held_rotation;
      const double reach_m = kIkReachMargin * plan.constraints[c].length;
      const auto rs = static_cast<std::size_t>(chain_root_slot[c]);
      auto hip_at = [&](std::size_t f) { return frames.world_position[frames.at(f, rs)]; };
      for (ContactInterval i : tr.contacts.intervals) {
        auto mean = [&] {
          Vec3 sum(0.0);
          for (std::size_t f = i.first; f <= i.last; ++f) sum += p[f];
          return sum / static_cast<double>(i.last - i.first + 1);
        };
        Vec3 held = mean();
        if (trim_unreachable && spec.contact_frames.empty()) {
          // A detected contact that runs into the lift-off (or starts before the landing) holds
          // the foot on the ground while the hip is already too far: the leg cannot follow and
          // would snap straight and back. Its ends are trimmed to where the held point is
          // within reach of the source hip, and the lock eases out from there.
          const ContactInterval detected = i;
          double beyond = 0;  // the farthest the held point was beyond the reach at a trimmed end
          auto reachable = [&](std::size_t f) {
            const double d = glm::length(held - hip_at(f)) - reach_m;
            if (d > 0) beyond = std::max(beyond, d);
            return d <= 0;
          };
          for (int pass = 0; pass < 4 && i.first <= i.last; ++pass) {
            const ContactInterval was = i;
            while (i.first <= i.last && !reachable(i.first)) ++i.first;
            while (i.last >= i.first && i.last > 0 && !reachable(i.last)) --i.last;
            if (i.first > i.last || (i.first == was.first && i.last == was.last)) break;
            held = mean();
          }
          const bool dropped = i.first > i.last || !reachable(i.first) || !reachable(i.last);
          const std::size_t kept = dropped ? 0 : i.last - i.first + 1;
          if (kept < detected.last - detected.first + 1) {
            tr.frames_trimmed += detected.last - detected.first + 1 - kept;
            char text[160];
            if (dropped)
              std::snprintf(text, sizeof text, "effector %s, contact at frames %zu..%zu dropped: nowhere in it is the "
                            "held point within the leg's reach (%s beyond it)",
                            plan.k.names[static_cast<std::size_t>(plan.constraints[c].effector)].c_str(),
                            detected.first, detected.last, distance_text(beyond).c_str());
            else
              std::snprintf(text, sizeof text, "effector %s, contact at frames %zu..%zu trimmed to %zu..%zu: the held "
                            "point was %s beyond the leg's reach",
                            plan.k.names[static_cast<std::size_t>(plan.constraints[c].effector)].c_str(),
                            detected.first, detected.last, i.first, i.last, distance_text(beyond).c_str());
            warnings.push_back({"IK_CONTACT_TRIMMED", Severity::warning, path, times[detected.first], text});
          }
          if (dropped) {
            ++tr.contacts_dropped;
            continue;
          }
        }
        tr.held.push_back(i);
        held_position.push_back(held);
        held_rotation.push_back(source_rotation((i.first + i.last) / 2));
      }
      // The contacts' frames hold the target. In the windows around them nothing is solved: the
      // joints ease the displacement solved at the contact's nearer edge (solve_clip), weighted
      // by w as schedule_windows puts it, once the edges are solved. A window stops at the
      // neighbouring contact (it is shortened to the gap); where two overlap, a frame lies in both.
      const std::size_t H = tr.held.size();
      for (std::size_t h = 0; h < H; ++h) {
        const ContactInterval& i = tr.held[h];
        for (std::size_t f = i.first; f <= i.last; ++f) {
          tr.w[f] = 1;
          tr.position[f] = held_position[h];
          if (tr.oriented) tr.orientation[f] = held_rotation[h];
        }
      }
      tr.ease.assign(F, {});
      tr.windows.assign(2 * H, {});
      for (std::size_t h = 0; h < H && spec.blend_s > 0; ++h) {
        const ContactInterval& i = tr.held[h];
        for (const bool before : {true, false}) {
          double blend = spec.blend_s;
          if (before && h > 0) blend = std::min(blend, times[i.first] - times[tr.held[h - 1].last]);
          if (!before && h + 1 < H) blend = std::min(blend, times[tr.held[h + 1].first] - times[i.last]);
          if (!(blend > 0)) continue;
          const int edge = static_cast<int>(2 * h + (before ? 0 : 1));
          const std::size_t e = tr.edge_frame(edge);
          // The time from the window's outer bound in to frame f.
          auto into = [&](std::size_t f) { return before ? times[f] - (times[e] - blend) : times[e] + blend - times[f]; };
          Window& win = tr.windows[static_cast<std::size_t>(edge)];
          for (std::size_t f = e;;) {
            if (before ? f == 0 : f + 1 == F) {  // the window runs past the clip
              win.far = f;
              win.beyond_s = f == e ? 0 : into(f);
              break;
            }
            f = before ? f - 1 : f + 1;
            // A frame on the window's outer bound, give or take the rounding of float32 key times
            // (blend_s a whole number of frames), is its far end: untouched, not w ~ 1e-16.
            if (into(f) <= kWindowBoundS) {
              win.far = f;
              break;
            }
            std::array<Ease, 2>& slot = tr.ease[f];
            slot[slot[0].edge < 0 ? 0 : 1] = {edge, 0.0};  // at most two windows reach a frame
            ++win.frames;
          }
        }
      }
    } else {
      std::optional<Se3> fixed;  // a joint's pose at one time
      if (spec.target == IkTargetKind::joint && spec.target_time_s) {
        ClipFrames at;
        const double t = *spec.target_time_s;
        const NodeId n = plan.constraints[c].target_node;
        sample_clip(scene, &clip, std::span<const double>(&t, 1), std::span<const NodeId>(&n, 1), at,
                    {.world_matrices = false, .world_rotations = true});
        fixed = Se3(So3::from_quat(at.world_rotation[0]), at.world_position[0]);
      }
      for (std::size_t f = 0; f < F; ++f) {
        bool active = spec.frames_s.empty();
        for (const NumberRange& r : spec.frames_s) active = active || (times[f] >= r.first && times[f] <= r.last);
        if (!active) continue;
        tr.w[f] = 1;
        if (spec.target == IkTargetKind::position) {
          tr.position[f] = spec.target_position;
        } else if (fixed) {
          tr.position[f] = fixed->translation;
          if (tr.oriented) tr.orientation[f] = fixed->rotation;
        } else {
          const auto ts = static_cast<std::size_t>(target_slot[c]);
          tr.position[f] = frames.world_position[frames.at(f, ts)];
          if (tr.oriented) tr.orientation[f] = So3::from_quat(frames.world_rotation[frames.at(f, ts)]);
        }
      }
    }
  }
  return tracks;
}

// Per frame, the drop of the root (along -up) that brings every active planted foot within
// reach, smoothed in time (a running max, then a running mean over the same window: never
// below the per-frame need).
std::vector<double> root_drops(const Plan& plan, const std::vector<Track>& tracks, std::span<const double> times,
                               const ClipFrames& frames, std::span<const int> root_slot) {
  const std::size_t F = times.size();
  std::vector<double> need(F, 0.0);
  double window = 0;
  for (std::size_t c = 0; c < plan.constraints.size(); ++c) {
    const Resolved& r = plan.constraints[c];
    if (r.spec->kind != IkConstraintKind::lock_contacts) continue;
    window = std::max(window, r.spec->blend_s);
    const double reach = kIkReachMargin * r.length;
    for (std::size_t f = 0; f < F; ++f) {
      if (tracks[c].w[f] < 1) continue;  // held frames only: nothing is solved in the windows
      const Vec3 v = tracks[c].position[f] - frames.world_position[frames.at(f, static_cast<std::size_t>(root_slot[c]))];
      if (glm::length(v) <= reach) continue;
      // The smallest d >= 0 with |v + d up| <= reach; out of reach horizontally: the closest.
      const double vu = glm::dot(v, kUp);
      const double disc = vu * vu - glm::dot(v, v) + reach * reach;
      const double d = disc >= 0 ? -vu - std::sqrt(disc) : -vu;
      need[f] = std::max(need[f], std::max(d, 0.0));
    }
  }
  if (window <= 0) window = 0.1;
  std::vector<double> peak(F, 0.0), out(F, 0.0);
  std::vector<std::size_t> first(F), last(F);  // the frames within +-window of each frame
  for (std::size_t f = 0; f < F; ++f) {
    first[f] = last[f] = f;
    while (first[f] > 0 && times[f] - times[first[f] - 1] <= window) --first[f];
    while (last[f] + 1 < F && times[last[f] + 1] - times[f] <= window) ++last[f];
    for (std::size_t g = first[f]; g <= last[f]; ++g) peak[f] = std::max(peak[f], need[g]);
  }
  for (std::size_t f = 0; f < F; ++f) {
    double sum = 0;
    for (std::size_t g = first[f]; g <= last[f]; ++g) sum += peak[g];
    out[f] = sum / static_cast<double>(last[f] - first[f] + 1);
  }
  return out;
}

// LINEAR keys at `times`, `components` values each, to be filled.
Sampler new_keys(const std::vector<double>& times, int components) {
  Sampler s;
  s.interpolation = Interpolation::linear;
  s.components = components;
  s.times = times;
  s.values.resize(static_cast<std::size_t>(components) * times.size());
  return s;
}

// The sampler of the channel of (node, path), or null.
const Sampler* source_sampler(const Animation& clip, NodeId node, Path path) {
  for (const Channel& ch : clip.channels)
    if (ch.node == node && ch.path == path && ch.sampler >= 0 && static_cast<std::size_t>(ch.sampler) < clip.samplers.size())
      return &clip.samplers[static_cast<std::size_t>(ch.sampler)];
  return nullptr;
}

// LINEAR keys for a channel whose source is STEP or CUBICSPLINE: `values` (`components` per
// frame) at `times`, and, in every segment between two frames where the values are the source's
// own samples (`untouched`), keys that keep the source's motion there: for STEP, the held value
// just before the jump at the segment's end (kIkStepLeftFraction of the segment before it); for
// CUBICSPLINE, points of the curve cutting the segment into 2^m equal pieces, the fewest (at most
// kIkMaxSourceSplit) whose chords stay within `tolerance` (rad for a rotation: the angle; else the
// distance) of the curve at their middles. Finished (finish_keys).
Sampler keys_keeping_source(const Sampler& source, bool rotation, const std::vector<double>& times,
                            std::span<const double> values, std::span<const char> untouched, double tolerance) {
  const auto n = static_cast<std::size_t>(source.components);
  Sampler s;
  s.interpolation = Interpolation::linear;
  s.components = source.components;
  std::vector<double> key_times;
  key_times.reserve(times.size());
  s.values.reserve(n * times.size());
  double a[4], b[4], mid[4], at[4];
  std::size_t hint = 0;
  auto value = [&](double t, double* out) { evaluate(source, rotation, t, std::span<double>(out, n), &hint); };
  auto push = [&](double t, const double* v) {
    key_times.push_back(t);
    s.values.insert(s.values.end(), v, v + n);
  };
  auto chord_error = [&](const double* x, const double* y, const double* m) {
    if (rotation) {
      const Quat c = slerp(Quat::xyzw(x[0], x[1], x[2], x[3]), Quat::xyzw(y[0], y[1], y[2], y[3]), 0.5);
      return (So3::from_quat(c) * So3::from_quat(Quat::xyzw(m[0], m[1], m[2], m[3])).inverse()).angle();
    }
    double d = 0;
    for (std::size_t i = 0; i < n; ++i) d += (0.5 * (x[i] + y[i]) - m[i]) * (0.5 * (x[i] + y[i]) - m[i]);
    return std::sqrt(d);
  };
  const std::size_t F = times.size();
  for (std::size_t f = 0; f < F; ++f) {
    push(times[f], &values[f * n]);
    if (f + 1 == F || !untouched[f] || !untouched[f + 1]) continue;
    const double t0 = times[f], t1 = times[f + 1], h = t1 - t0;
    if (source.interpolation == Interpolation::step) {
      const double t = as_float(t1 - kIkStepLeftFraction * h);
      if (!(t > t0 && t < t1)) continue;
      value(t, at);
      if (!std::equal(at, at + n, &values[(f + 1) * n])) push(t, at);  // it jumps at t1
      continue;
    }
    int pieces = 1;
    for (; pieces < kIkMaxSourceSplit; pieces *= 2) {
      bool close = true;
      for (int i = 0; i < pieces && close; ++i) {
        const double ta = t0 + h * i / pieces, tb = t0 + h * (i + 1) / pieces;
        value(ta, a), value(tb, b), value(0.5 * (ta + tb), mid);
        close = chord_error(a, b, mid) <= tolerance;
      }
      if (close) break;
    }
    for (int i = 1; i < pieces; ++i) {
      const double t = as_float(t0 + h * i / pieces);
      if (!(t > key_times.back() && t < t1)) continue;  // float32 times stay strictly increasing
      value(t, at);
      push(t, at);
    }
  }
  finish_keys(s.values, n, rotation);
  s.times = std::move(key_times);
  return s;
}

// Before set_channel replaces the channel of (node, path): a STEP or CUBICSPLINE source channel
// becomes LINEAR keys at the frames, which changes the motion between its keys; said so.
void warn_interpolation(const Scene& scene, const Animation& clip, std::size_t a, NodeId node, Path path,
                        std::vector<IkWarning>& warnings) {
  for (std::size_t c = 0; c < clip.channels.size(); ++c) {
    const Channel& ch = clip.channels[c];
    if (ch.node != node || ch.path != path || ch.sampler < 0 || static_cast<std::size_t>(ch.sampler) >= clip.samplers.size())
      continue;
    const Interpolation in = clip.samplers[static_cast<std::size_t>(ch.sampler)].interpolation;
    if (in == Interpolation::linear) continue;
    warnings.push_back({"IK_INTERPOLATION_CHANGED", Severity::warning,
                        "animations[" + std::to_string(a) + "].channels[" + std::to_string(c) + "]", std::nullopt,
                        "node \"" + scene.node(node).name + "\" " + (path == Path::rotation ? "rotation" : "translation") +
                            ": " + (in == Interpolation::step ? "STEP" : "CUBICSPLINE") +
                            " keys replaced by LINEAR keys at the solved frames (the motion between the source's "
                            "keys changes)"});
  }
}

// A new channel for the clip, applied (set_channel) once every clip has been solved.
struct NewChannel {
  NodeId node;
  Path path = Path::rotation;
  Sampler sampler;
};

// One animation: solve, collect the new channels into `out`, report.
Result<IkAnimationReport> solve_clip(const Scene& scene, std::size_t a, const Plan& plan, const IkOptions& o,
                                     double height, std::vector<NewChannel>& out, std::vector<IkWarning>& warnings) {
  const Animation& clip = scene.animations[a];
  const Skeleton& k = plan.k;
  const std::string where = "animations[" + std::to_string(a) + "] \"" + clip.name + "\"";
  IkAnimationReport rep;
  rep.animation = a;
  rep.name = clip.name;

  // Frames: the keys of the channels that move a chain (or the root), or the fps grid.
  Skeleton moving;
  for (int j : plan.joints) moving.nodes.push_back(k.nodes[static_cast<std::size_t>(j)]);
  if (plan.root >= 0) moving.nodes.push_back(k.nodes[static_cast<std::size_t>(plan.root)]);
  // With fps: resample's grid and the clip's end key (an off-grid end is kept: the clip's
  // duration stays, and the end pose is solved too).
  Result<std::vector<double>> times_or = std::vector<double>{};
  if (o.fps > 0) {
    ResampleOptions grid;
    grid.fps = o.fps;
    times_or = resample_times(clip, grid);
  } else {
    times_or = twists_times(scene, clip, moving, o.fps);
  }
  if (!times_or) return times_or.error().at(where);
  const std::vector<double> times = std::move(*times_or);
  const std::size_t F = times.size();
  rep.frames = F;
  rep.times = times;

  NodeSlots slots;
  std::vector<int> joint_slot;  // per union joint
  for (int j : plan.joints) joint_slot.push_back(slots.add(k.nodes[static_cast<std::size_t>(j)]));
  std::vector<int> effector_slot, target_slot, chain_root_slot;
  for (const Resolved& r : plan.constraints) {
    effector_slot.push_back(slots.add(k.nodes[static_cast<std::size_t>(r.effector)]));
    chain_root_slot.push_back(slots.add(k.nodes[static_cast<std::size_t>(r.root)]));
    target_slot.push_back(r.target_node.valid() ? slots.add(r.target_node) : -1);
  }
  int root_slot = -1, root_parent_slot = -1;
  if (plan.root >= 0) {
    const NodeId root = k.nodes[static_cast<std::size_t>(plan.root)];
    root_slot = slots.add(root);
    if (scene.node(root).parent.valid()) root_parent_slot = slots.add(scene.node(root).parent);
  }
  ClipFrames frames;
  sample_clip(scene, &clip, times, slots.nodes, frames, {.world_matrices = plan.root >= 0, .world_rotations = true});

  auto tracks_or = make_tracks(scene, clip, plan, times, frames, effector_slot, target_slot, chain_root_slot,
                               !o.adjust_height, height, where, "animations[" + std::to_string(a) + "]", warnings);
  if (!tracks_or) return tracks_or.error();
  std::vector<Track>& tracks = *tracks_or;
  std::vector<double> drop(F, 0.0);
  if (plan.root >= 0) drop = root_drops(plan, tracks, times, frames, chain_root_slot);

  // The solve, frame by frame, over buffers sized once.
  const std::size_t U = plan.joints.size(), C = plan.constraints.size();
  std::vector<Quat> local(F * U);  // the output's local rotations of the union joints
  for (std::size_t f = 0; f < F; ++f)
    for (std::size_t u = 0; u < U; ++u) local[f * U + u] = frames.rotation[frames.at(f, static_cast<std::size_t>(joint_slot[u]))];
  std::vector<IkJoint> problem(U);
  std::vector<So3> source_rotation(U);
  std::vector<Vec3> delta(U);  // per union joint: the blend windows' displacement at the frame (local)
  std::vector<int> problem_of(U, -1), joint_of(U, -1);
  std::vector<char> active_joint(U, 0), limited(U, 0);
  std::vector<IkTarget> targets(C);
  std::vector<std::size_t> target_constraint(C);
  std::vector<Se3> world;
  // Per constraint: the displacement solved at each contact edge, per chain joint k, at
  // [edge * chain size + k]: log(q_out q_src^-1) of the joint's local rotations there.
  std::vector<std::vector<Vec3>> displacement(C);
  IkSolver solver;
  IkSettings settings;
  settings.max_iterations = o.solver.max_iterations;
  settings.tolerance_m = o.solver.tolerance_m;
  settings.max_step_rad = o.solver.max_step_deg * kRadPerDeg;
  settings.orientation_length_m = kOrientationLengthM * height / kHumanHeightM;
  long long iterations = 0;
  // Frame f into local[f U ..]: the constraints held at f (w == 1) solved together, started from
  // the source pose, with `blend` plus the displacements its blend windows ease (a joint's start
  // exp(sum of w log d) q_src, local). `count`: this is the frame's final solve, counted in the
  // figures.
  auto solve_frame = [&](std::size_t f, bool blend, bool count) {
    std::fill(active_joint.begin(), active_joint.end(), 0);
    std::fill(delta.begin(), delta.end(), Vec3(0.0));
    std::size_t nt = 0;
    bool blended = false;
    for (std::size_t c = 0; c < C; ++c) {
      const Track& tr = tracks[c];
      if (tr.w[f] <= 0) continue;
      const std::vector<int>& chain = plan.constraints[c].chain;
      if (tr.w[f] >= 1) {
        for (int j : chain) active_joint[static_cast<std::size_t>(plan.slot_of[static_cast<std::size_t>(j)])] = 1;
        target_constraint[nt++] = c;
        continue;
      }
      if (!blend) continue;
      for (const Ease& e : tr.ease[f]) {
        if (e.edge < 0 || e.w <= 0) continue;
        const Vec3* d = &displacement[c][static_cast<std::size_t>(e.edge) * chain.size()];
        for (std::size_t i = 0; i < chain.size(); ++i) {
          const auto u = static_cast<std::size_t>(plan.slot_of[static_cast<std::size_t>(chain[i])]);
          active_joint[u] = 1;
          delta[u] += e.w * d[i];  // overlapping windows add in the tangent space
        }
        blended = true;
      }
    }
    // A limited joint is projected at every frame, solved or not (limits hold in the output).
    bool any_limited = false;
    for (std::size_t u = 0; u < U; ++u)
      if (plan.limit[u]) active_joint[u] = 1, any_limited = true;
    if (nt == 0 && !blended && !any_limited) return;
    bool clamped_start = false;
    const Vec3 shift = -drop[f] * kUp;
    std::size_t n = 0;
    for (std::size_t u = 0; u < U; ++u) {
      problem_of[u] = -1;
      if (!active_joint[u]) continue;
      const auto j = static_cast<std::size_t>(plan.joints[u]);
      // The nearest ancestor in this frame's problem (an active chain's joint), else a fixed base.
      int parent = -1;
      for (int p = k.parent[j]; p >= 0 && parent < 0; p = k.parent[static_cast<std::size_t>(p)]) {
        const int pu = plan.slot_of[static_cast<std::size_t>(p)];
        if (pu >= 0 && problem_of[static_cast<std::size_t>(pu)] >= 0) parent = pu;
      }
      const std::size_t e = frames.at(f, static_cast<std::size_t>(joint_slot[u]));
      const So3 world_rotation = So3::from_quat(frames.world_rotation[e]);
      const So3 local_rotation = So3::from_quat(frames.rotation[e]);
      IkJoint& J = problem[n];
      J = IkJoint{};
      J.limit = plan.limit[u];
      if (parent >= 0) {
        const std::size_t pe = frames.at(f, static_cast<std::size_t>(joint_slot[static_cast<std::size_t>(parent)]));
        const So3 parent_rotation = So3::from_quat(frames.world_rotation[pe]);
        J.parent = problem_of[static_cast<std::size_t>(parent)];
        J.offset = parent_rotation.inverse() * (frames.world_position[e] - frames.world_position[pe]);
        J.rotation = parent_rotation.inverse() * world_rotation;
      } else {
        // The node's parent frame: world = parent * local, so parent = world * local^-1.
        J.base = Se3(world_rotation * local_rotation.inverse(), frames.world_position[e] + shift);
        J.rotation = local_rotation;
      }
      source_rotation[u] = J.rotation;
      // The blended start: local exp(delta) q_src, seen from the problem parent (the nodes
      // between stay): R_src q_src^-1 exp(delta) q_src.
      if (delta[u] != Vec3(0.0)) J.rotation = J.rotation * local_rotation.inverse() * So3::exp(delta[u]) * local_rotation;
      if (project_onto_limit(J)) {  // the start clamped counts too
        clamped_start = true;
        if (count) limited[u] = 1;
      }
      problem_of[u] = static_cast<int>(n);
      joint_of[n] = static_cast<int>(u);
      ++n;
    }
    for (std::size_t t = 0; t < nt; ++t) {
      const std::size_t c = target_constraint[t];
      const Track& tr = tracks[c];
      const int eu = plan.slot_of[static_cast<std::size_t>(plan.constraints[c].effector)];
      targets[t] = IkTarget{problem_of[static_cast<std::size_t>(eu)], tr.position[f],
                            tr.oriented ? std::optional<So3>(tr.orientation[f]) : std::nullopt,
                            plan.constraints[c].spec->weight};
    }
    const std::span<IkJoint> joints(problem.data(), n);
    if (nt == 0) {
      // Nothing to solve: the source (or blended) rotations, projected.
      if (count && clamped_start) ++rep.frames_clamped_unsolved;
    } else if (o.solver.method == IkMethod::dls) {
      const IkResult r = solver.solve_dls(joints, std::span<const IkTarget>(targets.data(), nt), settings);
      if (count) {
        iterations += r.iterations;
        rep.iterations_max = std::max(rep.iterations_max, r.iterations);
      }
    } else {
      for (std::size_t t = 0; t < nt; ++t) {
        const std::vector<int>& chain = plan.constraints[target_constraint[t]].chain;
        const int hip = problem_of[static_cast<std::size_t>(plan.slot_of[static_cast<std::size_t>(chain[0])])];
        const int knee = problem_of[static_cast<std::size_t>(plan.slot_of[static_cast<std::size_t>(chain[1])])];
        const int foot = problem_of[static_cast<std::size_t>(plan.slot_of[static_cast<std::size_t>(chain[2])])];
        ik_world_frames(joints, world);
        const Se3& hip_parent = problem[static_cast<std::size_t>(hip)].parent < 0
                                    ? problem[static_cast<std::size_t>(hip)].base
                                    : world[static_cast<std::size_t>(problem[static_cast<std::size_t>(hip)].parent)];
        solve_two_bone(joints, hip, knee, foot, targets[t].position, hip_parent.rotation * Vec3(0, 0, 1),
                       targets[t].orientation);
        for (int j : {hip, knee, foot})
          if (project_onto_limit(problem[static_cast<std::size_t>(j)])) problem[static_cast<std::size_t>(j)].hit_limit = true;
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(joint_of[i]);
      const IkJoint& J = problem[i];
      if (count && J.hit_limit) limited[u] = 1;
      if (J.rotation.quat() == source_rotation[u].quat()) continue;  // not turned: the source's key
      // local' = local R_source^-1 R': the nodes between the joint and its problem parent stay.
      const std::size_t e = frames.at(f, static_cast<std::size_t>(joint_slot[u]));
      local[f * U + u] = (So3::from_quat(frames.rotation[e]) * source_rotation[u].inverse() * J.rotation).quat();
    }
    if (count && nt > 0) ++rep.frames_solved;
  };

  // First the contact edges that blend windows ease from, solved without any blend (from the
  // source pose, as every held frame), and their displacements; a frame in no window is final
  // there. Then every other frame, held or blended. (Displacement mapping: M. Gleicher, "Motion
  // editing with spacetime constraints", I3D 1997; J. Lee, S. Y. Shin, "A hierarchical approach
  // to interactive motion editing for human-like figures", SIGGRAPH 1999.)
  std::vector<char> done(F, 0);
  std::vector<std::size_t> edge_frames;
  std::vector<std::vector<char>> edge_used(C);
  for (std::size_t c = 0; c < C; ++c) {
    const Track& tr = tracks[c];
    if (tr.ease.empty()) continue;
    edge_used[c].assign(tr.windows.size(), 0);
    for (std::size_t edge = 0; edge < tr.windows.size(); ++edge)
      if (tr.windows[edge].frames > 0) {
        edge_used[c][edge] = 1;
        edge_frames.push_back(tr.edge_frame(static_cast<int>(edge)));
      }
  }
  std::sort(edge_frames.begin(), edge_frames.end());
  edge_frames.erase(std::unique(edge_frames.begin(), edge_frames.end()), edge_frames.end());
  auto in_a_window = [&](std::size_t f) {
    for (const Track& tr : tracks)
      if (tr.in_window(f)) return true;
    return false;
  };
  for (std::size_t f : edge_frames) {
    const bool final = !in_a_window(f);
    solve_frame(f, false, final);
    done[f] = final;
  }
  for (std::size_t c = 0; c < C; ++c) {
    if (edge_used[c].empty()) continue;
    const std::vector<int>& chain = plan.constraints[c].chain;
    displacement[c].assign(edge_used[c].size() * chain.size(), Vec3(0.0));
    for (std::size_t edge = 0; edge < edge_used[c].size(); ++edge) {
      if (!edge_used[c][edge]) continue;
      const std::size_t f = tracks[c].edge_frame(static_cast<int>(edge));
      for (std::size_t i = 0; i < chain.size(); ++i) {
        const auto u = static_cast<std::size_t>(plan.slot_of[static_cast<std::size_t>(chain[i])]);
        const So3 source = So3::from_quat(frames.rotation[frames.at(f, static_cast<std::size_t>(joint_slot[u]))]);
        displacement[c][edge * chain.size() + i] = (So3::from_quat(local[f * U + u]) * source.inverse()).log();
      }
    }
  }
  // The windows' weights, now that their edges' displacements are known.
  std::vector<double> dt(F + 1), speed(F + 1), dw(F + 1);  // a window's intervals, far end first
  for (std::size_t c = 0; c < C; ++c) {
    Track& tr = tracks[c];
    const std::vector<int>& chain = plan.constraints[c].chain;
    for (std::size_t edge = 0; edge < tr.windows.size(); ++edge) {
      const Window& win = tr.windows[edge];
      if (win.frames == 0) continue;
      const std::size_t e = tr.edge_frame(static_cast<int>(edge));
      const bool after = edge % 2 == 1;
      double angle = 0;  // D: the edge displacement's largest angle over the chain
      for (std::size_t i = 0; i < chain.size(); ++i)
        angle = std::max(angle, glm::length(displacement[c][edge * chain.size() + i]));
      // The intervals from the far end to the edge; the time past the clip first, moving as the
      // clip's outermost interval.
      std::size_t n = win.beyond_s > 0 ? 1 : 0;
      for (std::size_t f = win.far; f != e; f = after ? f - 1 : f + 1, ++n) {
        const std::size_t f0 = std::min(f, after ? f - 1 : f + 1), f1 = std::max(f, after ? f - 1 : f + 1);
        dt[n] = times[f1] - times[f0];
        speed[n] = 0;
        for (int j : chain) {
          const auto slot = static_cast<std::size_t>(joint_slot[static_cast<std::size_t>(plan.slot_of[static_cast<std::size_t>(j)])]);
          const double turn =
              (So3::from_quat(frames.rotation[frames.at(f1, slot)]) * So3::from_quat(frames.rotation[frames.at(f0, slot)]).inverse()).angle();
          speed[n] = std::max(speed[n], turn / dt[n]);
        }
      }
      if (win.beyond_s > 0) dt[0] = win.beyond_s, speed[0] = speed[1];
      ik_release_schedule(std::span<const double>(dt.data(), n), std::span<const double>(speed.data(), n), angle,
                          std::span<double>(dw.data(), n));
      // w from the far end (0; past the clip, its share there) up to the edge (1).
      double w = 0;
      std::size_t m = 0;
      auto set = [&](std::size_t f) {
        for (Ease& ease : tr.ease[f])
          if (ease.edge == static_cast<int>(edge)) ease.w = std::clamp(w, 0.0, kBelowOne);  // never taken for solved
      };
      if (win.beyond_s > 0) w = dw[m++], set(win.far);
      for (std::size_t f = win.far; f != e;) {
        f = after ? f - 1 : f + 1;
        w += dw[m++];
        if (f != e) set(f);
      }
    }
    for (std::size_t f = 0; f < F; ++f)
      if (tr.in_window(f)) tr.w[f] = std::max(tr.ease[f][0].w, tr.ease[f][1].w);
  }
  for (std::size_t f = 0; f < F; ++f)
    if (!done[f]) solve_frame(f, true, true);
  rep.iterations_mean = rep.frames_solved ? static_cast<double>(iterations) / static_cast<double>(rep.frames_solved) : 0;
  for (std::size_t u = 0; u < U; ++u)
    if (limited[u]) {
      ++rep.joints_at_limit;
      rep.limited_joints.push_back(k.names[static_cast<std::size_t>(plan.joints[u])]);
    }

  // Write-back: the joints that turned at some frame, and the root's translation. A STEP or
  // CUBICSPLINE source keeps its motion between the frames where it is untouched (fps 0: the
  // frames hold its keys; with fps the grid is asked for).
  std::vector<char> untouched(F);
  std::vector<double> values;
  for (std::size_t u = 0; u < U; ++u) {
    bool changed = false;
    for (std::size_t f = 0; f < F; ++f) {
      untouched[f] = local[f * U + u] == frames.rotation[frames.at(f, static_cast<std::size_t>(joint_slot[u]))];
      changed = changed || !untouched[f];
    }
    if (!changed) continue;
    const auto j = static_cast<std::size_t>(plan.joints[u]);
    Sampler s = new_keys(times, 4);
    for (std::size_t f = 0; f < F; ++f) {
      const Quat& q = local[f * U + u];
      s.values[4 * f] = q.x, s.values[4 * f + 1] = q.y, s.values[4 * f + 2] = q.z, s.values[4 * f + 3] = q.w;
    }
    const Sampler* source = o.fps > 0 ? nullptr : source_sampler(clip, k.nodes[j], Path::rotation);
    if (source && source->interpolation != Interpolation::linear)
      s = keys_keeping_source(*source, true, times, s.values, untouched, kIkSourceChordRad);
    else
      finish_keys(s.values, 4, true);
    warn_interpolation(scene, clip, a, k.nodes[j], Path::rotation, warnings);
    out.push_back({k.nodes[j], Path::rotation, std::move(s)});
    rep.moved_joints.push_back(k.names[j]);
  }
  for (double d : drop) rep.root_drop_max_m = std::max(rep.root_drop_max_m, d);
  if (plan.root >= 0 && rep.root_drop_max_m > 0) {
    Sampler s = new_keys(times, 3);
    for (std::size_t f = 0; f < F; ++f) {
      Vec3 t = frames.translation[frames.at(f, static_cast<std::size_t>(root_slot))];
      untouched[f] = !(drop[f] > 0);
      if (drop[f] > 0) {
        // The world drop in the parent's frame (its scale and rotation undone).
        const Mat3 parent = root_parent_slot < 0
                                ? Mat3(1.0)
                                : Mat3(frames.model_T_node[frames.at(f, static_cast<std::size_t>(root_parent_slot))]);
        t += glm::inverse(parent) * (-drop[f] * kUp);
      }
      s.values[3 * f] = t.x, s.values[3 * f + 1] = t.y, s.values[3 * f + 2] = t.z;
    }
    const Sampler* source = o.fps > 0 ? nullptr : source_sampler(clip, k.nodes[static_cast<std::size_t>(plan.root)], Path::translation);
    if (source && source->interpolation != Interpolation::linear)
      s = keys_keeping_source(*source, false, times, s.values, untouched, kIkSourceChordRad * height);
    else
      finish_keys(s.values, 3, false);
    warn_interpolation(scene, clip, a, k.nodes[static_cast<std::size_t>(plan.root)], Path::translation, warnings);
    out.push_back({k.nodes[static_cast<std::size_t>(plan.root)], Path::translation, std::move(s)});
  }

  // The figures, measured on the written clip sampled again (float32 keys and all).
  NodeSlots effectors;
  for (const Resolved& r : plan.constraints) effectors.add(k.nodes[static_cast<std::size_t>(r.effector)]);
  // The written clip as far as the effectors see it: only the channels of their ancestors (and
  // themselves), with the new channels set, instead of a copy of the whole clip.
  Animation written;
  written.name = clip.name;
  for (const Channel& ch : clip.channels) {
    if (ch.sampler < 0 || static_cast<std::size_t>(ch.sampler) >= clip.samplers.size()) continue;
    bool above = false;
    for (NodeId e : effectors.nodes) above = above || is_ancestor_or_self(scene, ch.node, e);
    if (!above) continue;
    written.channels.push_back({ch.node, ch.path, static_cast<int>(written.samplers.size())});
    written.samplers.push_back(clip.samplers[static_cast<std::size_t>(ch.sampler)]);
  }
  for (const NewChannel& n : out) set_channel(written, n.node, n.path, n.sampler);
  ClipFrames after;
  sample_clip(scene, &written, times, effectors.nodes, after, {.world_matrices = false, .world_rotations = false});
  const double scale = height / kHumanHeightM;
  const double out_of_reach = kIkOutOfReachFactor * o.solver.tolerance_m;
  std::vector<Vec3> before_track(F), after_track(F);
  for (std::size_t c = 0; c < C; ++c) {
    const Resolved& r = plan.constraints[c];
    const Track& tr = tracks[c];
    IkConstraintReport cr;
    cr.kind = r.spec->kind;
    cr.effector = k.names[static_cast<std::size_t>(r.effector)];
    const auto es = static_cast<std::size_t>(effector_slot[c]);
    const auto as = static_cast<std::size_t>(effectors.add(k.nodes[static_cast<std::size_t>(r.effector)]));
    for (std::size_t f = 0; f < F; ++f) {
      before_track[f] = frames.world_position[frames.at(f, es)];
      after_track[f] = after.world_position[after.at(f, as)];
    }
    std::size_t run_first = 0;
    double run_worst = 0;
    bool in_run = false;
    auto close_run = [&] {
      if (!in_run) return;
      warnings.push_back({"IK_UNREACHABLE", Severity::warning, "animations[" + std::to_string(a) + "]",
                          times[run_first], "effector " + cr.effector + ", " + distance_text(run_worst) + " short"});
      in_run = false;
    };
    for (std::size_t f = 0; f < F; ++f) {
      if (tr.w[f] < 1) {
        if (tr.in_window(f)) ++cr.frames_blended;
        close_run();
        continue;
      }
      ++cr.frames_constrained;
      const double before = glm::length(before_track[f] - tr.position[f]);
      const double residual = glm::length(after_track[f] - tr.position[f]);
      cr.residual_before_max_m = std::max(cr.residual_before_max_m, before);
      cr.residual_after_max_m = std::max(cr.residual_after_max_m, residual);
      cr.residual_before_mean_m += before;
      cr.residual_after_mean_m += residual;
      if (residual > out_of_reach) {
        ++cr.frames_out_of_reach;
        if (!in_run) in_run = true, run_first = f, run_worst = 0;
        run_worst = std::max(run_worst, residual);
      } else {
        close_run();
      }
    }
    close_run();
    if (cr.frames_constrained) {
      cr.residual_before_mean_m /= static_cast<double>(cr.frames_constrained);
      cr.residual_after_mean_m /= static_cast<double>(cr.frames_constrained);
    }
    if (cr.kind == IkConstraintKind::lock_contacts) {
      cr.contacts = tr.held.size();
      cr.contact_frames_trimmed = tr.frames_trimmed;
      cr.contacts_dropped = tr.contacts_dropped;
      cr.detected = r.spec->contact_frames.empty();
      if (cr.detected) {  // given frames: no threshold was used
        cr.max_speed_mps = tr.contacts.max_speed_mps;
        cr.max_height_m = tr.contacts.max_height_m;
      }
      cr.slide_before_m = slide(tr.held, before_track);
      cr.slide_after_m = slide(tr.held, after_track);
      cr.foot_speed_before_mps = horizontal_speeds(times, before_track);
      cr.foot_speed_after_mps = horizontal_speeds(times, after_track);
      cr.skating_ratio_before = skating_ratio(before_track, cr.foot_speed_before_mps, tr.contacts.floor_m, scale);
      cr.skating_ratio_after = skating_ratio(after_track, cr.foot_speed_after_mps, tr.contacts.floor_m, scale);
      cr.foot_height_before_m.resize(F);
      cr.foot_height_after_m.resize(F);
      for (std::size_t f = 0; f < F; ++f) {
        cr.foot_height_before_m[f] = glm::dot(before_track[f], kUp) - tr.contacts.floor_m;
        cr.foot_height_after_m[f] = glm::dot(after_track[f], kUp) - tr.contacts.floor_m;
      }
    }
    rep.constraints.push_back(std::move(cr));
  }
  return rep;
}

}  // namespace

Result<IkReport> apply_ik(Scene& scene, const IkOptions& options) {
  IkReport report;
  if (options.constraints.empty()) return report;
  // Ranges built in code (the option reader checks its own): first after last would wrap.
  for (std::size_t c = 0; c < options.constraints.size(); ++c) {
    const IkConstraint& k = options.constraints[c];
    const bool lock = k.kind == IkConstraintKind::lock_contacts;
    for (const NumberRange& r : lock ? k.contact_frames : k.frames_s)
      if (!(r.first <= r.last) || r.first < 0)
        return fail(constraint_path(c, k.kind), ".frames: [", r.first, ", ", r.last,
                    "] must be a range with 0 <= first <= last (", lock ? "frame indices" : "seconds", ")");
  }
  auto plan = make_plan(scene, options);
  if (!plan) return plan.error();
  auto animations = select_animations(scene, options.animations);
  if (!animations) return animations.error();
  const double height = skeleton_height(scene);
  // Every clip is solved before any is changed: an error (or strict) leaves the scene as it was.
  std::vector<std::vector<NewChannel>> solved;
  for (std::size_t a : *animations) {
    std::vector<NewChannel> out;
    auto rep = solve_clip(scene, a, *plan, options, height, out, report.warnings);
    if (!rep) return rep.error();
    report.animations.push_back(std::move(*rep));
    solved.push_back(std::move(out));
  }
  if (options.strict) {
    std::vector<const IkWarning*> unreachable;
    for (const IkWarning& w : report.warnings)
      if (w.code == "IK_UNREACHABLE") unreachable.push_back(&w);
    if (!unreachable.empty())
      return fail(unreachable.front()->text(), " (strict: an unreachable target fails the file",
                  unreachable.size() > 1 ? "; " + std::to_string(unreachable.size() - 1) + " more" : std::string(),
                  ")");
  }
  for (std::size_t i = 0; i < animations->size(); ++i)
    for (NewChannel& n : solved[i]) set_channel(scene.animations[(*animations)[i]], n.node, n.path, std::move(n.sampler));
  return report;
}

double ik_release_schedule(std::span<const double> dt_s, std::span<const double> speed, double angle_rad,
                           std::span<double> dw) {
  SKELPIPE_ASSERT(speed.size() == dt_s.size() && dw.size() == dt_s.size(), "one speed and one part per interval");
  const std::size_t n = dt_s.size();
  if (n == 0) return 0;
  if (!(angle_rad > 0)) {
    double total = 0, peak = 0;
    for (std::size_t k = 0; k < n; ++k) total += dt_s[k], peak = std::max(peak, speed[k]);
    for (std::size_t k = 0; k < n; ++k) dw[k] = dt_s[k] / total;
    return peak;
  }
  // The level of a set A of intervals filled together, L_A = (D + sum_A s dt) / sum_A dt, is at
  // least the true level (sum_A (L - s) dt <= sum max(0, L - s) dt), so an interval with s >= L_A
  // gets no water; dropping those lowers L_A, and when none is left to drop it is the level. The
  // slowest interval always stays (L_A > the mean of s over A), also under rounding. dw[k] > 0
  // marks A meanwhile.
  const auto slowest = static_cast<std::size_t>(std::min_element(speed.begin(), speed.end()) - speed.begin());
  std::fill(dw.begin(), dw.end(), 1.0);
  double level = 0;
  for (bool dropped = true; dropped;) {
    double time = 0, turn = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (dw[k] > 0) time += dt_s[k], turn += speed[k] * dt_s[k];
    level = (angle_rad + turn) / time;
    dropped = false;
    for (std::size_t k = 0; k < n; ++k)
      if (dw[k] > 0 && k != slowest && speed[k] >= level) dw[k] = 0, dropped = true;
  }
  double sum = 0;
  for (std::size_t k = 0; k < n; ++k) sum += dw[k] = dw[k] > 0 ? std::max(0.0, (level - speed[k]) * dt_s[k] / angle_rad) : 0;
  if (!(sum > 0)) dw[slowest] = sum = 1;  // D below the rounding of the speeds
  for (std::size_t k = 0; k < n; ++k) dw[k] /= sum;  // 1 to rounding: make it 1
  return level;
}

Result<std::pair<std::string, std::string>> split_ik_lock(const Scene& scene, const std::string& text) {
  auto names_joint = [&](const std::string& side) {
    std::size_t index = 0;
    if (parse_index(side, index)) return index < scene.nodes.size();
    for (const Skin& skin : scene.skins)
      for (NodeId j : skin.joints)
        if (scene.node(j).name == side) return true;
    return false;
  };
  std::vector<std::size_t> colons, joints;
  for (std::size_t at = text.find(':'); at != std::string::npos; at = text.find(':', at + 1)) {
    if (at == 0 || at + 1 == text.size()) continue;
    colons.push_back(at);
    if (names_joint(text.substr(0, at)) && names_joint(text.substr(at + 1))) joints.push_back(at);
  }
  auto split = [&](std::size_t at) { return std::pair{text.substr(0, at), text.substr(at + 1)}; };
  if (joints.size() == 1) return split(joints.front());
  if (joints.empty() && colons.size() == 1) return split(colons.front());  // apply_ik names the unknown joint
  if (colons.empty())
    return fail("--lock: expected EFFECTOR:CHAIN_ROOT (e.g. LeftFoot:LeftUpLeg), got \"", text, "\"");
  std::string list;
  for (std::size_t at : joints.empty() ? colons : joints)
    list += (list.empty() ? "" : ", ") + ("\"" + text.substr(0, at) + "\" : \"" + text.substr(at + 1) + "\"");
  return fail("--lock \"", text, "\": ", joints.empty() ? "no split at a ':' names two joints of the file"
                                                     : "more than one split at a ':' names two joints",
              " (the splits: ", list, ")");
}

void ik_report_figures(const IkReport& report, StageReport& out) {
  for (const IkAnimationReport& a : report.animations) {
    const std::string at = "animations[" + std::to_string(a.animation) + "].";
    out.figures.push_back({at + "frames", static_cast<double>(a.frames)});
    out.figures.push_back({at + "frames_solved", static_cast<double>(a.frames_solved)});
    out.figures.push_back({at + "iterations_mean", a.iterations_mean});
    out.figures.push_back({at + "iterations_max", static_cast<double>(a.iterations_max)});
    {
      std::string names;
      for (const std::string& n : a.limited_joints) names += (names.empty() ? "" : ", ") + n;
      out.figures.push_back({at + "joints_at_limit", static_cast<double>(a.joints_at_limit), "", names});
    }
    out.figures.push_back({at + "frames_clamped_unsolved", static_cast<double>(a.frames_clamped_unsolved)});
    out.figures.push_back({at + "joints_moved", static_cast<double>(a.moved_joints.size())});
    if (a.root_drop_max_m > 0) out.figures.push_back({at + "root_drop_max_m", a.root_drop_max_m, "m"});
    for (std::size_t c = 0; c < a.constraints.size(); ++c) {
      const IkConstraintReport& r = a.constraints[c];
      const std::string ct = at + "constraints[" + std::to_string(c) + "].";
      auto add = [&](const char* name, double v, const char* unit = "") { out.figures.push_back({ct + name, v, unit, r.effector}); };
      add("frames_constrained", static_cast<double>(r.frames_constrained));
      if (r.kind == IkConstraintKind::lock_contacts) add("frames_blended", static_cast<double>(r.frames_blended));
      add("residual_before_max_m", r.residual_before_max_m, "m");
      add("residual_before_mean_m", r.residual_before_mean_m, "m");
      add("residual_after_max_m", r.residual_after_max_m, "m");
      add("residual_after_mean_m", r.residual_after_mean_m, "m");
      add("frames_out_of_reach", static_cast<double>(r.frames_out_of_reach));
      if (r.kind == IkConstraintKind::lock_contacts) {
        add("contacts", static_cast<double>(r.contacts));
        add("contact_frames_trimmed", static_cast<double>(r.contact_frames_trimmed));
        add("contacts_dropped", static_cast<double>(r.contacts_dropped));
        add("slide_before_m", r.slide_before_m, "m");
        add("slide_after_m", r.slide_after_m, "m");
        add("skating_ratio_before", r.skating_ratio_before);
        add("skating_ratio_after", r.skating_ratio_after);
        if (r.detected) {
          add("max_speed_mps", r.max_speed_mps, "m/s");
          add("max_height_m", r.max_height_m, "m");
        }
        for (const auto& [name, unit, what, chart, y] :
             {std::tuple{"foot_height_before_m", "m", "height before", "foot height", &r.foot_height_before_m},
              std::tuple{"foot_height_after_m", "m", "height after", "foot height", &r.foot_height_after_m},
              std::tuple{"foot_speed_before_mps", "m/s", "speed before", "foot horizontal speed", &r.foot_speed_before_mps},
              std::tuple{"foot_speed_after_mps", "m/s", "speed after", "foot horizontal speed", &r.foot_speed_after_mps}})
          if (y->size() == a.times.size())
            out.series.push_back({ct + name, unit, r.effector + " " + what, chart, a.times, *y});
      }
    }
  }
}

Result<IkReport> run_ik(io::Asset& asset, const IkOptions& options, StageReport& out) {
  auto selected = select_animations(asset.scene, options.animations);
  if (!selected) return selected.error();
  const VertexErrorProbe probe = VertexErrorProbe::before(asset, *selected, out);
  auto report = apply_ik(asset.scene, options);
  if (!report) return report.error();
  ik_report_figures(*report, out);
  out.warnings.insert(out.warnings.end(), report->warnings.begin(), report->warnings.end());
  if (Status s = probe.report(asset, out); !s) return s.error();
  return report;
}

namespace {

class IkStage final : public Stage {
 public:
  explicit IkStage(IkOptions options) : options_(std::move(options)) {}

  Status run(Job& job, RunContext& ctx) const override {
    if (!job.asset) return fail("ik: no scene loaded (the pipeline must start with load)");
    auto report = run_ik(*job.asset, options_, ctx.report);
    if (!report) return report.error().at(job.input.string());
    return Status::ok();
  }

 private:
  IkOptions options_;
};

// `auto` or a number > 0 (read_number's rules), for a contact threshold.
void read_threshold(OptionReader& in, std::string_view name, std::optional<double>& value, std::string_view doc,
                    std::string_view unit) {
  std::string text = "auto";
  in.read(name, text, {.doc = doc, .unit = unit});
  if (text == "auto" || in.describing_only()) return;
  const OptionSpec spec{.doc = "", .min = 0, .min_exclusive = true};
  auto v = read_number(text, false, spec);
  if (!v) return in.add_error(in.error(name, "expected auto or a number: " + v.error().message()));
  value = *v;
}

}  // namespace

Result<IkOptions> read_ik_options(OptionReader& in) {
  IkOptions o;
  std::string method = "dls";
  in.read_map("solver", {.doc = "how each frame is solved"}, [&](OptionReader& s) {
    s.read("method", method,
           {.doc = "dls: damped least squares on every active constraint together; two_bone: the analytic "
                   "hip-knee-ankle solution per chain (3-joint chains only)",
            .choices = {"dls", "two_bone"}});
    s.read("max_iterations", o.solver.max_iterations, {.doc = "steps per frame at most (dls)", .min = 1, .max = 10000});
    s.read("tolerance_m", o.solver.tolerance_m,
           {.doc = "converged when every target is this close; a frame left farther than 10x this is out of reach",
            .unit = "m", .min = 0, .min_exclusive = true});
    s.read("max_step_deg", o.solver.max_step_deg,
           {.doc = "no joint turns more than this in one step (dls)", .unit = "deg", .min = 0, .max = 180,
            .min_exclusive = true});
  });
  auto common = [&](OptionReader& c, IkConstraint& k, std::string_view orientation_doc) {
    c.read("effector", k.effector, {.doc = "the joint to place, by name or node index", .required = true});
    c.read("chain_root", k.chain_root,
           {.doc = "the first joint that may turn (the effector or an ancestor of it); the joints from here "
                   "to the effector turn",
            .required = true});
    c.read("orientation", k.orientation, {.doc = orientation_doc});
    c.read("weight", k.weight,
           {.doc = "weight against the other constraints solved at the same frame", .min = 0, .max = 1e6,
            .min_exclusive = true});
  };
  const auto lock = [&](OptionReader& c, std::size_t) {
    IkConstraint k;
    k.kind = IkConstraintKind::lock_contacts;
    k.orientation = true;
    common(c, k, "hold the effector's world rotation too (that of the contact's middle frame)");
    c.read_map("detect", {.doc = "contact detection from the effector's speed and height (kin/contacts.h)"},
               [&](OptionReader& d) {
                 read_threshold(d, "max_speed_mps", k.detect.max_speed_mps,
                                "enter a contact below this speed; auto: max(0.1 H/s, a quarter of the 90th "
                                "percentile speed), H the rig's height",
                                "m/s");
                 read_threshold(d, "max_height_m", k.detect.max_height_m,
                                "enter a contact below this height above the clip's lowest point; auto: "
                                "max(0.05 H, a quarter of the 90th percentile height)",
                                "m");
                 d.read("min_duration_s", k.detect.min_duration_s,
                        {.doc = "shorter contacts are dropped", .unit = "s", .min = 0, .max = 3600});
               });
    c.read("frames", k.contact_frames,
           {.doc = "the contacts as frame indices [[first, last], ...] instead of detect; all: detect", .min = 0});
    c.read("blend_s", k.blend_s,
           {.doc = "ease in and out of each contact over this time", .unit = "s", .min = 0, .max = 60});
    o.constraints.push_back(std::move(k));
  };
  const auto reach = [&](OptionReader& c, std::size_t) {
    IkConstraint k;
    k.kind = IkConstraintKind::reach;
    common(c, k, "reach the target's world rotation too (node and joint targets)");
    c.read_map("target", {.doc = "where the effector goes: one of node, position, joint"}, [&](OptionReader& t) {
      std::vector<double> position;
      double time_s = 0;
      t.read("node", k.target_name, {.doc = "a node's world position (per frame), by name or index"});
      t.read("position", position, {.doc = "a fixed world position [x, y, z]", .unit = "m"});
      std::string joint;
      t.read("joint", joint, {.doc = "a joint's world track, by name or node index (e.g. the effector's own)"});
      t.read("time_s", time_s, {.doc = "with joint: its pose at this one time instead of its track", .unit = "s",
                                .min = 0});
      if (t.describing_only()) return;
      const int given = int(t.given("node")) + int(t.given("position")) + int(t.given("joint"));
      if (given != 1)
        return t.add_error(fail(t.where(), ": target needs exactly one of node, position, joint (", given, " given)"));
      if (t.given("time_s") && !t.given("joint")) t.add_error(t.error("time_s", "only a joint target takes time_s"));
      if (t.given("position")) {
        if (position.size() != 3) return t.add_error(t.error("position", "expected [x, y, z], got " +
                                                                           std::to_string(position.size()) + " numbers"));
        k.target = IkTargetKind::position;
        k.target_position = Vec3(position[0], position[1], position[2]);
      } else if (t.given("joint")) {
        k.target = IkTargetKind::joint;
        k.target_name = joint;
        if (t.given("time_s")) k.target_time_s = time_s;
      } else {
        k.target = IkTargetKind::node;
      }
    });
    c.read("frames", k.frames_s, {.doc = "active at the times inside these ranges [[t0, t1], ...]; all: every frame",
                                  .unit = "s", .min = 0});
    if (!c.describing_only() && k.orientation && k.target == IkTargetKind::position)
      c.add_error(c.error("orientation", "a position target has no rotation to reach (use a node or joint target)"));
    o.constraints.push_back(std::move(k));
  };
  in.read_variants("constraints", {.doc = "what to solve for; the constraints active at a frame solve together"},
                   {{"lock_contacts", "hold a foot where it stands during its contacts", lock},
                    {"reach", "move an effector to a target", reach}});
  in.read_list("limits", {.doc = "joint limits, per joint, in a named Euler sequence (enforced by projection)"},
               [&](OptionReader& l, std::size_t) {
                 IkJointLimit lim;
                 std::string sequence = "XYZ";
                 std::vector<double> min_deg{-180, -180, -180}, max_deg{180, 180, 180};
                 l.read("joint", lim.joint, {.doc = "a joint of a chain, by name or node index", .required = true});
                 l.read("sequence", sequence,
                        {.doc = "Euler sequence as scipy writes it: XYZ intrinsic, xyz extrinsic"});
                 l.read("min_deg", min_deg, {.doc = "the three angles' lower bounds", .unit = "deg", .min = -360, .max = 360});
                 l.read("max_deg", max_deg, {.doc = "the three angles' upper bounds", .unit = "deg", .min = -360, .max = 360});
                 if (l.describing_only()) return;
                 auto seq = EulerSequence::parse(sequence);
                 if (!seq) l.add_error(l.error("sequence", "\"" + sequence + "\" is not an Euler sequence (XYZ, zyx, ZXZ, ...)"));
                 for (auto [name, v] : {std::pair{"min_deg", &min_deg}, std::pair{"max_deg", &max_deg}})
                   if (v->size() != 3)
                     l.add_error(l.error(name, "expected three angles, got " + std::to_string(v->size())));
                 if (!seq || min_deg.size() != 3 || max_deg.size() != 3) return;
                 for (int i = 0; i < 3; ++i)
                   if (min_deg[static_cast<std::size_t>(i)] > max_deg[static_cast<std::size_t>(i)])
                     return l.add_error(l.error("min_deg", "angle " + std::to_string(i) + ": min above max"));
                 lim.sequence = *seq;
                 lim.min_deg = Vec3(min_deg[0], min_deg[1], min_deg[2]);
                 lim.max_deg = Vec3(max_deg[0], max_deg[1], max_deg[2]);
                 o.limits.push_back(std::move(lim));
               });
  in.read_map("root", {.doc = "the root joint (the chain roots' common ancestor)"}, [&](OptionReader& r) {
    r.read("adjust_height", o.adjust_height,
           {.doc = "lower the root as little as needed for the planted feet to be reached (Kovar et al. 2002)"});
  });
  in.read("strict", o.strict, {.doc = "an unreachable target fails the file instead of a warning"});
  in.read("animations", o.animations, {.doc = "animations to solve, by name or index (default: all)"});
  in.read("fps", o.fps,
          {.doc = "frame rate of the new keys; 0: the key times of the channels that move the chains",
           .unit = "Hz", .min = 0, .max = 10000});
  in.read("skin", o.skin, {.doc = "the skin, by name or index (default: the first holding the first effector)"});
  if (Status s = in.finish(); !s) return s.error();
  o.solver.method = method == "two_bone" ? IkMethod::two_bone : IkMethod::dls;
  return o;
}

std::unique_ptr<Stage> make_ik_stage(IkOptions options) { return std::make_unique<IkStage>(std::move(options)); }

StageInfo ik_stage_info() {
  return {"ik",
          "Foot locking, reach targets and joint limits, solved per frame (damped least squares or "
          "two-bone) and written back as new rotation keys of the joints that moved.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            auto o = read_ik_options(in);
            if (!o) return o.error();
            return make_ik_stage(std::move(*o));
          }};
}

}  // namespace skelpipe
