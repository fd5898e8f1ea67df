// Input expansion, glob matching, output templates and shards (include/skelpipe/pipeline/inputs.h).
#include "skelpipe/pipeline/inputs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "support/temp_dir.h"

namespace skelpipe {
namespace {

namespace fs = std::filesystem;

using skelpipe::testing::TempDir;

// clips/a.glb clips/b.gltf clips/notes.txt clips/walk/c.glb clips/walk/deep/d.GLB
// clips/walk/deep/e.glb other/f.glb top.glb
class InputTree : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* f : {"clips/a.glb", "clips/b.gltf", "clips/notes.txt", "clips/walk/c.glb",
                          "clips/walk/deep/d.GLB", "clips/walk/deep/e.glb", "other/f.glb", "top.glb",
                          "empty/readme.txt"})
      dir.touch(f);
  }
  std::vector<InputFile> expand_with_bases(std::vector<std::string> entries) const {
    auto r = expand_inputs(entries, dir.path());
    if (!r) {
      ADD_FAILURE() << r.error().message();
      return {};
    }
    return *r;
  }
  std::vector<fs::path> expand(std::vector<std::string> entries) const {
    return input_paths(expand_with_bases(std::move(entries)));
  }
  // The base each input was found under, relative to the tree ("." for the tree itself).
  std::map<std::string, std::string> bases(std::vector<std::string> entries) const {
    std::map<std::string, std::string> out;
    for (const InputFile& f : expand_with_bases(std::move(entries)))
      out[f.path.lexically_relative(dir.path()).generic_string()] = f.base.lexically_relative(dir.path()).generic_string();
    return out;
  }
  std::string error_of(std::vector<std::string> entries) const {
    auto r = expand_inputs(entries, dir.path());
    return r ? std::string("(no error)") : r.error().message();
  }
  fs::path at(const std::string& relative) const { return (dir.path() / relative).lexically_normal(); }
  TempDir dir;
};

TEST(GlobMatch, StarMatchesWithinOneComponent) {
  EXPECT_TRUE(glob_match("*.glb", "a.glb"));
  EXPECT_TRUE(glob_match("*.glb", ".glb"));
  EXPECT_TRUE(glob_match("clip_*.glb", "clip_001.glb"));
  EXPECT_TRUE(glob_match("a*b*c", "aXXbYYc"));
  EXPECT_TRUE(glob_match("a*b*c", "abc"));
  EXPECT_FALSE(glob_match("*.glb", "a.gltf"));
  EXPECT_FALSE(glob_match("*.glb", "d/a.glb"));
  EXPECT_FALSE(glob_match("clips/*.glb", "clips/walk/a.glb"));
  EXPECT_TRUE(glob_match("clips/*/a.glb", "clips/walk/a.glb"));
  EXPECT_FALSE(glob_match("a*b*c", "aXXbYY"));
}

TEST(GlobMatch, QuestionMarkMatchesExactlyOneCharacter) {
  EXPECT_TRUE(glob_match("clip_?.glb", "clip_1.glb"));
  EXPECT_FALSE(glob_match("clip_?.glb", "clip_12.glb"));
  EXPECT_FALSE(glob_match("clip_?.glb", "clip_.glb"));
  EXPECT_FALSE(glob_match("a?b", "a/b"));
}

TEST(GlobMatch, DoubleStarAtTheStartMatchesAnyDepthIncludingNone) {
  EXPECT_TRUE(glob_match("**/*.glb", "a.glb"));
  EXPECT_TRUE(glob_match("**/*.glb", "x/a.glb"));
  EXPECT_TRUE(glob_match("**/*.glb", "x/y/z/a.glb"));
  EXPECT_FALSE(glob_match("**/*.glb", "x/y/a.gltf"));
}

TEST(GlobMatch, DoubleStarInTheMiddleMatchesAnyDepthIncludingNone) {
  EXPECT_TRUE(glob_match("clips/**/a.glb", "clips/a.glb"));
  EXPECT_TRUE(glob_match("clips/**/a.glb", "clips/x/a.glb"));
  EXPECT_TRUE(glob_match("clips/**/a.glb", "clips/x/y/a.glb"));
  EXPECT_FALSE(glob_match("clips/**/a.glb", "other/x/a.glb"));
  EXPECT_FALSE(glob_match("clips/**/a.glb", "clips/x/b.glb"));
  EXPECT_TRUE(glob_match("/data/clips/**/*.glb", "/data/clips/w/d/e.glb"));
}

TEST(GlobMatch, DoubleStarAtTheEndMatchesEverythingBelow) {
  EXPECT_TRUE(glob_match("clips/**", "clips/a.glb"));
  EXPECT_TRUE(glob_match("clips/**", "clips/x/y/a.txt"));
  EXPECT_FALSE(glob_match("clips/**", "other/a.glb"));
}

TEST(GlobMatch, CharacterClassesMatchRangesAndSets) {
  EXPECT_TRUE(glob_match("clip_[a-c].glb", "clip_a.glb"));
  EXPECT_TRUE(glob_match("clip_[a-c].glb", "clip_b.glb"));
  EXPECT_TRUE(glob_match("clip_[a-c].glb", "clip_c.glb"));
  EXPECT_FALSE(glob_match("clip_[a-c].glb", "clip_d.glb"));
  EXPECT_FALSE(glob_match("clip_[a-c].glb", "clip_ab.glb"));
  EXPECT_TRUE(glob_match("clip_[xyz].glb", "clip_y.glb"));
  EXPECT_FALSE(glob_match("clip_[xyz].glb", "clip_w.glb"));
  EXPECT_TRUE(glob_match("clip_[0-9][0-9].glb", "clip_42.glb"));
}

TEST(GlobMatch, NegatedClassesMatchEverythingElse) {
  EXPECT_TRUE(glob_match("clip_[!x].glb", "clip_a.glb"));
  EXPECT_FALSE(glob_match("clip_[!x].glb", "clip_x.glb"));
  EXPECT_FALSE(glob_match("clip_[!a-c].glb", "clip_b.glb"));
  EXPECT_TRUE(glob_match("clip_[!a-c].glb", "clip_d.glb"));
}

TEST(GlobMatch, ClassesCombineWithStars) {
  EXPECT_TRUE(glob_match("*_[a-c]*.glb", "walk_b02.glb"));
  EXPECT_FALSE(glob_match("*_[a-c]*.glb", "walk_d02.glb"));
}

TEST(GlobMatch, PlainPathsMatchOnlyThemselves) {
  EXPECT_TRUE(glob_match("clips/a.glb", "clips/a.glb"));
  EXPECT_FALSE(glob_match("clips/a.glb", "clips/a.glbx"));
  EXPECT_FALSE(glob_match("clips/a.glb", "clips/a"));
}

TEST_F(InputTree, ExpandsAFolderToEveryGltfBelowItSorted) {
  EXPECT_EQ(expand({"clips"}), (std::vector<fs::path>{at("clips/a.glb"), at("clips/b.gltf"),
                                                      at("clips/walk/c.glb"), at("clips/walk/deep/d.GLB"),
                                                      at("clips/walk/deep/e.glb")}));
}

TEST_F(InputTree, ExpandsAFile) { EXPECT_EQ(expand({"top.glb"}), (std::vector<fs::path>{at("top.glb")})); }

// A pipeline in the working directory names its inputs bare: their base is ".", which an output
// template can resolve ({dir} is "."), not the empty path (std::filesystem::absolute throws on it).
TEST_F(InputTree, ABareNameInTheWorkingDirectoryHasTheBaseDot) {
  const fs::path cwd = fs::current_path();
  fs::current_path(dir.path());
  auto r = expand_inputs(std::vector<std::string>{"top.glb"}, ".");
  fs::current_path(cwd);
  ASSERT_TRUE(r) << r.error().message();
  ASSERT_EQ(r->size(), 1u);
  EXPECT_EQ((*r)[0].path, fs::path("top.glb"));
  EXPECT_EQ((*r)[0].base, fs::path("."));
  auto out = output_path("out/{dir}/{stem}.gltf", fs::absolute(dir.path() / (*r)[0].path),
                         fs::absolute(dir.path() / (*r)[0].base));
  ASSERT_TRUE(out) << out.error().message();
  EXPECT_EQ(out->lexically_normal(), fs::path("out/top.gltf"));
}

TEST_F(InputTree, ExpandsAnAbsoluteFile) {
  EXPECT_EQ(expand({at("other/f.glb").string()}), (std::vector<fs::path>{at("other/f.glb")}));
}

TEST_F(InputTree, ExpandsAGlobWithinOneFolder) {
  EXPECT_EQ(expand({"clips/*.glb"}), (std::vector<fs::path>{at("clips/a.glb")}));
}

TEST_F(InputTree, ExpandsARecursiveGlob) {
  EXPECT_EQ(expand({"clips/**/*.glb"}), (std::vector<fs::path>{at("clips/a.glb"), at("clips/walk/c.glb"),
                                                              at("clips/walk/deep/e.glb")}));
}

TEST_F(InputTree, ExpandsAGlobInAFolderComponent) {
  EXPECT_EQ(expand({"*/f.glb"}), (std::vector<fs::path>{at("other/f.glb")}));
}

TEST_F(InputTree, ExpandsAStarGlobInTheBaseFolderOnly) {
  EXPECT_EQ(expand({"*.glb"}), (std::vector<fs::path>{at("top.glb")}));
}

TEST_F(InputTree, TakesAnExistingFileLiterallyEvenIfItsNameLooksLikeAGlob) {
  // "take [2].glb" exists; as a glob, "[2]" would only match "take 2.glb".
  dir.touch("clips/take [2].glb");
  dir.touch("clips/odd[name.gltf");
  EXPECT_EQ(expand({"clips/take [2].glb"}), (std::vector<fs::path>{at("clips/take [2].glb")}));
  EXPECT_EQ(expand({"clips/odd[name.gltf"}), (std::vector<fs::path>{at("clips/odd[name.gltf")}));
}

TEST_F(InputTree, SortsAndDeduplicatesAcrossEntries) {
  auto got = expand({"top.glb", "clips/**/*.glb", "clips/a.glb", "clips", "./top.glb", "clips/../top.glb"});
  std::vector<fs::path> want = {at("clips/a.glb"), at("clips/b.gltf"), at("clips/walk/c.glb"),
                                at("clips/walk/deep/d.GLB"), at("clips/walk/deep/e.glb"), at("top.glb")};
  EXPECT_EQ(got, want);
  EXPECT_TRUE(std::is_sorted(got.begin(), got.end()));
}

TEST_F(InputTree, GivesTheSameListWhateverTheEntryOrder) {
  EXPECT_EQ(expand({"other", "clips", "top.glb"}), expand({"top.glb", "clips", "other"}));
}

TEST_F(InputTree, RejectsAMissingFileNamingTheEntry) {
  std::vector<std::string> entries = {"clips", "clips/nope.glb"};
  auto r = expand_inputs(entries, dir.path());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("\"clips/nope.glb\""), std::string::npos) << r.error().message();
}

TEST_F(InputTree, RejectsAGlobMatchingNothingNamingTheEntry) {
  std::vector<std::string> entries = {"clips/**/*.fbx"};
  auto r = expand_inputs(entries, dir.path());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("\"clips/**/*.fbx\""), std::string::npos) << r.error().message();
}

TEST_F(InputTree, RejectsAGlobUnderAMissingFolderNamingTheEntry) {
  std::vector<std::string> entries = {"nowhere/**/*.glb"};
  auto r = expand_inputs(entries, dir.path());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("\"nowhere/**/*.glb\""), std::string::npos) << r.error().message();
}

TEST_F(InputTree, RejectsAFolderWithoutGltfFilesNamingTheEntry) {
  std::vector<std::string> entries = {"empty"};
  auto r = expand_inputs(entries, dir.path());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("\"empty\""), std::string::npos) << r.error().message();
}

TEST_F(InputTree, RejectsTheFirstBadEntryEvenAfterGoodOnes) {
  std::vector<std::string> entries = {"top.glb", "clips/*.fbx", "other"};
  auto r = expand_inputs(entries, dir.path());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("clips/*.fbx"), std::string::npos) << r.error().message();
}

TEST_F(InputTree, OverlappingEntriesAreListedOnceAndAreNoError) {
  // Each entry finds its files even when another entry found them first (issue 10: a folder and
  // a glob of it, or a file and its folder, gave a false "no file matches").
  const std::vector<fs::path> glb_and_gltf = {at("clips/a.glb"), at("clips/b.gltf")};
  EXPECT_EQ(expand({"clips/*.glb", "clips/*.gltf", "clips/*"}), glb_and_gltf);
  EXPECT_EQ(expand({"clips/a.glb", "clips/*.glb"}), (std::vector<fs::path>{at("clips/a.glb")}));
  EXPECT_EQ(expand({"clips/walk/c.glb", "clips/walk"}), (std::vector<fs::path>{at("clips/walk/c.glb"),
                                                                                at("clips/walk/deep/d.GLB"),
                                                                                at("clips/walk/deep/e.glb")}));
  EXPECT_EQ(expand({"clips", "clips/**/*.glb"}).size(), 5u);
}

TEST_F(InputTree, ListsOneFileReachedThroughASymlinkOnce) {
  fs::create_directory_symlink(dir.path() / "other", dir.path() / "alias");
  EXPECT_EQ(expand({"other", "alias/f.glb"}).size(), 1u);
  EXPECT_EQ(expand({"other", "alias"}), expand({"alias", "other"})) << "whichever comes first";
}

TEST_F(InputTree, FoldersAndGlobsTakeOnlyGltfAndGlbFiles) {
  // clips/notes.txt is in the folder and matches the globs; it is no input.
  EXPECT_EQ(expand({"clips/*"}), (std::vector<fs::path>{at("clips/a.glb"), at("clips/b.gltf")}));
  EXPECT_EQ(expand({"clips/**"}), (std::vector<fs::path>{at("clips/a.glb"), at("clips/b.gltf"),
                                                         at("clips/walk/c.glb"), at("clips/walk/deep/d.GLB"),
                                                         at("clips/walk/deep/e.glb")}));
  EXPECT_EQ(expand({"*"}), (std::vector<fs::path>{at("top.glb")}));
}

TEST_F(InputTree, AGlobFindingOnlyOtherFilesIsAnErrorNamingIt) {
  const std::string e = error_of({"clips/*.txt"});
  EXPECT_NE(e.find("\"clips/*.txt\""), std::string::npos) << e;
  EXPECT_NE(e.find("no .gltf or .glb file"), std::string::npos) << e;
  EXPECT_NE(error_of({"empty/*"}).find("\"empty/*\""), std::string::npos);
}

TEST_F(InputTree, TakesAFileNamedAsSuchWhateverItsExtension) {
  EXPECT_EQ(expand({"clips/notes.txt"}), (std::vector<fs::path>{at("clips/notes.txt")}));
}

TEST_F(InputTree, GivesEachInputTheFolderOrGlobPrefixItWasFoundUnder) {
  EXPECT_EQ(bases({"clips"}), (std::map<std::string, std::string>{
                                  {"clips/a.glb", "clips"}, {"clips/b.gltf", "clips"}, {"clips/walk/c.glb", "clips"},
                                  {"clips/walk/deep/d.GLB", "clips"}, {"clips/walk/deep/e.glb", "clips"}}));
  EXPECT_EQ(bases({"clips/walk/**/*.glb"}),
            (std::map<std::string, std::string>{{"clips/walk/c.glb", "clips/walk"},
                                                {"clips/walk/deep/e.glb", "clips/walk"}}));
  EXPECT_EQ(bases({"clips/walk/deep/e.glb"}),
            (std::map<std::string, std::string>{{"clips/walk/deep/e.glb", "clips/walk/deep"}}));
  EXPECT_EQ(bases({"*/f.glb"}), (std::map<std::string, std::string>{{"other/f.glb", "."}}));
}

TEST_F(InputTree, AFileFoundTwiceKeepsTheOutermostBaseWhateverTheOrder) {
  for (const auto& entries : {std::vector<std::string>{"clips/walk", "clips"},
                              std::vector<std::string>{"clips", "clips/walk"},
                              std::vector<std::string>{"clips/walk/deep/e.glb", "clips/**/*.glb"}})
    EXPECT_EQ(bases(entries).at("clips/walk/deep/e.glb"), "clips") << entries[0];
}

TEST(OutputPath, FillsEveryPlaceholder) {
  const fs::path input = "/data/clips/walk.fast.glb";
  EXPECT_EQ(*output_path("out/{stem}_30fps.glb", input, "/data"), fs::path("out/walk.fast_30fps.glb"));
  EXPECT_EQ(*output_path("out/{name}.gltf", input, "/data"), fs::path("out/walk.fast.glb.gltf"));
  EXPECT_EQ(*output_path("out/{stem}.{ext}.glb", input, "/data"), fs::path("out/walk.fast.glb.glb"));
  EXPECT_EQ(*output_path("out/{stem}.{ext}", input, "/data"), fs::path("out/walk.fast.glb"));
  EXPECT_EQ(*output_path("out/{dir}/{stem}.gltf", input, "/data"), fs::path("out/clips/walk.fast.gltf"));
  EXPECT_EQ(*output_path("out/{stem}-{stem}.glb", input, "/data"), fs::path("out/walk.fast-walk.fast.glb"));
}

TEST(OutputPath, DirIsTheInputsFolderBelowItsBaseSoATreeIsMirrored) {
  EXPECT_EQ(*output_path("out/{dir}/{stem}.glb", "/data/clips/walk/deep/x.gltf", "/data/clips"),
            fs::path("out/walk/deep/x.glb"));
  EXPECT_EQ(output_path("out/{dir}/{stem}.glb", "/data/clips/x.gltf", "/data/clips")->lexically_normal(),
            fs::path("out/x.glb"));
  // Same stem in two folders: two outputs.
  EXPECT_NE(*output_path("out/{dir}/{stem}.glb", "/d/a/x.glb", "/d"), *output_path("out/{dir}/{stem}.glb", "/d/b/x.glb", "/d"));
  EXPECT_EQ(*output_path("{dir}/{stem}.glb", "clips/a/x.glb", "clips"), fs::path("a/x.glb"));
}

TEST(OutputPath, KeepsATemplateWithoutPlaceholders) {
  EXPECT_EQ(*output_path("out/all.glb", "a/b.glb", "a"), fs::path("out/all.glb"));
}

TEST(OutputPath, GivesAnEmptyExtensionForAFileWithoutOne) {
  EXPECT_EQ(*output_path("out/{stem}[{ext}].glb", "a/clip", "a"), fs::path("out/clip[].glb"));
}

TEST(OutputPath, RejectsAnUnknownPlaceholderNamingIt) {
  auto r = output_path("out/{stm}.glb", "a/b.glb", "a");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("{stm}"), std::string::npos) << r.error().message();
}

TEST(OutputPath, RejectsAnEmptyPlaceholder) { EXPECT_FALSE(output_path("out/{}.glb", "a/b.glb", "a")); }

TEST(OutputExtension, AcceptsGlbGltfAndTheInputsOwnExtension) {
  for (const char* ok : {"out/{stem}.glb", "out/{stem}.gltf", "out/{stem}.{ext}", "{dir}/x.glb"})
    EXPECT_TRUE(check_output_extension(ok, "`output`")) << ok;
  for (const char* bad : {"out/{stem}.fbx", "out/{stem}{ext}", "out/{stem}.{ext}.bak", "out/{stem}"}) {
    Status s = check_output_extension(bad, "`output`");
    ASSERT_FALSE(s) << bad;
    EXPECT_NE(s.error().message().find(bad), std::string::npos) << s.error().message();
  }
}

TEST(OutputPath, RejectsAnUnclosedBrace) {
  auto r = output_path("out/{stem.glb", "a/b.glb", "a");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("unclosed"), std::string::npos) << r.error().message();
}

std::vector<fs::path> numbered(int count) {
  std::vector<fs::path> out;
  for (int i = 0; i < count; ++i) out.push_back("clip_" + std::to_string(1000 + i) + ".glb");
  return out;
}

TEST(Shard, SlicesAreDisjointAndCoverTheListForManyCounts) {
  for (int size : {0, 1, 2, 7, 10, 200}) {
    const std::vector<fs::path> inputs = numbered(size);
    for (int n = 1; n <= 13; ++n) {
      std::multiset<fs::path> seen;
      for (int i = 0; i < n; ++i) {
        auto slice = shard(inputs, i, n);
        EXPECT_TRUE(std::is_sorted(slice.begin(), slice.end())) << size << " " << i << "/" << n;
        // Balanced: sizes differ by at most one.
        const std::size_t lo = inputs.size() / static_cast<std::size_t>(n);
        EXPECT_GE(slice.size(), lo) << size << " " << i << "/" << n;
        EXPECT_LE(slice.size(), lo + 1) << size << " " << i << "/" << n;
        seen.insert(slice.begin(), slice.end());
      }
      EXPECT_EQ(seen.size(), inputs.size()) << size << " files, " << n << " shards";
      EXPECT_EQ(std::set<fs::path>(seen.begin(), seen.end()).size(), inputs.size())
          << "a file in two slices: " << size << " files, " << n << " shards";
    }
  }
}

TEST(Shard, MoreShardsThanFilesLeavesTheLastOnesEmpty) {
  const std::vector<fs::path> inputs = numbered(3);
  EXPECT_EQ(shard(inputs, 0, 5), (std::vector<fs::path>{inputs[0]}));
  EXPECT_EQ(shard(inputs, 2, 5), (std::vector<fs::path>{inputs[2]}));
  EXPECT_TRUE(shard(inputs, 3, 5).empty());
  EXPECT_TRUE(shard(inputs, 4, 5).empty());
}

TEST(Shard, OneShardIsTheWholeList) {
  const std::vector<fs::path> inputs = numbered(9);
  EXPECT_EQ(shard(inputs, 0, 1), inputs);
}

TEST(Shard, IsDeterministic) {
  const std::vector<fs::path> inputs = numbered(50);
  EXPECT_EQ(shard(inputs, 2, 7), shard(inputs, 2, 7));
}

TEST(ParseShard, ReadsIndexAndCount) {
  auto s = parse_shard("2/5");
  ASSERT_TRUE(s) << s.error().message();
  EXPECT_EQ(s->index, 2);
  EXPECT_EQ(s->count, 5);
  auto first = parse_shard("0/1");
  ASSERT_TRUE(first);
  EXPECT_EQ(first->index, 0);
  EXPECT_EQ(first->count, 1);
}

TEST(ParseShard, RejectsMalformedOrOutOfRangeText) {
  for (const char* bad : {"", "3", "/3", "1/", "3/3", "4/3", "-1/3", "1/0", "0/0", "a/b", "1/3x",
                          "1 /3", "1/3/5", "1.5/3"}) {
    auto s = parse_shard(bad);
    EXPECT_FALSE(s) << "\"" << bad << "\"";
    if (!s) {
      EXPECT_NE(s.error().message().find("--shard"), std::string::npos) << s.error().message();
    }
  }
}

}  // namespace
}  // namespace skelpipe
