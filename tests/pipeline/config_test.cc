// Loading and checking pipeline files (include/skelpipe/pipeline/config.h). Every error must name
// the file, line and column of what is wrong; the expected position is found in the YAML text
// written by the test itself (at(text, "needle")), so it cannot drift from the file.
#include "skelpipe/pipeline/config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "support/temp_dir.h"

namespace skelpipe {
namespace {

namespace fs = std::filesystem;

using skelpipe::testing::TempDir;

// A stage with one option of each kind, so that YAML values reach a real OptionReader.
struct ScaleOptions {
  double factor = 1;
  int count = 1;
  std::string mode = "uniform";
  std::vector<std::string> tags;
  std::vector<double> weights;
  bool strict = false;
};

struct ScaleStage final : Stage {
  ScaleOptions options;
  Status run(Job&, RunContext&) const override { return Status::ok(); }
};

StageInfo scale_stage_info() {
  return {"scale", "A test stage with options.", [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            auto stage = std::make_unique<ScaleStage>();
            ScaleOptions& o = stage->options;
            in.read("factor", o.factor, {.doc = "scale factor", .min = 0, .min_exclusive = true});
            in.read("count", o.count, {.doc = "repeats", .min = 1, .max = 5});
            in.read("mode", o.mode, {.doc = "how", .choices = {"uniform", "per_axis"}});
            in.read("tags", o.tags, {.doc = "labels"});
            in.read("weights", o.weights, {.doc = "weights", .min = 0});
            in.read("strict", o.strict, {.doc = "fail on warnings"});
            if (Status s = in.finish(); !s) return s.error();
            return std::unique_ptr<Stage>(std::move(stage));
          }};
}

StageRegistry test_registry() {
  StageRegistry r;
  register_builtin_stages(r);
  r.add(scale_stage_info());
  return r;
}

// "FILE:LINE:COL" of the first character of `needle` (the `nth` occurrence) in `text`.
std::string at(const fs::path& file, const std::string& text, const std::string& needle, int nth = 1) {
  std::size_t pos = std::string::npos, from = 0;
  for (int i = 0; i < nth; ++i) {
    pos = text.find(needle, from);
    if (pos == std::string::npos) {
      ADD_FAILURE() << "needle not in text: " << needle;
      return "?";
    }
    from = pos + 1;
  }
  int line = 1, col = 1;
  for (std::size_t i = 0; i < pos; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return file.string() + ":" + std::to_string(line) + ":" + std::to_string(col);
}

class PipelineFile : public ::testing::Test {
 protected:
  fs::path write(const std::string& text, const std::string& name = "p.yaml") {
    fs::path file = dir.path() / name;
    std::ofstream(file) << text;
    text_ = text;
    file_ = file;
    return file;
  }
  Result<Pipeline> load(const std::string& text, std::vector<OptionOverride> overrides = {}) {
    write(text);
    return load_pipeline(file_, registry, overrides);
  }
  // The error of loading `text`; a failure when it loads.
  std::string error_of(const std::string& text, std::vector<OptionOverride> overrides = {}) {
    auto p = load(text, std::move(overrides));
    if (p) {
      ADD_FAILURE() << "loaded, expected an error:\n" << text;
      return "";
    }
    return p.error().message();
  }
  std::string at(const std::string& needle, int nth = 1) const { return skelpipe::at(file_, text_, needle, nth); }

  TempDir dir;
  StageRegistry registry = test_registry();
  fs::path file_;
  std::string text_;
};

#define EXPECT_STARTS_WITH(text, prefix) \
  EXPECT_EQ(std::string(text).rfind(prefix, 0), 0u) << "expected to start with " << (prefix) << ":\n  " << (text)
#define EXPECT_CONTAINS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "expected to contain " << (part) << ":\n  " << (text)

const char* const kGood =
    "# a comment\n"
    "version: 1\n"
    "inputs: [\"clips/**/*.glb\", \"extra.glb\"]\n"
    "output: \"out/{stem}_30fps.glb\"\n"
    "on_error: continue\n"
    "overwrite: true\n"
    "stages:\n"
    "  - load: {}\n"
    "  - scale: { factor: 2.5, count: 3, mode: per_axis, tags: [a, b], weights: [1, 0.5], strict: yes }\n"
    "  - passthrough\n"
    "  - write:\n";

TEST_F(PipelineFile, LoadsEveryTopLevelKey) {
  auto p = load(kGood);
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(p->file, file_);
  EXPECT_EQ(p->folder(), dir.path());
  EXPECT_EQ(p->inputs, (std::vector<std::string>{"clips/**/*.glb", "extra.glb"}));
  EXPECT_EQ(p->inputs_where, at("[\"clips"));
  EXPECT_EQ(p->output, "out/{stem}_30fps.glb");
  EXPECT_EQ(p->output_where, at("\"out/"));
  EXPECT_EQ(p->on_error, OnError::continue_on);
  EXPECT_TRUE(p->overwrite);
  ASSERT_EQ(p->stages.size(), 4u);
  EXPECT_EQ(p->stages[0].name, "load");
  EXPECT_EQ(p->stages[1].name, "scale");
  EXPECT_EQ(p->stages[2].name, "passthrough");
  EXPECT_EQ(p->stages[3].name, "write");
  EXPECT_EQ(p->stages[0].where, at("load:"));
  EXPECT_EQ(p->stages[1].where, at("scale:"));
  EXPECT_EQ(p->stages[2].where, at("passthrough"));
  EXPECT_EQ(p->stages[3].where, at("write:\n"));
  for (const StageInstance& s : p->stages) EXPECT_NE(s.stage, nullptr) << s.name;
}

TEST_F(PipelineFile, PassesStageOptionsFromYaml) {
  auto p = load(kGood);
  ASSERT_TRUE(p) << p.error().message();
  const auto* scale = dynamic_cast<const ScaleStage*>(p->stages[1].stage.get());
  ASSERT_NE(scale, nullptr);
  EXPECT_DOUBLE_EQ(scale->options.factor, 2.5);
  EXPECT_EQ(scale->options.count, 3);
  EXPECT_EQ(scale->options.mode, "per_axis");
  EXPECT_EQ(scale->options.tags, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(scale->options.weights, (std::vector<double>{1, 0.5}));
  EXPECT_TRUE(scale->options.strict);
}

TEST_F(PipelineFile, DefaultsToStopWithoutOverwriteAndAcceptsAStringInput) {
  auto p = load("version: 1\ninputs: one.glb\nstages:\n  - load: {}\n  - passthrough: {}\n");
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(p->inputs, (std::vector<std::string>{"one.glb"}));
  EXPECT_EQ(p->on_error, OnError::stop);
  EXPECT_FALSE(p->overwrite);
  EXPECT_TRUE(p->output.empty());
}

TEST_F(PipelineFile, AllowsAFileWithoutInputs) {
  // Inputs may come from --input; the file alone then names none.
  auto p = load("version: 1\noutput: o/{stem}.glb\nstages: [load, write]\n");
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_TRUE(p->inputs.empty());
  EXPECT_EQ(p->stages.size(), 2u);
}

TEST_F(PipelineFile, KeepsDefaultsForOptionsNotGiven) {
  auto p = load("version: 1\nstages:\n  - load: {}\n  - scale: { count: 2 }\n");
  ASSERT_TRUE(p) << p.error().message();
  const auto* scale = dynamic_cast<const ScaleStage*>(p->stages[1].stage.get());
  ASSERT_NE(scale, nullptr);
  EXPECT_EQ(scale->options.count, 2);
  EXPECT_EQ(scale->options.factor, ScaleOptions{}.factor);
  EXPECT_EQ(scale->options.mode, ScaleOptions{}.mode);
}

TEST_F(PipelineFile, LoadsTheRepositoryDefaultPipeline) {
  const fs::path file = fs::path(SKELPIPE_FIXTURES_DIR).parent_path() / "pipeline" / "default.yaml";
  StageRegistry builtin;
  register_builtin_stages(builtin);
  auto p = load_pipeline(file, builtin);
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(p->stages.front().name, "load");
  EXPECT_FALSE(p->inputs.empty());
  EXPECT_FALSE(p->output.empty());
}

// --- errors, one rule each -----------------------------------------------------------------------

TEST_F(PipelineFile, RejectsAnUnknownStageWithASuggestion) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scalr: { factor: 2 }\n");
  EXPECT_STARTS_WITH(e, at("scalr") + ": ");
  EXPECT_CONTAINS(e, "unknown stage 'scalr'");
  EXPECT_CONTAINS(e, "did you mean 'scale'");
  EXPECT_CONTAINS(e, "; stages: load, ");  // the list of every registered stage
  EXPECT_CONTAINS(e, ", scale");
}

TEST_F(PipelineFile, RejectsAnUnknownScalarStage) {
  std::string e = error_of("version: 1\nstages:\n  - load\n  - writ\n");
  EXPECT_STARTS_WITH(e, at("writ") + ": ");
  EXPECT_CONTAINS(e, "did you mean 'write'");
}

TEST_F(PipelineFile, RejectsAnUnknownOptionWithASuggestionAtTheOption) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { factr: 2 }\n");
  // The error is positioned at the unknown option's name.
  EXPECT_STARTS_WITH(e, at("factr") + ": ");
  EXPECT_CONTAINS(e, "unknown option 'factr'");
  EXPECT_CONTAINS(e, "did you mean 'factor'");
}

TEST_F(PipelineFile, RejectsAStringWhereANumberIsExpectedAtTheValue) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale:\n      factor: big\n");
  EXPECT_STARTS_WITH(e, at("big") + ": ");
  EXPECT_CONTAINS(e, "option 'factor'");
  EXPECT_CONTAINS(e, "expected a number");
}

TEST_F(PipelineFile, RejectsAMapWhereANumberIsExpected) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { factor: { x: 1 } }\n");
  EXPECT_STARTS_WITH(e, at("{ x") + ": ");
  EXPECT_CONTAINS(e, "expected a number");
}

TEST_F(PipelineFile, RejectsANullWhereANumberIsExpected) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { factor: ~ }\n");
  EXPECT_STARTS_WITH(e, at("~") + ": ");
  EXPECT_CONTAINS(e, "expected a number");
}

TEST_F(PipelineFile, RejectsAValueOutOfRangeAtTheValue) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { count: 9 }\n");
  EXPECT_STARTS_WITH(e, at("9") + ": ");
  EXPECT_CONTAINS(e, "must be >= 1, <= 5, got 9");
}

TEST_F(PipelineFile, RejectsTheExclusiveMinimumAtTheValue) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { factor: 0 }\n");
  EXPECT_STARTS_WITH(e, at("0 }") + ": ");
  EXPECT_CONTAINS(e, "must be > 0");
}

TEST_F(PipelineFile, RejectsAListItemOutOfRangeAtTheList) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { weights: [1, -1] }\n");
  EXPECT_STARTS_WITH(e, at("[1, -1]") + ": ");
  EXPECT_CONTAINS(e, "got -1");
}

TEST_F(PipelineFile, RejectsANestedListWhereAListOfStringsIsExpected) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { tags: [[a]] }\n");
  EXPECT_STARTS_WITH(e, at("[[a]]") + ": ");
  EXPECT_CONTAINS(e, "expected a list of strings");
}

TEST_F(PipelineFile, RejectsAValueOutsideTheChoicesWithASuggestion) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { mode: per-axis }\n");
  EXPECT_STARTS_WITH(e, at("per-axis") + ": ");
  EXPECT_CONTAINS(e, "did you mean \"per_axis\"");
}

TEST_F(PipelineFile, RejectsStageOptionsThatAreNotAMapping) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: [2]\n");
  EXPECT_STARTS_WITH(e, at("[2]") + ": ");
  EXPECT_CONTAINS(e, "must be a mapping");
}

TEST_F(PipelineFile, RejectsAStageEntryWithTwoNames) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: {}\n    write: {}\n");
  EXPECT_STARTS_WITH(e, at("scale") + ": ");
}

TEST_F(PipelineFile, RejectsAStageEntryThatIsAList) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - [write]\n");
  EXPECT_STARTS_WITH(e, at("[write]") + ": ");
}

TEST_F(PipelineFile, RejectsAnUnknownTopLevelKeyWithASuggestionAtTheKey) {
  std::string e = error_of("version: 1\ninputs: a.glb\nouptut: out/{stem}.glb\nstages: [load, write]\n");
  EXPECT_STARTS_WITH(e, at("ouptut") + ": ");
  EXPECT_CONTAINS(e, "unknown key `ouptut`");
  EXPECT_CONTAINS(e, "did you mean `output`");
}

TEST_F(PipelineFile, RejectsADuplicateTopLevelKeyAtTheSecondOne) {
  // YAML forbids duplicate keys; yaml-cpp keeps both and `root["output"]` silently takes one.
  std::string e = error_of(
      "version: 1\noutput: out/{stem}.glb\nstages: [load, write]\noutput: other/{stem}.gltf\n");
  EXPECT_STARTS_WITH(e, at("output", 2) + ": ");
  EXPECT_CONTAINS(e, "output");
}

TEST_F(PipelineFile, RejectsADuplicateOptionAtTheSecondOne) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { factor: 2, factor: 0.5 }\n");
  EXPECT_STARTS_WITH(e, at("factor", 2) + ": ");
  EXPECT_CONTAINS(e, "factor");
}

TEST_F(PipelineFile, RejectsAMissingVersionAtTheStartOfTheMapping) {
  std::string e = error_of("inputs: a.glb\nstages: [load]\n");
  EXPECT_STARTS_WITH(e, file_.string() + ":1:1: ");
  EXPECT_CONTAINS(e, "version");
}

TEST_F(PipelineFile, RejectsAnotherVersionAtTheValue) {
  std::string e = error_of("version: 2\nstages: [load]\n");
  EXPECT_STARTS_WITH(e, at("2") + ": ");
  EXPECT_CONTAINS(e, "`version` must be 1");
}

TEST_F(PipelineFile, RejectsAVersionThatIsNotAScalar) {
  std::string e = error_of("version: [1]\nstages: [load]\n");
  EXPECT_STARTS_WITH(e, at("[1]") + ": ");
}

TEST_F(PipelineFile, RejectsABadOnErrorAtTheValue) {
  std::string e = error_of("version: 1\non_error: ignore\nstages: [load]\n");
  EXPECT_STARTS_WITH(e, at("ignore") + ": ");
  EXPECT_CONTAINS(e, "stop or continue");
}

TEST_F(PipelineFile, RejectsABadOverwriteAtTheValue) {
  std::string e = error_of("version: 1\noverwrite: 3\nstages: [load]\n");
  EXPECT_STARTS_WITH(e, at("3") + ": ");
  EXPECT_CONTAINS(e, "true or false");
}

TEST_F(PipelineFile, RejectsAnOutputThatIsNotAString) {
  std::string e = error_of("version: 1\noutput: [a.glb]\nstages: [load, write]\n");
  EXPECT_STARTS_WITH(e, at("[a.glb]") + ": ");
  EXPECT_CONTAINS(e, "`output` must be a string");
}

TEST_F(PipelineFile, RejectsAnOutputWithAnotherExtension) {
  std::string e = error_of("version: 1\noutput: out/{stem}.fbx\nstages: [load, write]\n");
  EXPECT_STARTS_WITH(e, at("out/") + ": ");
  EXPECT_CONTAINS(e, ".glb or .gltf");
}

TEST_F(PipelineFile, RejectsInputsThatAreNotStrings) {
  std::string e = error_of("version: 1\ninputs: [a.glb, {b: 1}]\nstages: [load]\n");
  EXPECT_STARTS_WITH(e, at("{b") + ": ");
  EXPECT_CONTAINS(e, "`inputs` entries must be strings");
}

TEST_F(PipelineFile, RejectsInputsThatAreAMapping) {
  std::string e = error_of("version: 1\ninputs: {a: 1}\nstages: [load]\n");
  EXPECT_STARTS_WITH(e, at("{a") + ": ");
}

TEST_F(PipelineFile, RejectsStagesThatAreNotAList) {
  std::string e = error_of("version: 1\nstages:\n  load: {}\n");
  EXPECT_STARTS_WITH(e, at("load") + ": ");
  EXPECT_CONTAINS(e, "`stages` must be a non-empty list");
}

TEST_F(PipelineFile, RejectsAnEmptyStageList) {
  std::string e = error_of("version: 1\nstages: []\n");
  EXPECT_STARTS_WITH(e, at("[]") + ": ");
}

TEST_F(PipelineFile, RejectsMissingStagesWithAPosition) {
  std::string e = error_of("version: 1\ninputs: a.glb\n");
  EXPECT_STARTS_WITH(e, file_.string() + ":1:1: ");
  EXPECT_CONTAINS(e, "stages");
}

TEST_F(PipelineFile, RejectsAFirstStageOtherThanLoad) {
  std::string e = error_of("version: 1\nstages:\n  - passthrough: {}\n  - load: {}\n");
  EXPECT_STARTS_WITH(e, at("passthrough") + ": ");
  EXPECT_CONTAINS(e, "first stage must be `load`");
}

TEST_F(PipelineFile, RejectsASecondLoad) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - load: {}\n");
  EXPECT_STARTS_WITH(e, at("load", 2) + ": ");
}

TEST_F(PipelineFile, RejectsWriteWithoutOutputAtTheWriteStage) {
  std::string e = error_of("version: 1\ninputs: a.glb\nstages:\n  - load: {}\n  - write: {}\n");
  EXPECT_STARTS_WITH(e, at("write") + ": ");
  EXPECT_CONTAINS(e, "no `output`");
}

TEST_F(PipelineFile, RejectsOutputWithoutWriteAtTheOutput) {
  std::string e = error_of("version: 1\noutput: o/{stem}.glb\nstages:\n  - load: {}\n");
  EXPECT_STARTS_WITH(e, at("o/") + ": ");
  EXPECT_CONTAINS(e, "no stage writes it");
}

TEST_F(PipelineFile, RejectsInvalidYamlWithAPosition) {
  // The flow sequence opened on line 3 is never closed.
  std::string e = error_of("version: 1\nstages:\n  - load: [\n");
  EXPECT_STARTS_WITH(e, file_.string() + ":");
  EXPECT_CONTAINS(e, "invalid YAML");
  // FILE:LINE:COL with a line inside the file.
  const std::string rest = e.substr(file_.string().size() + 1);
  const int line = std::stoi(rest);
  EXPECT_GE(line, 3) << e;
  EXPECT_LE(line, 4) << e;
}

TEST_F(PipelineFile, RejectsAFileThatIsNotAMapping) {
  std::string e = error_of("- load\n- write\n");
  EXPECT_STARTS_WITH(e, at("- load") + ": ");
}

TEST_F(PipelineFile, RejectsAnEmptyFile) {
  auto p = load("");
  ASSERT_FALSE(p);
  EXPECT_STARTS_WITH(p.error().message(), file_.string());
}

TEST(LoadPipeline, RejectsAMissingFileNamingIt) {
  StageRegistry r;
  register_builtin_stages(r);
  auto p = load_pipeline("/nonexistent/skelpipe/p.yaml", r);
  ASSERT_FALSE(p);
  EXPECT_STARTS_WITH(p.error().message(), "/nonexistent/skelpipe/p.yaml");
}

// --- --set overrides ------------------------------------------------------------------------------

TEST(ParseOverride, SplitsStageOptionAndValue) {
  auto o = parse_override("resample.fps=30");
  ASSERT_TRUE(o) << o.error().message();
  EXPECT_EQ(o->stage, "resample");
  EXPECT_EQ(o->option, "fps");
  EXPECT_EQ(o->value, "30");
}

TEST(ParseOverride, KeepsDotsAndEqualsInTheValue) {
  auto o = parse_override("scale.tags=a.b=c");
  ASSERT_TRUE(o) << o.error().message();
  EXPECT_EQ(o->stage, "scale");
  EXPECT_EQ(o->option, "tags");
  EXPECT_EQ(o->value, "a.b=c");
}

TEST(ParseOverride, RejectsMalformedText) {
  for (const char* bad : {"", "fps=30", "resample.fps", ".fps=30", "resample.=30", "resample=3.0", "="}) {
    auto o = parse_override(bad);
    EXPECT_FALSE(o) << "\"" << bad << "\"";
    if (!o) {
      EXPECT_CONTAINS(o.error().message(), "STAGE.OPTION=VALUE");
    }
  }
}

const char* const kScale = "version: 1\nstages:\n  - load: {}\n  - scale: { factor: 2 }\n";

TEST_F(PipelineFile, AppliesAnOverrideOverTheFile) {
  auto p = load(kScale, {{"scale", "factor", "4.5"}});
  ASSERT_TRUE(p) << p.error().message();
  const auto* scale = dynamic_cast<const ScaleStage*>(p->stages[1].stage.get());
  ASSERT_NE(scale, nullptr);
  EXPECT_DOUBLE_EQ(scale->options.factor, 4.5);
}

TEST_F(PipelineFile, AppliesTheLastOfRepeatedOverrides) {
  auto p = load(kScale, {{"scale", "factor", "4"}, {"scale", "factor", "5"}});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_DOUBLE_EQ(dynamic_cast<const ScaleStage*>(p->stages[1].stage.get())->options.factor, 5);
}

TEST_F(PipelineFile, AppliesAnOverrideOfAnOptionNotInTheFile) {
  auto p = load(kScale, {{"scale", "tags", "x,y"}});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(dynamic_cast<const ScaleStage*>(p->stages[1].stage.get())->options.tags,
            (std::vector<std::string>{"x", "y"}));
}

TEST_F(PipelineFile, AppliesAnOverrideToEveryStageOfThatName) {
  auto p = load("version: 1\nstages:\n  - load: {}\n  - scale: { factor: 2 }\n  - scale: { factor: 3 }\n",
                {{"scale", "count", "4"}});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(dynamic_cast<const ScaleStage*>(p->stages[1].stage.get())->options.count, 4);
  EXPECT_EQ(dynamic_cast<const ScaleStage*>(p->stages[2].stage.get())->options.count, 4);
  EXPECT_DOUBLE_EQ(dynamic_cast<const ScaleStage*>(p->stages[2].stage.get())->options.factor, 3);
}

TEST_F(PipelineFile, PositionsABadOverrideValueAtTheFlag) {
  std::string e = error_of(kScale, {{"scale", "factor", "-1"}});
  EXPECT_STARTS_WITH(e, "--set scale.factor: ");
  EXPECT_CONTAINS(e, "must be > 0");
}

TEST_F(PipelineFile, RejectsAnOverrideOfAnUnknownOptionWithASuggestion) {
  std::string e = error_of(kScale, {{"scale", "factro", "3"}});
  EXPECT_STARTS_WITH(e, "--set scale.factro: ");
  EXPECT_CONTAINS(e, "did you mean 'factor'");
}

TEST_F(PipelineFile, RejectsAnOverrideForAStageNotInThePipeline) {
  std::string e = error_of(kScale, {{"passthrough", "x", "1"}});
  EXPECT_CONTAINS(e, "--set passthrough.x");
  EXPECT_CONTAINS(e, "no stage 'passthrough'");
}

}  // namespace
}  // namespace skelpipe
