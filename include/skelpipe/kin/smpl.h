// SMPL's joint layouts (SMPL, SMPL-H, SMPL-X) and how a pose file's joints find a rig's joints:
// by name, case- and separator-insensitively, or through a joint map file. The tables are the body
// models' kinematic trees (joint names as the smplx package's joint_names.py spells them, parents
// as the models' kintree_table); ../shared/DEPENDENCIES.md "SMPL / AMASS files".
//   SMPL    24 joints: pelvis ... right_wrist (22 body joints), left_hand, right_hand.
//   SMPL-H  52 joints: SMPL's first 22, then 15 left-hand and 15 right-hand finger joints.
//   SMPL-X  55 joints: SMPL's first 22, jaw, left_eye_smplhf, right_eye_smplhf (all three children
//           of head), then the 15 + 15 finger joints.
// Finger joints come per hand in the order index, middle, pinky, ring, thumb, three each (1 at the
// wrist, 3 at the tip): "left_index1", "left_index2", ..., "right_thumb3"; each finger's joint 1 is
// a child of the wrist, 2 of 1, 3 of 2.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/error.h"

namespace skelpipe {

enum class SmplLayout { smpl, smplh, smplx };

struct SmplJointTable {
  std::string_view name;                  // "SMPL", "SMPL-H", "SMPL-X"
  std::vector<std::string> joints;        // joint names in pose-vector order
  std::vector<int> parents;               // index into joints, -1 for the pelvis
  std::size_t size() const { return joints.size(); }
};

// The built-in table of `layout` (built once, then shared).
const SmplJointTable& smpl_joint_table(SmplLayout layout);

// A joint name for matching: lower case, without the separators '_', '-', '.', ' ' and ':', so
// "Left_Hip", "left-hip" and "lefthip" are one name.
std::string joint_name_key(std::string_view name);
bool same_joint_name(std::string_view a, std::string_view b);

// A joint map file: which rig joint each joint of a pose file drives, for rigs whose names are not
// SMPL's. YAML, one mapping of file joint name -> rig joint name (a string) or rig node index (a
// non-negative integer):
//   pelvis: Hips
//   left_hip: LeftUpLeg
//   spine1: 12
// (a quoted number, '12', is a name). Joint names are compared as same_joint_name() says. Whether a name exists in the pose file or
// the rig is checked where both are known (kin/pose_import.h); every entry keeps its position.
struct JointMapEntry {
  std::string file_joint;  // as written
  std::string rig_joint;   // as written; empty when rig_node is given
  int rig_node = -1;       // a node index, or -1
  std::string where;       // "MAP.yaml:LINE:COL" of the entry's key
};
struct JointMap {
  std::filesystem::path file;
  std::vector<JointMapEntry> entries;  // in file order
};

// Read from YAML by read_joint_map() (stages/joint_map_file.h).

}  // namespace skelpipe
