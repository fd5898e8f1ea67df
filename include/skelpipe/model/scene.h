// The scene model: plain data, independent of any file format. io/ fills it from glTF and writes it
// back; stages change it; sample/ evaluates it. Conventions (units, quaternion order, frames) are in
// math/conventions.h.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/math/quat.h"
#include "skelpipe/math/types.h"
#include "skelpipe/model/ids.h"
#include "skelpipe/model/key_times.h"

namespace skelpipe {

// A node of the hierarchy with its local (parent_T_node) transform. glTF allows either TRS or a
// matrix; a node given as a matrix keeps it in `matrix`, and `translation/rotation/scale` hold its
// decomposition when it has one (so an animation channel can still override one part).
struct Node {
  std::string name;
  NodeId parent;                  // invalid for a root
  std::vector<NodeId> children;   // in file order
  Vec3 translation{0.0};
  Quat rotation;                  // unit
  Vec3 scale{1.0};
  std::optional<Mat4> matrix;     // set when the file gives `matrix` instead of TRS
  int mesh = -1;                  // glTF mesh index, -1 for none
  int skin = -1;                  // index into Scene::skins, -1 for none
  int morph_target_count = 0;     // number of morph targets of `mesh` (0 without mesh)
  std::vector<double> weights;    // default morph weights (node's, else mesh's), may be empty
};

struct Skin {
  std::string name;
  std::vector<NodeId> joints;               // JointId j is joints[j.value]
  std::vector<Mat4> inverse_bind_matrices;  // joint_T_model at bind, one per joint (identity if absent)
  NodeId skeleton;                          // optional common root; invalid when not given
  NodeId joint_node(JointId j) const { return joints[static_cast<std::size_t>(j.value)]; }
};

enum class Path { translation, rotation, scale, weights };
enum class Interpolation { step, linear, cubic_spline };

// A keyframe track: `times` strictly increasing (seconds), shared with the samplers that have the
// same ones (KeyTimes: copy on write); `values` holds `components` doubles per
// key for STEP and LINEAR, and three groups (in-tangent, value, out-tangent) per key for
// CUBICSPLINE, as glTF stores them. Rotations are (x, y, z, w); io/ stores STEP and LINEAR rotation
// keys unit length (CUBICSPLINE ones as in the file: Appendix C normalises the curve instead).
struct Sampler {
  Interpolation interpolation = Interpolation::linear;
  int components = 0;  // 3 (translation, scale), 4 (rotation), morph target count (weights)
  KeyTimes times;
  std::vector<double> values;

  std::size_t key_count() const { return times.size(); }
  // Doubles per key in `values`: components, or 3 * components for CUBICSPLINE.
  std::size_t stride() const {
    return static_cast<std::size_t>(components) *
           (interpolation == Interpolation::cubic_spline ? 3u : 1u);
  }
  // The key's value (not its tangents).
  std::span<const double> value(std::size_t key) const {
    std::size_t offset = key * stride() +
        (interpolation == Interpolation::cubic_spline ? static_cast<std::size_t>(components) : 0u);
    return {values.data() + offset, static_cast<std::size_t>(components)};
  }
  bool operator==(const Sampler&) const = default;
};

struct Channel {
  NodeId node;
  Path path = Path::translation;
  int sampler = -1;  // index into Animation::samplers
  bool operator==(const Channel&) const = default;
};

// One clip. Channels skelpipe does not model (KHR_animation_pointer and other extension targets)
// are not here; io/ keeps them and writes them back unchanged.
struct Animation {
  std::string name;
  std::vector<Sampler> samplers;
  std::vector<Channel> channels;
  int source_index = -1;  // index in the file it was read from; -1 for a new animation

  double start_time() const;  // first key time over all samplers, 0 when there is none
  double end_time() const;    // last key time over all samplers, 0 when there is none
  // The clip's length in seconds, the one meaning of "duration" in skelpipe: the glTF playback
  // length, i.e. the last key time. glTF clips play on a timeline from t = 0 whatever time their
  // first key has (before it every channel holds its first key), so keys from 0.0333 to 3.3667 s
  // make a 3.3667 s clip; start_time() says where the keys start. Counts the channels modeled
  // here; io::clip_times() adds those a file has that skelpipe passes through
  // (KHR_animation_pointer). 0 for an animation without keys.
  double duration() const { return end_time(); }
  // Every key time of every sampler, sorted, duplicates removed.
  std::vector<double> key_times() const;
  bool operator==(const Animation&) const = default;
};

struct Scene {
  std::vector<Node> nodes;
  std::vector<Skin> skins;
  std::vector<Animation> animations;
  std::vector<std::vector<NodeId>> scenes;  // root nodes of each glTF scene
  int default_scene = -1;                   // glTF `scene`, -1 when absent

  const Node& node(NodeId id) const { return nodes[static_cast<std::size_t>(id.value)]; }
  Node& node(NodeId id) { return nodes[static_cast<std::size_t>(id.value)]; }
};

std::string_view to_string(Path path);                    // "translation", ... as in glTF
std::string_view to_string(Interpolation interpolation);  // "STEP", "LINEAR", "CUBICSPLINE"
// Components a path carries per key, given the target node (weights: its morph target count).
int components_of(Path path, const Node& target);

}  // namespace skelpipe
