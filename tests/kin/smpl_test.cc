#include "skelpipe/kin/smpl.h"
#include "skelpipe/stages/joint_map_file.h"

#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/temp_dir.h"

namespace skelpipe {
namespace {

// The body models' kintree_table parents, as published with SMPL-H and SMPL-X (and printed in
// ../shared/DEPENDENCIES.md for SMPL): written out here, not derived from the code's rule.
const std::vector<int> kSmplParents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
const std::vector<int> kSmplhParents = {-1, 0,  0,  0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  9,  9,  12, 13, 14,
                                        16, 17, 18, 19, 20, 22, 23, 20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34,
                                        35, 21, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50};
const std::vector<int> kSmplxParents = {-1, 0,  0,  0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  9,  9,  12, 13, 14, 16,
                                        17, 18, 19, 15, 15, 15, 20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 20,
                                        37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53};

TEST(SmplJointTable, HasTheBodyModelsJointCountsAndParents) {
  EXPECT_EQ(smpl_joint_table(SmplLayout::smpl).parents, kSmplParents);
  EXPECT_EQ(smpl_joint_table(SmplLayout::smplh).parents, kSmplhParents);
  EXPECT_EQ(smpl_joint_table(SmplLayout::smplx).parents, kSmplxParents);
  EXPECT_EQ(smpl_joint_table(SmplLayout::smpl).size(), 24u);
  EXPECT_EQ(smpl_joint_table(SmplLayout::smplh).size(), 52u);
  EXPECT_EQ(smpl_joint_table(SmplLayout::smplx).size(), 55u);
  EXPECT_EQ(smpl_joint_table(SmplLayout::smplx).name, "SMPL-X");
}

TEST(SmplJointTable, NamesAreTheSmplxPackagesSpelling) {
  const auto& smpl = smpl_joint_table(SmplLayout::smpl).joints;
  const auto& h = smpl_joint_table(SmplLayout::smplh).joints;
  const auto& x = smpl_joint_table(SmplLayout::smplx).joints;
  EXPECT_EQ(smpl[0], "pelvis");
  EXPECT_EQ(smpl[9], "spine3");
  EXPECT_EQ(smpl[13], "left_collar");
  EXPECT_EQ(smpl[21], "right_wrist");
  EXPECT_EQ(smpl[22], "left_hand");
  EXPECT_EQ(smpl[23], "right_hand");
  for (std::size_t j = 0; j < 22; ++j) {
    EXPECT_EQ(h[j], smpl[j]) << j;
    EXPECT_EQ(x[j], smpl[j]) << j;
  }
  // Fingers: index, middle, pinky, ring, thumb; 1 at the wrist.
  EXPECT_EQ(h[22], "left_index1");
  EXPECT_EQ(h[25], "left_middle1");
  EXPECT_EQ(h[28], "left_pinky1");
  EXPECT_EQ(h[31], "left_ring1");
  EXPECT_EQ(h[36], "left_thumb3");
  EXPECT_EQ(h[37], "right_index1");
  EXPECT_EQ(h[51], "right_thumb3");
  EXPECT_EQ(x[22], "jaw");
  EXPECT_EQ(x[23], "left_eye_smplhf");
  EXPECT_EQ(x[24], "right_eye_smplhf");
  EXPECT_EQ(x[25], "left_index1");
  EXPECT_EQ(x[54], "right_thumb3");
}

TEST(JointNames, MatchIgnoringCaseAndSeparators) {
  EXPECT_TRUE(same_joint_name("Left_Hip", "left-hip"));
  EXPECT_TRUE(same_joint_name("left-hip", "lefthip"));
  EXPECT_TRUE(same_joint_name("LEFT HIP", "left.hip"));
  EXPECT_FALSE(same_joint_name("left_hip", "right_hip"));
  EXPECT_FALSE(same_joint_name("spine1", "spine"));
  EXPECT_EQ(joint_name_key("Left_Eye_SMPLHF"), "lefteyesmplhf");
}

std::filesystem::path write_file(const testing::TempDir& dir, const std::string& name, const std::string& text) {
  std::filesystem::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

TEST(JointMap, ReadsNamesAndNodeIndicesInFileOrder) {
  testing::TempDir dir;
  auto map = read_joint_map(write_file(dir, "map.yaml", "pelvis: Hips\nleft_hip: 7\nspine1: '12'\n"));
  ASSERT_TRUE(map) << map.error().message();
  ASSERT_EQ(map->entries.size(), 3u);
  EXPECT_EQ(map->entries[0].file_joint, "pelvis");
  EXPECT_EQ(map->entries[0].rig_joint, "Hips");
  EXPECT_EQ(map->entries[0].rig_node, -1);
  EXPECT_EQ(map->entries[1].rig_node, 7);
  EXPECT_EQ(map->entries[1].rig_joint, "");
  EXPECT_EQ(map->entries[2].rig_joint, "12");  // quoted: a name
  EXPECT_EQ(map->entries[2].rig_node, -1);
  EXPECT_NE(map->entries[1].where.find("map.yaml:2:1"), std::string::npos) << map->entries[1].where;
}

TEST(JointMap, RefusesAJointMappedTwiceAndTwoJointsOntoOne) {
  struct Case {
    const char* text;
    const char* position;
    const char* says;
  };
  const Case cases[] = {
      {"pelvis: Hips\nLeft_Hip: LeftUpLeg\nleft-hip: X\n", "map.yaml:3:1", "mapped twice"},  // two spellings
      {"pelvis: Hips\nspine1: hips\n", "map.yaml:2:1", "both map onto"},
      {"pelvis: 3\nspine1: 3\n", "map.yaml:2:1", "both map onto"},
  };
  testing::TempDir dir;
  for (const Case& c : cases) {
    auto map = read_joint_map(write_file(dir, "map.yaml", c.text));
    ASSERT_FALSE(map) << c.text;
    EXPECT_NE(map.error().message().find(c.position), std::string::npos) << map.error().message();
    EXPECT_NE(map.error().message().find(c.says), std::string::npos) << map.error().message();
  }
}

TEST(JointMap, RefusesWhatIsNotAMappingOfNames) {
  testing::TempDir dir;
  for (const char* text : {"- pelvis\n- Hips\n", "pelvis: [Hips]\n", "pelvis: {a: b}\n", "pelvis: ]\n"}) {
    auto map = read_joint_map(write_file(dir, "bad.yaml", text));
    ASSERT_FALSE(map) << text;
    EXPECT_NE(map.error().message().find("bad.yaml:1:"), std::string::npos) << map.error().message();
  }
  auto missing = read_joint_map(dir / "missing.yaml");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message().find("missing.yaml"), std::string::npos);
}

}  // namespace
}  // namespace skelpipe
