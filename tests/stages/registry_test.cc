// The stage registry and the built-in stages load, passthrough and write, run on a fixture.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <random>
#include <set>
#include <string>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/stages/stage.h"

#include "support/temp_dir.h"

namespace skelpipe {
namespace {

const std::filesystem::path kFixtures = SKELPIPE_FIXTURES_DIR;

// A fresh folder under the system's temporary directory, removed at the end of the test.
using skelpipe::testing::TempDir;

StageRegistry builtin() {
  StageRegistry r;
  register_builtin_stages(r);
  return r;
}

std::unique_ptr<Stage> make(const StageRegistry& registry, std::string_view name) {
  const StageInfo* info = registry.find(name);
  if (!info) {
    ADD_FAILURE() << "no stage " << name;
    return nullptr;
  }
  MapOptionSource none({}, "test");
  OptionReader in(&none, std::string(name));
  auto stage = info->make(in);
  if (!stage) {
    ADD_FAILURE() << stage.error().message();
    return nullptr;
  }
  return std::move(*stage);
}

std::size_t key_count(const Scene& scene) {
  std::size_t keys = 0;
  for (const Animation& a : scene.animations)
    for (const Sampler& s : a.samplers) keys += s.key_count();
  return keys;
}

TEST(StageRegistry, FindsWhatWasAdded) {
  StageRegistry r;
  r.add(passthrough_stage_info());
  ASSERT_NE(r.find("passthrough"), nullptr);
  EXPECT_EQ(r.find("passthrough")->name, "passthrough");
  EXPECT_EQ(r.find("load"), nullptr);
  EXPECT_EQ(r.names(), (std::vector<std::string>{"passthrough"}));
  EXPECT_EQ(r.all().size(), 1u);
}

TEST(StageRegistry, StartsEmpty) {
  StageRegistry r;
  EXPECT_TRUE(r.all().empty());
  EXPECT_TRUE(r.names().empty());
  EXPECT_EQ(r.find("load"), nullptr);
}

TEST(StageRegistry, BuiltinHoldsLoadPassthroughAndWrite) {
  StageRegistry r = builtin();
  for (const char* name : {"load", "passthrough", "write"}) EXPECT_NE(r.find(name), nullptr) << name;
}

TEST(StageRegistry, BuiltinNamesAreUniqueAndSnakeCase) {
  StageRegistry r = builtin();
  std::set<std::string> seen;
  for (const std::string& name : r.names()) {
    EXPECT_TRUE(seen.insert(name).second) << "twice: " << name;
    ASSERT_FALSE(name.empty());
    EXPECT_TRUE(std::islower(static_cast<unsigned char>(name[0]))) << name;
    for (char c : name)
      EXPECT_TRUE(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_')
          << name;
  }
}

TEST(StageRegistry, EveryBuiltinHasASummaryAndDescribesItsOptions) {
  const StageRegistry r = builtin();
  for (const StageInfo& info : r.all()) {
    EXPECT_FALSE(info.summary.empty()) << info.name;
    EXPECT_EQ(info.summary.find('\n'), std::string_view::npos) << info.name;
    OptionReader describe(nullptr, std::string(info.name));
    (void)info.make(describe);
    for (const OptionDescription& d : describe.declared()) {
      EXPECT_FALSE(d.name.empty()) << info.name;
      EXPECT_FALSE(d.doc.empty()) << info.name << "." << d.name;
    }
  }
}

TEST(StageRegistry, EveryBuiltinMakesAStageFromDefaults) {
  StageRegistry r = builtin();
  for (const StageInfo& info : r.all()) {
    MapOptionSource none({}, "test");
    OptionReader in(&none, std::string(info.name));
    auto stage = info.make(in);
    EXPECT_TRUE(stage) << info.name << ": " << (stage ? "" : stage.error().message());
  }
}

TEST(StageRegistry, BuiltinsWithoutOptionsRejectAnyOption) {
  const StageRegistry r = builtin();
  for (const char* name : {"load", "passthrough", "write"}) {
    const StageInfo* info = r.find(name);
    ASSERT_NE(info, nullptr);
    MapOptionSource given({{"level", "1"}}, "test.yaml:5:9");
    OptionReader in(&given, name);
    auto stage = info->make(in);
    ASSERT_FALSE(stage) << name;
    EXPECT_NE(stage.error().message().find("unknown option 'level'"), std::string::npos)
        << stage.error().message();
  }
}

TEST(LoadStage, ReadsTheInput) {
  StageRegistry r = builtin();
  auto load = make(r, "load");
  ASSERT_TRUE(load);
  Job job{kFixtures / "two_bone_arm.gltf", {}, std::nullopt, {}, {}};
  StageReport report;
  RunContext ctx{report, kFixtures};
  ASSERT_TRUE(load->run(job, ctx));
  ASSERT_TRUE(job.asset.has_value());
  EXPECT_FALSE(job.asset->scene.animations.empty());
}

TEST(LoadStage, FailsOnAMissingFileNamingIt) {
  auto load = make(builtin(), "load");
  ASSERT_TRUE(load);
  TempDir dir;
  Job job{dir.path() / "missing.glb", {}, std::nullopt, {}, {}};
  StageReport report;
  RunContext ctx{report, dir.path()};
  Status s = load->run(job, ctx);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message().find("missing.glb"), std::string::npos) << s.error().message();
  EXPECT_FALSE(job.asset.has_value());
}

TEST(PassthroughStage, ReportsTheKeyCountAndChangesNothing) {
  auto load = make(builtin(), "load");
  auto pass = make(builtin(), "passthrough");
  ASSERT_TRUE(load && pass);
  Job job{kFixtures / "two_bone_arm.gltf", {}, std::nullopt, {}, {}};
  StageReport report;
  RunContext ctx{report, kFixtures};
  ASSERT_TRUE(load->run(job, ctx));
  const std::size_t keys = key_count(job.asset->scene);
  StageReport pass_report;
  RunContext pass_ctx{pass_report, kFixtures};
  ASSERT_TRUE(pass->run(job, pass_ctx));
  EXPECT_EQ(key_count(job.asset->scene), keys);
  ASSERT_EQ(pass_report.figures.size(), 1u);
  EXPECT_EQ(pass_report.figures[0].name, "keys");
  EXPECT_EQ(pass_report.figures[0].value, static_cast<double>(keys));
}

TEST(PassthroughStage, FailsWithoutALoadedScene) {
  auto pass = make(builtin(), "passthrough");
  ASSERT_TRUE(pass);
  Job job{"x.glb", {}, std::nullopt, {}, {}};
  StageReport report;
  RunContext ctx{report, "."};
  EXPECT_FALSE(pass->run(job, ctx));
}

TEST(WriteStage, WritesTheOutputCreatingItsFolder) {
  auto load = make(builtin(), "load");
  auto write = make(builtin(), "write");
  ASSERT_TRUE(load && write);
  TempDir dir;
  Job job{kFixtures / "two_bone_arm.gltf", dir.path() / "a" / "b" / "arm.glb", std::nullopt, {}, {}};
  StageReport report;
  RunContext ctx{report, kFixtures};
  ASSERT_TRUE(load->run(job, ctx));
  StageReport write_report;
  RunContext write_ctx{write_report, kFixtures};
  Status s = write->run(job, write_ctx);
  ASSERT_TRUE(s) << s.error().message();
  ASSERT_TRUE(std::filesystem::is_regular_file(job.output));
  bool has_bytes = false;
  for (const Figure& f : write_report.figures)
    if (f.name == "bytes_written") {
      has_bytes = true;
      EXPECT_EQ(f.value, static_cast<double>(std::filesystem::file_size(job.output)));
    }
  EXPECT_TRUE(has_bytes);
  auto back = io::read_gltf(job.output);
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(key_count(back->scene), key_count(job.asset->scene));
  // Nothing but the output is left in its folder (no temporary file).
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(job.output.parent_path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
}

TEST(WriteStage, FailsWithoutAnOutputPath) {
  auto load = make(builtin(), "load");
  auto write = make(builtin(), "write");
  ASSERT_TRUE(load && write);
  Job job{kFixtures / "two_bone_arm.gltf", {}, std::nullopt, {}, {}};
  StageReport report;
  RunContext ctx{report, kFixtures};
  ASSERT_TRUE(load->run(job, ctx));
  EXPECT_FALSE(write->run(job, ctx));
}

TEST(WriteStage, FailsWithoutALoadedScene) {
  auto write = make(builtin(), "write");
  ASSERT_TRUE(write);
  TempDir dir;
  Job job{"x.glb", dir.path() / "x.glb", std::nullopt, {}, {}};
  StageReport report;
  RunContext ctx{report, "."};
  EXPECT_FALSE(write->run(job, ctx));
  EXPECT_FALSE(std::filesystem::exists(job.output));
}

TEST(StageWarning, TextNamesCodeTimePathAndMessage) {
  StageReport report;
  report.warn("IK_UNREACHABLE", "animations[0]", "effector LeftFoot, 3.2 cm short", 1.25);
  report.warn("READ_WARNING", "", "GLB: 4 bytes after the last chunk");
  ASSERT_EQ(report.warnings.size(), 2u);
  EXPECT_EQ(report.warnings[0].severity, Severity::warning);
  EXPECT_EQ(report.warnings[0].time_s, 1.25);
  EXPECT_EQ(report.warnings[0].text(), "IK_UNREACHABLE at t=1.25 s, animations[0]: effector LeftFoot, 3.2 cm short");
  EXPECT_FALSE(report.warnings[1].time_s);
  EXPECT_EQ(report.warnings[1].text(), "READ_WARNING: GLB: 4 bytes after the last chunk");
}

}  // namespace
}  // namespace skelpipe
