// The files of an asset and of a write (include/skelpipe/io/asset_files.h): an input's parts from
// its JSON alone, the files a write creates, the sidecar rule, and check_write's refusals.
#include "skelpipe/io/asset_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "skelpipe/io/gltf_writer.h"

#include "support/file_bytes.h"
#include "support/temp_dir.h"

namespace skelpipe::io {
namespace {

namespace fs = std::filesystem;
using skelpipe::testing::TempDir;

const fs::path kFixtures = SKELPIPE_FIXTURES_DIR;
const fs::path kCorpus = SKELPIPE_CORPUS_DIR;

std::vector<std::string> paths_of(const std::vector<NamedFile>& files) {
  std::vector<std::string> out;
  for (const NamedFile& f : files) out.push_back(f.path.string());
  return out;
}

// A copy of corpus/SimpleMorph (two external buffers) in `dir`.
fs::path simple_morph(const TempDir& dir) {
  fs::copy(kCorpus / "SimpleMorph", dir / "sm");
  fs::permissions(dir / "sm", fs::perms::owner_all, fs::perm_options::add);  // the corpus is read-only
  return dir / "sm" / "SimpleMorph.gltf";
}

TEST(ReferencedFiles, ListsTheMainFileAndEveryExternalBuffer) {
  TempDir dir;
  const fs::path in = simple_morph(dir);
  auto files = referenced_files(in);
  ASSERT_TRUE(files) << files.error().message();
  EXPECT_EQ(paths_of(*files), (std::vector<std::string>{in.string(), (dir / "sm" / "simpleMorphGeometry.bin").string(),
                                                         (dir / "sm" / "simpleMorphAnimation.bin").string()}));
  EXPECT_EQ((*files)[2].role, "buffers[1] of input " + in.string());
}

TEST(ReferencedFiles, AgreesWithTheFilesOfTheReadAsset) {
  for (const fs::path& in : {kCorpus / "MorphStressTest" / "MorphStressTest.gltf", kFixtures / "two_bone_arm.gltf"}) {
    SCOPED_TRACE(in);
    auto asset = read_gltf(in);
    ASSERT_TRUE(asset) << asset.error().message();
    auto files = referenced_files(in);
    ASSERT_TRUE(files);
    EXPECT_EQ(paths_of(*files), paths_of(asset_files(*asset)));
  }
}

TEST(ReferencedFiles, ReadsTheJsonChunkOfAGlb) {
  TempDir dir;
  auto asset = read_gltf(kFixtures / "two_bone_arm.gltf");
  ASSERT_TRUE(asset);
  ASSERT_TRUE(write_gltf(*asset, dir / "arm.glb"));
  auto files = referenced_files(dir / "arm.glb");
  ASSERT_TRUE(files) << files.error().message();
  EXPECT_EQ(paths_of(*files), (std::vector<std::string>{(dir / "arm.glb").string()}));
}

TEST(ReferencedFiles, FailsOnAFileThatIsNotGltfJson) {
  TempDir dir;
  EXPECT_FALSE(referenced_files(dir.touch("x.gltf")));
  EXPECT_FALSE(referenced_files(dir / "missing.gltf"));
}

TEST(OutputFiles, AreTheMainFileItsBinAndOneCopyPerImageFile) {
  auto asset = read_gltf(kCorpus / "MorphStressTest" / "MorphStressTest.gltf");
  ASSERT_TRUE(asset);
  EXPECT_EQ(paths_of(output_files(*asset, "out/s.gltf")),
            (std::vector<std::string>{"out/s.gltf", "out/s.bin", "out/s.image0.png", "out/s.image1.png",
                                      "out/s.image2.png"}));
  EXPECT_EQ(paths_of(output_files(*asset, "out/s.glb")), (std::vector<std::string>{"out/s.glb"}));
  EXPECT_EQ(paths_of(planned_output_files(kCorpus / "MorphStressTest" / "MorphStressTest.gltf", "out/s.gltf")),
            paths_of(output_files(*asset, "out/s.gltf")));
}

TEST(CheckWrite, RefusesTheIssuesReproAndNamesBothFiles) {
  TempDir dir;
  const fs::path in = simple_morph(dir);
  auto asset = read_gltf(in);
  ASSERT_TRUE(asset);
  Status s = check_write(*asset, dir / "sm" / "simpleMorphAnimation.gltf");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message(),
            (dir / "sm" / "simpleMorphAnimation.bin").string() + " (the .bin of output " +
                (dir / "sm" / "simpleMorphAnimation.gltf").string() + ") would replace " +
                (dir / "sm" / "simpleMorphAnimation.bin").string() + " (buffers[1] of input " + in.string() +
                "); skelpipe never replaces a file it reads");
}

TEST(CheckWrite, RefusesAnUnclaimedSidecarAndAcceptsAPreviousOutputsOwn) {
  TempDir dir;
  auto asset = read_gltf(kFixtures / "two_bone_arm.gltf");
  ASSERT_TRUE(asset);
  dir.touch("mine.bin");
  Status s = check_write(*asset, dir / "mine.gltf");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message().find("is not a part of a previous"), std::string::npos) << s.error().message();
  ASSERT_TRUE(write_gltf(*asset, dir / "out.gltf"));
  EXPECT_TRUE(check_write(*asset, dir / "out.gltf")) << "out.bin belongs to the previous out.gltf";
  EXPECT_TRUE(check_sidecars(output_files(*asset, dir / "mine.gltf"), true)) << "overwrite: true";
}

}  // namespace
}  // namespace skelpipe::io
