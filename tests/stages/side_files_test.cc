// Side files of a stage (stages/side_files.h): where templates put them, and what is written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "skelpipe/stages/side_files.h"

#include "support/temp_dir.h"

namespace skelpipe {
namespace {

using skelpipe::testing::TempDir;
namespace fs = std::filesystem;

SideFiles files_of(const fs::path& output) {
  // Input clips/walk.glb, the pipeline file in pipe/, the glTF output as the run names it.
  return SideFiles("clips/walk.glb", "clips", "pipe", {}, {}, output);
}

TEST(SideFiles, ARelativeTemplateResolvesAgainstThePipelineFolder) {
  SideFiles f = files_of("out/walk.glb");
  auto p = f.plan("../pages/{stem}.html", {}, "page");
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(*p, fs::path("pages/walk.html"));
}

TEST(SideFiles, OutputDirIsTheOutputsFolderAsTheRunNamesIt) {
  // Not below the pipeline's folder: "{output_dir}" is already relative to the working folder.
  SideFiles f = files_of("clean/v2/walk.glb");
  auto p = f.plan("{output_dir}/{stem}_{animation}.npz", std::vector<TemplateValue>{{"animation", "run"}}, "export");
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(*p, fs::path("clean/v2/walk_run.npz"));
  SideFiles here = files_of("walk.glb");  // an output in the working folder itself
  auto q = here.plan("{output_dir}/{stem}.html", {}, "page");
  ASSERT_TRUE(q) << q.error().message();
  EXPECT_EQ(*q, fs::path("walk.html"));
  SideFiles absolute = files_of("/srv/out/walk.glb");
  EXPECT_EQ(*absolute.plan("{output_dir}/{stem}.html", {}, "page"), fs::path("/srv/out/walk.html"));
}

TEST(SideFiles, OutputDirWithoutAnOutputIsAnErrorNamingTheTemplate) {
  SideFiles f = files_of("");
  auto p = f.plan("{output_dir}/{stem}.html", {}, "page");
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message().find("\"{output_dir}/{stem}.html\""), std::string::npos) << p.error().message();
  EXPECT_NE(p.error().message().find("no glTF output"), std::string::npos) << p.error().message();
}

TEST(SideFiles, TheTemplateCheckTakesOutputDirOnlyAtTheStart) {
  EXPECT_TRUE(check_side_file_template("{output_dir}/{stem}.html"));
  constexpr std::string_view kKeys[] = {"animation"};
  EXPECT_TRUE(check_side_file_template("{output_dir}/{stem}_{animation}.npz", kKeys));
  Status inside = check_side_file_template("pages/{output_dir}/{stem}.html");
  ASSERT_FALSE(inside);
  EXPECT_NE(inside.error().message().find("must begin the template"), std::string::npos) << inside.error().message();
  Status unknown = check_side_file_template("{outdir}/{stem}.html");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message().find("{output_dir}"), std::string::npos) << unknown.error().message();
}

TEST(SideFiles, ASheetBesideAPlannedPageGoesInThePagesFolder) {
  SideFiles f = files_of("out/walk.glb");
  auto page = f.plan("../pages/{stem}.html", {}, "page");
  ASSERT_TRUE(page);
  EXPECT_EQ(f.plan_beside(*page, "walk_run.png", "sheet"), fs::path("pages/walk_run.png"));
  ASSERT_EQ(f.planned().size(), 2u);
  EXPECT_EQ(f.planned()[1].role, "sheet");
}

TEST(SideFiles, WrittenFilesAreListedInTheReport) {
  TempDir dir;
  SideFiles f("in.glb", "", dir.path(), {}, {}, dir / "out.glb");
  auto a = f.plan("{output_dir}/sub/a.txt", {}, "a");
  auto b = f.plan("b.txt", {}, "b");
  ASSERT_TRUE(a && b);
  f.add(*a, "alpha");
  f.add(*b, "beta");
  StageReport report;
  ASSERT_TRUE(f.write(report));
  EXPECT_EQ(report.files, (std::vector<fs::path>{dir / "sub" / "a.txt", dir / "b.txt"}));
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"b.txt", "sub", "sub/a.txt"}));
  std::ifstream in(dir / "sub" / "a.txt");
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "alpha");
}

}  // namespace
}  // namespace skelpipe
