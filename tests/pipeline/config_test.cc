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

// An override as the command line gives it.
OptionOverride set(const std::string& text) {
  auto o = parse_override(text);
  EXPECT_TRUE(o) << text << ": " << (o ? "" : o.error().message());
  return o ? *o : OptionOverride{};
}

TEST_F(PipelineFile, AppliesAnOverrideOverTheFile) {
  auto p = load(kScale, {set("scale.factor=4.5")});
  ASSERT_TRUE(p) << p.error().message();
  const auto* scale = dynamic_cast<const ScaleStage*>(p->stages[1].stage.get());
  ASSERT_NE(scale, nullptr);
  EXPECT_DOUBLE_EQ(scale->options.factor, 4.5);
}

TEST_F(PipelineFile, AppliesTheLastOfRepeatedOverrides) {
  auto p = load(kScale, {set("scale.factor=4"), set("scale.factor=5")});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_DOUBLE_EQ(dynamic_cast<const ScaleStage*>(p->stages[1].stage.get())->options.factor, 5);
}

TEST_F(PipelineFile, AppliesAnOverrideOfAnOptionNotInTheFile) {
  auto p = load(kScale, {set("scale.tags=x,y")});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(dynamic_cast<const ScaleStage*>(p->stages[1].stage.get())->options.tags,
            (std::vector<std::string>{"x", "y"}));
}

TEST_F(PipelineFile, AppliesAnOverrideToEveryStageOfThatName) {
  auto p = load("version: 1\nstages:\n  - load: {}\n  - scale: { factor: 2 }\n  - scale: { factor: 3 }\n",
                {set("scale.count=4")});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(dynamic_cast<const ScaleStage*>(p->stages[1].stage.get())->options.count, 4);
  EXPECT_EQ(dynamic_cast<const ScaleStage*>(p->stages[2].stage.get())->options.count, 4);
  EXPECT_DOUBLE_EQ(dynamic_cast<const ScaleStage*>(p->stages[2].stage.get())->options.factor, 3);
}

TEST_F(PipelineFile, PositionsABadOverrideValueAtTheFlag) {
  std::string e = error_of(kScale, {set("scale.factor=-1")});
  EXPECT_STARTS_WITH(e, "--set scale.factor: ");
  EXPECT_CONTAINS(e, "must be > 0");
}

TEST_F(PipelineFile, RejectsAnOverrideOfAnUnknownOptionWithASuggestion) {
  std::string e = error_of(kScale, {set("scale.factro=3")});
  EXPECT_STARTS_WITH(e, "--set scale.factro: ");
  EXPECT_CONTAINS(e, "did you mean 'factor'");
}

TEST_F(PipelineFile, RejectsAnOverrideForAStageNotInThePipeline) {
  std::string e = error_of(kScale, {set("passthrough.x=1")});
  EXPECT_CONTAINS(e, "--set passthrough.x");
  EXPECT_CONTAINS(e, "no stage 'passthrough'");
}

// --- every error in one pass ------------------------------------------------------------------

// The errors of checking `text`, in the order check_pipeline gives them; a failure when it loads.
class EveryError : public PipelineFile {
 protected:
  std::vector<std::string> errors_of(const std::string& text, std::vector<OptionOverride> overrides = {}) {
    write(text);
    PipelineCheck check = check_pipeline(file_, registry, overrides);
    EXPECT_FALSE(check.ok()) << "loaded, expected errors:\n" << text;
    more_ = check.more_errors;
    std::vector<std::string> out;
    for (const Error& e : check.errors) out.push_back(e.message());
    return out;
  }
  std::size_t more_ = 0;
};

// Each error of the file, where the file has it, whatever order the checks run in: a top-level
// key after `stages`, a stage's bad option between two other stages' errors.
TEST_F(EveryError, ListsEveryErrorOfTheFileInFileOrder) {
  const std::string text =
      "version: 2\n"
      "ouptut: out/{stem}.glb\n"
      "on_error: ignore\n"
      "inputs: [a.glb, {b: 1}, [c]]\n"
      "stages:\n"
      "  - load: {}\n"
      "  - scale: { count: 9 }\n"
      "  - scalr: {}\n"
      "  - scale: { factr: 2 }\n"
      "  - scale:\n"
      "      factor: 1\n"
      "      factor: 2\n"
      "  - passthrough: yes\n"
      "  - load: {}\n"
      "  - write: {}\n"
      "overwrite: 3\n";
  std::vector<std::string> e = errors_of(text);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {at("2\n"), "`version` must be 1"},
      {at("ouptut"), "unknown key `ouptut`"},
      {at("ignore"), "stop or continue"},
      {at("{b: 1}"), "`inputs` entries must be strings"},
      {at("[c]"), "`inputs` entries must be strings"},
      {at("9 }"), "must be >= 1, <= 5, got 9"},
      {at("scalr"), "unknown stage 'scalr'"},
      {at("factr"), "unknown option 'factr'"},
      {at("factor", 2), "`factor` is given twice"},
      {at("yes"), "must be a mapping"},
      {at("load", 2), "`load` may only be the first stage"},
      {at("3\n"), "`overwrite` must be true or false"},
  };
  ASSERT_EQ(e.size(), expected.size()) << ::testing::PrintToString(e);
  for (std::size_t i = 0; i < e.size(); ++i) {
    EXPECT_STARTS_WITH(e[i], expected[i].first + ": ");
    EXPECT_CONTAINS(e[i], expected[i].second);
  }
  EXPECT_EQ(more_, 0u);
}

// Within one stage too: a bad value does not hide the next option's, nor an unknown option.
TEST_F(EveryError, ListsEveryBadOptionOfOneStage) {
  std::vector<std::string> e =
      errors_of("version: 1\nstages:\n  - load: {}\n  - scale: { count: 0, factor: -2, factr: 1 }\n");
  ASSERT_EQ(e.size(), 3u) << ::testing::PrintToString(e);
  EXPECT_STARTS_WITH(e[0], at("0,") + ": ");
  EXPECT_CONTAINS(e[0], "count");
  EXPECT_STARTS_WITH(e[1], at("-2") + ": ");
  EXPECT_CONTAINS(e[1], "factor");
  EXPECT_STARTS_WITH(e[2], at("factr") + ": ");
  EXPECT_CONTAINS(e[2], "unknown option 'factr'");
}

TEST_F(EveryError, LoadPipelineRefusesWithTheFirstOfThem) {
  write("version: 1\nstages:\n  - load: {}\n  - scale: { count: 0 }\n  - scale: { factor: 0 }\n");
  auto p = load_pipeline(file_, registry);
  ASSERT_FALSE(p);
  EXPECT_STARTS_WITH(p.error().message(), at("0 }") + ": ");
  EXPECT_EQ(check_pipeline(file_, registry).errors.size(), 2u);
}

TEST_F(EveryError, CapsTheListAndCountsTheRest) {
  std::string text = "version: 1\nstages:\n  - load: {}\n";
  const std::size_t bad = kMaxPipelineErrors + 7;
  for (std::size_t i = 0; i < bad; ++i) text += "  - scale: { count: " + std::to_string(100 + i) + " }\n";
  std::vector<std::string> e = errors_of(text);
  ASSERT_EQ(e.size(), kMaxPipelineErrors);
  EXPECT_EQ(more_, 7u);
  for (std::size_t i = 0; i < e.size(); ++i) {  // the first ones, in order
    EXPECT_STARTS_WITH(e[i], at(std::to_string(100 + i) + " }") + ": ");
  }
}

TEST_F(EveryError, AnOverrideValueErrorSortsWithItsStage) {
  std::vector<std::string> e = errors_of(
      "version: 1\nstages:\n  - load: {}\n  - scale: { id: a }\n  - scale: { count: 0 }\noverwrite: 3\n",
      {set("a.factor=-1")});
  ASSERT_EQ(e.size(), 3u) << ::testing::PrintToString(e);
  EXPECT_STARTS_WITH(e[0], "--set a.factor: ");
  EXPECT_STARTS_WITH(e[1], at("0 }") + ": ");
  EXPECT_STARTS_WITH(e[2], at("3\n") + ": ");
}

TEST_F(EveryError, OverridesThatMatchNoStageComeAfterTheFileErrors) {
  std::vector<std::string> e = errors_of("version: 1\nstages:\n  - load: {}\n  - scale: { count: 0 }\n",
                                         {set("nothing.x=1"), set("scale#2.count=2")});
  ASSERT_EQ(e.size(), 3u) << ::testing::PrintToString(e);
  EXPECT_STARTS_WITH(e[0], at("0 }") + ": ");
  EXPECT_STARTS_WITH(e[1], "--set nothing.x=1: ");
  EXPECT_STARTS_WITH(e[2], "--set scale#2.count=2: ");
}

// What follows from an error already reported is not reported again.
TEST_F(EveryError, AMisspelledKeyIsNotAlsoMissing) {
  std::vector<std::string> e = errors_of("verison: 1\nouptut: o/{stem}.glb\nstags: [load]\nstages_: 1\n");
  ASSERT_EQ(e.size(), 4u) << ::testing::PrintToString(e);
  for (const std::string& m : e) EXPECT_CONTAINS(m, "unknown key");
  e = errors_of("version: 1\nouptut: o/{stem}.glb\nstages: [load, write]\n");
  ASSERT_EQ(e.size(), 1u) << ::testing::PrintToString(e);  // not also "write but no output"
}

TEST_F(EveryError, ABadOutputIsNotAlsoMissing) {
  std::vector<std::string> e = errors_of("version: 1\noutput: o/{stem}.fbx\nstages: [load, write]\n");
  ASSERT_EQ(e.size(), 1u) << ::testing::PrintToString(e);
  EXPECT_CONTAINS(e[0], ".glb or .gltf");
}

TEST_F(EveryError, AStageWithBadOptionsStillCountsAsGiven) {
  std::vector<std::string> e =
      errors_of("version: 1\noutput: o/{stem}.glb\nstages:\n  - load: {}\n  - write: { bogus: 1 }\n");
  ASSERT_EQ(e.size(), 1u) << ::testing::PrintToString(e);
  EXPECT_CONTAINS(e[0], "unknown option 'bogus'");
  e = errors_of("version: 1\noutput: o/{stem}.glb\nstages:\n  - load: {}\n  - wirte: {}\n");
  ASSERT_EQ(e.size(), 1u) << ::testing::PrintToString(e);  // not also "no stage writes it"
  EXPECT_CONTAINS(e[0], "did you mean 'write'");
}

TEST_F(EveryError, AMisplacedLoadIsOneError) {
  std::vector<std::string> e = errors_of("version: 1\nstages:\n  - passthrough: {}\n  - load: {}\n");
  ASSERT_EQ(e.size(), 1u) << ::testing::PrintToString(e);
  EXPECT_STARTS_WITH(e[0], at("passthrough") + ": ");
  EXPECT_CONTAINS(e[0], "first stage must be `load`");
  EXPECT_CONTAINS(e[0], at("load") + ": move it first");
  e = errors_of("version: 1\nstages:\n  - passthrough: {}\n  - load: {}\n  - load: {}\n");
  ASSERT_EQ(e.size(), 2u) << ::testing::PrintToString(e);
  EXPECT_STARTS_WITH(e[1], at("load", 2) + ": ");
}

// --- --set by id and by position ---------------------------------------------------------------

const char* const kTwoScales =
    "version: 1\nstages:\n  - load: {}\n  - scale: { id: coarse, factor: 2 }\n  - scale: { factor: 3 }\n";

double factor_of(const Pipeline& p, std::size_t i) {
  return dynamic_cast<const ScaleStage&>(*p.stages[i].stage).options.factor;
}

TEST_F(PipelineFile, AStageIdIsNotAnOptionOfTheStage) {
  auto p = load(kTwoScales);
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(p->stages[1].id, "coarse");
  EXPECT_EQ(p->stages[2].id, "");
  EXPECT_DOUBLE_EQ(factor_of(*p, 1), 2);
}

TEST_F(PipelineFile, AnOverrideByIdSetsThatStageOnly) {
  auto p = load(kTwoScales, {set("coarse.factor=5")});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_DOUBLE_EQ(factor_of(*p, 1), 5);
  EXPECT_DOUBLE_EQ(factor_of(*p, 2), 3);
}

TEST_F(PipelineFile, AnOverrideByPositionSetsTheNthStageOfThatName) {
  auto p = load(kTwoScales, {set("scale#2.factor=7")});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_DOUBLE_EQ(factor_of(*p, 1), 2);
  EXPECT_DOUBLE_EQ(factor_of(*p, 2), 7);
  p = load(kTwoScales, {set("scale#1.factor=8")});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_DOUBLE_EQ(factor_of(*p, 1), 8);
  EXPECT_DOUBLE_EQ(factor_of(*p, 2), 3);
}

TEST_F(PipelineFile, AnOverrideByNameStillSetsEveryStageOfThatName) {
  auto p = load(kTwoScales, {set("scale.factor=9")});
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_DOUBLE_EQ(factor_of(*p, 1), 9);
  EXPECT_DOUBLE_EQ(factor_of(*p, 2), 9);
}

TEST_F(PipelineFile, ABadOverrideValueByIdNamesTheFlagAsTyped) {
  std::string e = error_of(kTwoScales, {set("coarse.factor=-1")});
  EXPECT_STARTS_WITH(e, "--set coarse.factor: ");
  EXPECT_CONTAINS(e, "must be > 0");
}

TEST_F(PipelineFile, RejectsAnOverrideOfAnUnknownIdWithASuggestion) {
  std::string e = error_of(kTwoScales, {set("coarce.factor=5")});
  EXPECT_STARTS_WITH(e, "--set coarce.factor=5: ");
  EXPECT_CONTAINS(e, "no stage 'coarce' and no stage with `id: coarce`");
  EXPECT_CONTAINS(e, "did you mean 'coarse'");
}

TEST_F(PipelineFile, RejectsAnOverrideOfAPositionPastTheStagesOfThatName) {
  std::string e = error_of(kTwoScales, {set("scale#3.factor=5")});
  EXPECT_STARTS_WITH(e, "--set scale#3.factor=5: ");
  EXPECT_CONTAINS(e, "has 2 'scale' stages");
  EXPECT_CONTAINS(e, "scale#2 at " + at("scale", 2));
  e = error_of(kTwoScales, {set("passthrough#1.x=5")});
  EXPECT_STARTS_WITH(e, "--set passthrough#1.x=5: ");
  EXPECT_CONTAINS(e, "no stage 'passthrough'");
}

TEST_F(PipelineFile, RejectsAnOverrideOfTheIdItself) {
  std::string e = error_of(kTwoScales, {set("coarse.id=fine")});
  EXPECT_STARTS_WITH(e, "--set coarse.id=fine: ");
}

TEST_F(PipelineFile, RejectsATwiceUsedId) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { id: a }\n  - scale: { id: a }\n");
  EXPECT_STARTS_WITH(e, at("a }", 2) + ": ");
  EXPECT_CONTAINS(e, "already the id of the stage at " + at("scale"));
}

TEST_F(PipelineFile, RejectsAnIdThatIsAStageName) {
  std::string e = error_of("version: 1\nstages:\n  - load: {}\n  - scale: { id: passthrough }\n");
  EXPECT_STARTS_WITH(e, at("passthrough") + ": ");
  EXPECT_CONTAINS(e, "is the name of a stage");
}

TEST_F(PipelineFile, RejectsAnIdThatIsNotAWord) {
  for (const char* id : {"\"a.b\"", "\"x#1\"", "[a]", "\"\"", "~"}) {
    std::string e = error_of(std::string("version: 1\nstages:\n  - load: {}\n  - scale: { id: ") + id + " }\n");
    EXPECT_STARTS_WITH(e, at(id) + ": ");
    EXPECT_CONTAINS(e, "`id` must be a word");
  }
}

TEST(ParseOverride, ReadsAPositionAndKeepsTheTextAsTyped) {
  auto o = parse_override("resample#2.fps=30");
  ASSERT_TRUE(o) << o.error().message();
  EXPECT_EQ(o->stage, "resample#2");
  EXPECT_EQ(o->option, "fps");
  EXPECT_EQ(o->typed(), "resample#2.fps=30");
}

TEST(ParseOverride, RejectsAPositionThatIsNotANumberFromOne) {
  for (const char* bad : {"resample#0.fps=3", "resample#.fps=3", "resample#x.fps=3", "#2.fps=3",
                          "resample#-1.fps=3", "resample#2x.fps=3"}) {
    auto o = parse_override(bad);
    EXPECT_FALSE(o) << bad;
    if (!o) {
      EXPECT_STARTS_WITH(o.error().message(), std::string("--set ") + bad + ": ");
      EXPECT_CONTAINS(o.error().message(), "STAGE#N.OPTION=VALUE");
    }
  }
}

}  // namespace
}  // namespace skelpipe
