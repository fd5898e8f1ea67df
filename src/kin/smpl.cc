#include "skelpipe/kin/smpl.h"

#include <cctype>
#include <optional>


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

}  // namespace skelpipe
