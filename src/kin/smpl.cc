#include "skelpipe/kin/smpl.h"

#include <cctype>
#include <charconv>
#include <optional>

#include <yaml-cpp/yaml.h>

// The joint map is the one YAML file the kinematics layer reads; it shares the position and
// duplicate-key helpers of every other YAML file skelpipe reads (private to skelpipe_core).
#include "stages/yaml_options.h"

namespace skelpipe {
namespace {

// SMPL's 22 body joints: the part all three layouts share.
constexpr std::string_view kBody[] = {
    "pelvis",        "left_hip",       "right_hip",  "spine1",      "left_knee",  "right_knee",
    "spine2",        "left_ankle",     "right_ankle", "spine3",     "left_foot",  "right_foot",
    "neck",          "left_collar",    "right_collar", "head",      "left_shoulder",
    "right_shoulder", "left_elbow",    "right_elbow", "left_wrist", "right_wrist"};
constexpr int kBodyParents[] = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};
constexpr int kHead = 15, kLeftWrist = 20, kRightWrist = 21;
constexpr std::string_view kFingers[] = {"index", "middle", "pinky", "ring", "thumb"};

SmplJointTable body_table(std::string_view name) {
  SmplJointTable t;
  t.name = name;
  for (std::string_view j : kBody) t.joints.emplace_back(j);
  t.parents.assign(std::begin(kBodyParents), std::end(kBodyParents));
  return t;
}

void add_joint(SmplJointTable& t, std::string name, int parent) {
  t.joints.push_back(std::move(name));
  t.parents.push_back(parent);
}

// 15 finger joints of one hand: per finger, joint 1 on the wrist, 2 on 1, 3 on 2.
void add_hand(SmplJointTable& t, std::string_view side, int wrist) {
  for (std::string_view finger : kFingers)
    for (int k = 1; k <= 3; ++k)
      add_joint(t, std::string(side) + "_" + std::string(finger) + std::to_string(k),
                k == 1 ? wrist : static_cast<int>(t.joints.size()) - 1);
}

SmplJointTable make_table(SmplLayout layout) {
  switch (layout) {
    case SmplLayout::smpl: {
      SmplJointTable t = body_table("SMPL");
      add_joint(t, "left_hand", kLeftWrist);
      add_joint(t, "right_hand", kRightWrist);
      return t;
    }
    case SmplLayout::smplh: {
      SmplJointTable t = body_table("SMPL-H");
      add_hand(t, "left", kLeftWrist);
      add_hand(t, "right", kRightWrist);
      return t;
    }
    case SmplLayout::smplx: {
      SmplJointTable t = body_table("SMPL-X");
      add_joint(t, "jaw", kHead);
      add_joint(t, "left_eye_smplhf", kHead);
      add_joint(t, "right_eye_smplhf", kHead);
      add_hand(t, "left", kLeftWrist);
      add_hand(t, "right", kRightWrist);
      return t;
    }
  }
  return body_table("?");
}

bool is_separator(char c) { return c == '_' || c == '-' || c == '.' || c == ' ' || c == ':'; }

// A YAML scalar as a node index: digits only (a name such as "12abc" or "-1" is not one).
std::optional<int> node_index(const std::string& text) {
  if (text.empty() || text.size() > 9) return std::nullopt;
  for (char c : text)
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
  int v = 0;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

}  // namespace

const SmplJointTable& smpl_joint_table(SmplLayout layout) {
  static const SmplJointTable tables[] = {make_table(SmplLayout::smpl), make_table(SmplLayout::smplh),
                                          make_table(SmplLayout::smplx)};
  return tables[static_cast<int>(layout)];
}

std::string joint_name_key(std::string_view name) {
  std::string key;
  key.reserve(name.size());
  for (char c : name)
    if (!is_separator(c)) key.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  return key;
}

bool same_joint_name(std::string_view a, std::string_view b) { return joint_name_key(a) == joint_name_key(b); }

Result<JointMap> read_joint_map(const std::filesystem::path& file) {
  auto loaded = load_yaml_file(file, "the joint map");
  if (!loaded) return loaded.error();
  const YAML::Node root = std::move(*loaded);
  if (!root.IsMap())
    return fail(yaml_position(file, root.Mark()),
                ": a joint map is a YAML mapping of pose-file joint names to rig joint names or node "
                "indices (pelvis: Hips)");
  if (Status s = check_unique_keys(file, root); !s) return s.error();
  JointMap map;
  map.file = file;
  for (const auto& kv : root) {
    const std::string where = yaml_position(file, kv.first.Mark());
    if (!kv.first.IsScalar() || kv.first.Scalar().empty())
      return fail(where, ": a joint map key is a joint name of the pose file");
    if (!kv.second.IsScalar() || kv.second.Scalar().empty())
      return fail(yaml_position(file, kv.second.Mark()), ": `", kv.first.Scalar(),
                  "` must map to a rig joint name or a node index");
    JointMapEntry e;
    e.file_joint = kv.first.Scalar();
    e.where = where;
    const std::string& value = kv.second.Scalar();
    if (auto index = node_index(value); index && kv.second.Tag() != "!") e.rig_node = *index;
    else e.rig_joint = value;
    for (const JointMapEntry& before : map.entries) {
      if (same_joint_name(before.file_joint, e.file_joint))
        return fail(where, ": `", e.file_joint, "` is mapped twice (first as `", before.file_joint, "` at ",
                    before.where, ")");
      const bool same_target = e.rig_node >= 0 ? before.rig_node == e.rig_node
                                               : before.rig_node < 0 && same_joint_name(before.rig_joint, e.rig_joint);
      if (same_target)
        return fail(where, ": `", e.file_joint, "` and `", before.file_joint, "` (", before.where,
                    ") both map onto rig joint `", value, "`");
    }
    map.entries.push_back(std::move(e));
  }
  return map;
}

}  // namespace skelpipe
