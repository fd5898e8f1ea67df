// The kinematics layer (kin/): skeletons, exponential coordinates, chains and their Jacobians,
// between sample/ (evaluating clips) and stages/ (twists, IK). Conventions: math/conventions.h;
// formulas: KINEMATICS.md "Kinematic chains".
//
// A skeleton is the view of one skin that kinematics works on: its joints in skin.joints order
// (the order glTF's JOINTS_n attributes, SMPL's pose vectors and every export use), the parent of
// each joint among them, a parents-first order, names, and the rest pose.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/math/transform.h"
#include "skelpipe/model/scene.h"

namespace skelpipe {

struct Skeleton {
  int skin = -1;                    // index into Scene::skins
  std::vector<NodeId> nodes;        // joint j is node nodes[j]: skin.joints order
  std::vector<std::string> names;   // the nodes' names, as in the file ("" when unnamed)
  // The nearest proper ancestor of joint j that is a joint of this skin, as a joint index; -1 for
  // a root of the skeleton (a skin may have several: glTF only asks for a common root node, which
  // need not be a joint).
  std::vector<int> parent;
  // True when that parent joint is the node's own parent. False when other nodes lie between
  // them (an armature node, a helper bone that is not in the skin): the joint's transform relative
  // to its parent joint is then the product along the way, not the node's own local transform.
  std::vector<bool> parent_is_direct;
  std::vector<int> order;           // every joint once, each after its parent
  std::vector<Trs> rest_local;      // the node's own rest TRS (parent_T_node, of its node parent)
  std::vector<Mat4> rest_world;     // model_T_joint in the rest pose (no animation)
  // The rest world rotation: the product of the rest local rotations from the root node down
  // (PoseSampler::world_rotations; the rotation part of rest_world when scales are uniform).
  std::vector<Quat> rest_world_rotation;

  std::size_t size() const { return nodes.size(); }
};

// The skeleton of scene.skins[skin]. Fails, naming the skin and joint, when a joint is not a node
// of the scene or is listed twice (glTF forbids both; io/ refuses them, a scene built in code may
// not).
Result<Skeleton> make_skeleton(const Scene& scene, int skin);

}  // namespace skelpipe
