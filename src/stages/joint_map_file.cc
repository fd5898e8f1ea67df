// The joint map YAML of `skelpipe twists import --joint-map` (kin/smpl.h JointMap): read here, with
// the position and duplicate-key helpers of every other YAML file skelpipe reads, so that the
// kinematics layer never sees yaml-cpp.
#include "skelpipe/stages/joint_map_file.h"

#include <charconv>
#include <cctype>
#include <optional>

#include <yaml-cpp/yaml.h>

#include "stages/yaml_options.h"

namespace skelpipe {
namespace {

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
