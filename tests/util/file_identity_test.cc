// File identity (include/skelpipe/util/file_identity.h): `..`, symlinks and hard links name the
// same file; a file not yet written is named by its resolved path; the clash check names both.
#include "skelpipe/util/file_identity.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "support/temp_dir.h"

namespace skelpipe {
namespace {

namespace fs = std::filesystem;
using skelpipe::testing::TempDir;

TEST(FileIdentity, DotDotSymlinkAndHardLinkAreTheSameFile) {
  TempDir dir;
  const fs::path file = dir.touch("a/in.bin");
  fs::create_symlink(file, dir / "link.bin");
  fs::create_hard_link(file, dir / "hard.bin");
  fs::create_directory_symlink(dir / "a", dir / "alink");
  EXPECT_TRUE(same_file(file, dir / "a" / ".." / "a" / "in.bin"));
  EXPECT_TRUE(same_file(file, dir / "link.bin"));
  EXPECT_TRUE(same_file(file, dir / "hard.bin"));
  EXPECT_TRUE(same_file(file, dir / "alink" / "in.bin"));
}

TEST(FileIdentity, DifferentFilesDiffer) {
  TempDir dir;
  EXPECT_FALSE(same_file(dir.touch("a.bin"), dir.touch("b.bin")));
  EXPECT_FALSE(same_file(dir / "a.bin", dir / "missing.bin"));
}

TEST(FileIdentity, AFileNotYetWrittenIsNamedByItsResolvedPath) {
  TempDir dir;
  fs::create_directories(dir / "real");
  fs::create_directory_symlink(dir / "real", dir / "alias");
  EXPECT_TRUE(same_file(dir / "real" / "new.gltf", dir / "alias" / "x" / ".." / "new.gltf"));
  EXPECT_FALSE(same_file(dir / "real" / "new.gltf", dir / "real" / "other.gltf"));
}

TEST(FindWriteClash, NamesTheWriteAndTheFileItWouldReplace) {
  TempDir dir;
  const fs::path bin = dir.touch("in.bin");
  fs::create_hard_link(bin, dir / "out.bin");
  const std::vector<NamedFile> reads = {{dir / "in.gltf", "input in.gltf"}, {bin, "buffers[0] of input in.gltf"}};
  const std::vector<NamedFile> writes = {{dir / "out.gltf", "output out.gltf"},
                                         {dir / "out.bin", "the .bin of output out.gltf"}};
  auto clash = find_write_clash(reads, writes);
  ASSERT_TRUE(clash);
  EXPECT_EQ(*clash, (dir / "out.bin").string() + " (the .bin of output out.gltf) would replace " + bin.string() +
                        " (buffers[0] of input in.gltf); skelpipe never replaces a file it reads");
}

TEST(FindWriteClash, RefusesTwoWritesOfOneFile) {
  TempDir dir;
  const std::vector<NamedFile> writes = {{dir / "a.gltf", "output a.gltf"},
                                         {dir / "x" / ".." / "a.gltf", "run report --report"}};
  auto clash = find_write_clash({}, writes);
  ASSERT_TRUE(clash);
  EXPECT_NE(clash->find("which the same run writes"), std::string::npos) << *clash;
  EXPECT_NE(clash->find("run report"), std::string::npos) << *clash;
}

TEST(FindWriteClash, AcceptsDisjointFiles) {
  TempDir dir;
  const std::vector<NamedFile> reads = {{dir.touch("in.gltf"), "input"}};
  const std::vector<NamedFile> writes = {{dir / "out.gltf", "output"}, {dir / "out.bin", ".bin"}};
  EXPECT_FALSE(find_write_clash(reads, writes));
}

}  // namespace
}  // namespace skelpipe
