// The validate stage's own machinery: the finding catalogue and cap, rules files (every error
// positioned), severity overrides and ignores, the three report formats, and the stage in a
// pipeline position (options over the rules file, fail_on). The checks themselves are tested in
// tests/io/gltf_checks_test.cc and tests/stages/validate_quality_test.cc.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "skelpipe/model/finding.h"
#include "skelpipe/stages/validate.h"

#include "support/temp_dir.h"

namespace skelpipe {
namespace {

using skelpipe::testing::TempDir;

std::filesystem::path write(const TempDir& dir, const std::string& name, const std::string& text) {
  std::filesystem::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

// ---- catalogue and Findings ------------------------------------------------------------------

TEST(FindingCatalogue, CodesAreUniqueUpperSnakeAndDocumented) {
  std::set<std::string_view> seen;
  for (const CheckInfo& c : checks()) {
    EXPECT_TRUE(seen.insert(c.code).second) << "duplicate code " << c.code;
    for (char ch : c.code) EXPECT_TRUE((ch >= 'A' && ch <= 'Z') || ch == '_' || (ch >= '0' && ch <= '9')) << c.code;
    EXPECT_FALSE(c.summary.empty()) << c.code;
    EXPECT_EQ(find_check(c.code), &c);
  }
  EXPECT_EQ(find_check("NO_SUCH_CODE"), nullptr);
  // The Khronos validator's codes keep its severity.
  EXPECT_EQ(find_check("ACCESSOR_WEIGHTS_NON_NORMALIZED")->severity, Severity::error);
  EXPECT_EQ(find_check("NODE_LOOP")->severity, Severity::error);
}

TEST(Findings, TakesTheSeverityFromTheCatalogueAndCapsEachCode) {
  Findings f(2);
  for (int i = 0; i < 5; ++i) f.add("ACCESSOR_WEIGHTS_NEGATIVE", "meshes[0]", "vertex " + std::to_string(i));
  f.add("REDUNDANT_KEYS", "animations[0].channels[1]", "keys 3-9");
  ASSERT_EQ(f.all().size(), 3u);
  EXPECT_EQ(f.all()[0].severity, Severity::error);
  EXPECT_EQ(f.all()[1].message, "vertex 1");
  EXPECT_EQ(f.all()[2].severity, Severity::info);
  EXPECT_EQ(f.count("ACCESSOR_WEIGHTS_NEGATIVE"), 5u);
  EXPECT_EQ(f.suppressed("ACCESSOR_WEIGHTS_NEGATIVE"), 3u);
  EXPECT_EQ(f.suppressed("REDUNDANT_KEYS"), 0u);
  EXPECT_EQ(f.suppressed_total(), 3u);
  EXPECT_TRUE(f.has_errors());
  Findings only_info;
  only_info.add("REDUNDANT_KEYS", "", "");
  EXPECT_FALSE(only_info.has_errors());
}

// ---- rules files -----------------------------------------------------------------------------

TEST(ValidateRules, LoadsThresholdsPolicySeverityAndIgnores) {
  TempDir dir;
  auto file = write(dir, "rules.yaml", R"(version: 1
max_step_deg: 45
redundant_run: 5
expect_fps: 30
max_joints: 128
min_duration_s: 0.5
required_animations: [idle, walk]
joint_name_pattern: "^[A-Z].*"
severity: { REDUNDANT_KEYS: off, KEYS_OFF_RATE: error }
ignore:
  - JOINT_SCALE_ANIMATED
  - { code: ROTATION_STEP_TOO_LARGE, path: "animations[2].*", file: "props/**" }
)");
  auto rules = load_rules(file);
  ASSERT_TRUE(rules) << rules.error().message();
  EXPECT_EQ(rules->max_step_deg, 45);
  EXPECT_EQ(rules->redundant_run, 5);
  EXPECT_EQ(rules->expect_fps, 30);
  EXPECT_EQ(rules->max_joints, 128);
  EXPECT_EQ(rules->min_duration_s, 0.5);
  EXPECT_EQ(rules->required_animations, (std::vector<std::string>{"idle", "walk"}));
  EXPECT_EQ(rules->joint_name_pattern, "^[A-Z].*");
  ASSERT_EQ(rules->severity.size(), 2u);
  EXPECT_EQ(rules->severity[0].code, "REDUNDANT_KEYS");
  EXPECT_FALSE(rules->severity[0].severity.has_value());
  EXPECT_EQ(rules->severity[1].severity, Severity::error);
  ASSERT_EQ(rules->ignore.size(), 2u);
  EXPECT_EQ(rules->ignore[0].code, "JOINT_SCALE_ANIMATED");
  EXPECT_EQ(rules->ignore[1].path, "animations[2].*");
  EXPECT_EQ(rules->ignore[1].file, "props/**");
  // What the file does not set keeps its default.
  EXPECT_EQ(rules->ibm_tolerance_deg, ValidateRules{}.ibm_tolerance_deg);
}

TEST(ValidateRules, AnEmptyFileIsTheDefaults) {
  TempDir dir;
  auto rules = load_rules(write(dir, "empty.yaml", ""));
  ASSERT_TRUE(rules) << rules.error().message();
  EXPECT_EQ(rules->max_step_deg, ValidateRules{}.max_step_deg);
}

struct BrokenRules {
  const char* text;
  const char* position;  // "line:col" the error must start with (after the file name)
  const char* says;      // a piece of the message
};

class BrokenRulesFile : public ::testing::TestWithParam<BrokenRules> {};

TEST_P(BrokenRulesFile, IsOneErrorAtTheFaultsPosition) {
  TempDir dir;
  auto file = write(dir, "rules.yaml", GetParam().text);
  auto rules = load_rules(file);
  ASSERT_FALSE(rules);
  const std::string& m = rules.error().message();
  EXPECT_EQ(m.rfind(file.string() + ":" + GetParam().position + ":", 0), 0u) << m;
  EXPECT_NE(m.find(GetParam().says), std::string::npos) << m;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BrokenRulesFile,
    ::testing::Values(
        BrokenRules{"version: 1\nmax_stp_deg: 30\n", "2:1", "did you mean 'max_step_deg'"},
        BrokenRules{"max_step_deg: lots\n", "1:15", "max_step_deg"},
        BrokenRules{"max_step_deg: 400\n", "1:15", "max_step_deg"},
        BrokenRules{"version: 2\n", "1:10", "`version` must be 1"},
        BrokenRules{"severity: { REDUNDANT_KEY: off }\n", "1:13", "did you mean 'REDUNDANT_KEYS'"},
        BrokenRules{"severity: { REDUNDANT_KEYS: loud }\n", "1:29", "error | warning | info | off"},
        BrokenRules{"severity: [REDUNDANT_KEYS]\n", "1:11", "must be a map"},
        BrokenRules{"ignore:\n  - { code: NODE_LOOP, paht: x }\n", "2:24", "did you mean 'path'"},
        BrokenRules{"ignore:\n  - NODE_LOOOP\n", "2:5", "did you mean 'NODE_LOOP'"},
        BrokenRules{"ignore:\n  - {}\n", "2:5", "at least one of code, path, file"},
        BrokenRules{"joint_name_pattern: \"([a-z\"\n", "1:21", "not a valid regular expression"},
        BrokenRules{"max_joints: 10\nmax_joints: 20\n", "2:1", "given twice"},
        BrokenRules{"max_step_deg: [1\n", "2:1", "invalid YAML"},
        BrokenRules{"- just a list\n", "1:1", "map of rules"},
        BrokenRules{"max_rig_height_m: -1\n", "1:19", "max_rig_height_m"},
        BrokenRules{"min_rig_height_m: 3\nmax_rig_height_m: 2\n", "1:19", "must be below max_rig_height_m 2"},
        BrokenRules{"max_rig_height_m: 0.001\n", "1:19", "min_rig_height_m 0.01 must be below"},
        BrokenRules{"fail_on: warning\n", "1:1", "unknown option 'fail_on'"}));

TEST(ValidateRules, ReadsTheRigHeightRange) {
  TempDir dir;
  auto rules = load_rules(write(dir, "rig.yaml", "min_rig_height_m: 0.5\nmax_rig_height_m: 3\n"));
  ASSERT_TRUE(rules) << rules.error().message();
  EXPECT_EQ(rules->min_rig_height_m, 0.5);
  EXPECT_EQ(rules->max_rig_height_m, 3);
  rules = load_rules(write(dir, "off.yaml", "min_rig_height_m: 0\nmax_rig_height_m: 0\n"));
  ASSERT_TRUE(rules) << rules.error().message();
}

// The README's rules example ("Validating assets in CI") is a rules file as it stands.
TEST(ValidateRules, TheReadmeExampleLoads) {
  const std::filesystem::path readme =
      std::filesystem::path(SKELPIPE_FIXTURES_DIR).parent_path() / "README.md";
  std::ifstream in(readme);
  ASSERT_TRUE(in) << readme;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t section = text.find("## Validating assets in CI");
  ASSERT_NE(section, std::string::npos);
  const std::size_t start = text.find("```yaml\nversion: 1\n", section);
  ASSERT_NE(start, std::string::npos) << "no rules example in the section";
  const std::size_t body = start + std::string("```yaml\n").size();
  const std::size_t end = text.find("```", body);
  ASSERT_NE(end, std::string::npos);
  TempDir dir;
  auto rules = load_rules(write(dir, "readme.yaml", text.substr(body, end - body)));
  ASSERT_TRUE(rules) << rules.error().message();
  EXPECT_EQ(rules->max_step_deg, 45);
  EXPECT_FALSE(rules->ignore.empty());
}

TEST(ValidateRules, AMissingFileIsNamed) {
  auto rules = load_rules("/nonexistent/rules.yaml");
  ASSERT_FALSE(rules);
  EXPECT_NE(rules.error().message().find("/nonexistent/rules.yaml: cannot open"), std::string::npos);
}

// ---- apply_rules -----------------------------------------------------------------------------

Findings sample_findings() {
  Findings f(1);
  f.add("ROTATION_STEP_TOO_LARGE", "animations[2].channels[7]", "keys 4-5");
  f.add("ROTATION_STEP_TOO_LARGE", "animations[0].channels[1]", "keys 1-2");  // over the cap
  f.add("REDUNDANT_KEYS", "animations[0].channels[3]", "keys 1-9");
  f.add("NODE_LOOP", "nodes[3]", "3 -> 4 -> 3");
  return f;
}

TEST(ApplyRules, KeepsEverythingUnderDefaultRulesAndCountsTheCapped) {
  FileValidation v = apply_rules("a/b.glb", sample_findings(), ValidateRules{});
  ASSERT_EQ(v.findings.size(), 3u);
  EXPECT_EQ(v.count(Severity::warning), 2u);  // one kept, one over the cap
  EXPECT_EQ(v.suppressed_total(), 1u);
  EXPECT_EQ(v.count(Severity::error), 1u);
  EXPECT_FALSE(v.passed(Severity::error));
}

TEST(ApplyRules, SeverityOverridesApplyToKeptAndCappedFindingsAndOffDropsThem) {
  ValidateRules rules;
  rules.severity = {{"ROTATION_STEP_TOO_LARGE", Severity::error}, {"NODE_LOOP", std::nullopt},
                    {"REDUNDANT_KEYS", Severity::warning}, {"REDUNDANT_KEYS", Severity::info}};
  FileValidation v = apply_rules("b.glb", sample_findings(), rules);
  EXPECT_EQ(v.count(Severity::error), 2u);  // both steps, the loop is off
  EXPECT_EQ(v.count(Severity::info), 1u);   // the last override of a code wins
  for (const Finding& f : v.findings) EXPECT_NE(f.code, "NODE_LOOP");
}

TEST(ApplyRules, IgnoresMatchCodePathWildcardAndFileGlob) {
  ValidateRules by_path;
  by_path.ignore = {{"", "animations[2].*", ""}};  // brackets are literal, * is any run
  FileValidation v = apply_rules("b.glb", sample_findings(), by_path);
  EXPECT_EQ(v.findings.size(), 2u);
  for (const Finding& f : v.findings) EXPECT_NE(f.path, "animations[2].channels[7]");
  EXPECT_EQ(v.suppressed_total(), 1u);  // a path pattern cannot drop what was not kept

  ValidateRules by_file;
  by_file.ignore = {{"ROTATION_STEP_TOO_LARGE", "", "props/**"}};
  EXPECT_EQ(apply_rules("assets/props/lamp.glb", sample_findings(), by_file).count(Severity::warning), 0u);
  EXPECT_EQ(apply_rules("assets/chars/hero.glb", sample_findings(), by_file).count(Severity::warning), 2u);

  ValidateRules by_name;  // a pattern without a folder matches the file name anywhere
  by_name.ignore = {{"", "", "hero*.glb"}};
  EXPECT_TRUE(apply_rules("assets/chars/hero_01.glb", sample_findings(), by_name).findings.empty());
  EXPECT_TRUE(apply_rules("assets/chars/hero_01.glb", sample_findings(), by_name).passed(Severity::info));
}

TEST(FileValidation, PassedLooksAtTheThreshold) {
  Findings f;
  f.add("ROTATION_STEP_TOO_LARGE", "animations[0].channels[0]", "x");
  FileValidation v = apply_rules("a.glb", f, ValidateRules{});
  EXPECT_TRUE(v.passed(Severity::error));
  EXPECT_FALSE(v.passed(Severity::warning));
  EXPECT_FALSE(v.passed(Severity::info));
}

// ---- reports ---------------------------------------------------------------------------------

std::vector<FileValidation> two_files() {
  Findings bad;
  bad.add("ACCESSOR_ANIMATION_INPUT_NON_INCREASING", "animations[0].samplers[3].input",
          "key 5 (t=0.2) is not after key 4 (t=0.2)");
  bad.add("ROTATION_STEP_TOO_LARGE", "animations[0].channels[2]", "node \"Arm<1>\" & \"x\"");
  return {apply_rules("clips/good.glb", Findings{}, ValidateRules{}),
          apply_rules("clips/bad.glb", bad, ValidateRules{})};
}

TEST(ValidateReport, TextIsOneCompilerStyleLinePerFindingAndAVerdictPerFile) {
  const std::string text = format_text(two_files(), Severity::error);
  EXPECT_NE(text.find("clips/bad.glb: error: animations[0].samplers[3].input: key 5 (t=0.2) is not "
                      "after key 4 (t=0.2) [ACCESSOR_ANIMATION_INPUT_NON_INCREASING]\n"),
            std::string::npos) << text;
  EXPECT_NE(text.find("clips/good.glb: passed (0 errors, 0 warnings, 0 infos)\n"), std::string::npos) << text;
  EXPECT_NE(text.find("clips/bad.glb: FAILED (1 error, 1 warning, 0 infos)\n"), std::string::npos) << text;
  EXPECT_NE(text.find("2 files, 1 failed: 1 error, 1 warning, 0 infos\n"), std::string::npos) << text;
  // With warnings as errors, a warning-only file fails too.
  Findings warn;
  warn.add("ROTATION_STEP_TOO_LARGE", "animations[0].channels[2]", "x");
  std::vector<FileValidation> one = {apply_rules("w.glb", warn, ValidateRules{})};
  EXPECT_NE(format_text(one, Severity::warning).find("w.glb: FAILED"), std::string::npos);
  EXPECT_NE(format_text(one, Severity::error).find("w.glb: passed"), std::string::npos);
}

// The note on findings over the per-code cap counts what the text would list: infos only with
// list_infos.
TEST(ValidateReport, TextNoteCountsOnlyTheSeveritiesItLists) {
  Findings f(1);
  for (int i = 0; i < 6; ++i) f.add("REDUNDANT_KEYS", "animations[0].channels[1]", "keys");  // info
  for (int i = 0; i < 3; ++i) f.add("ROTATION_STEP_TOO_LARGE", "animations[0].channels[2]", "x");
  const std::vector<FileValidation> both = {apply_rules("a.glb", f, ValidateRules{})};
  EXPECT_NE(format_text(both, Severity::error, false).find("a.glb: note: 2 more findings"), std::string::npos)
      << format_text(both, Severity::error, false);
  EXPECT_NE(format_text(both, Severity::error, true).find("a.glb: note: 7 more findings"), std::string::npos)
      << format_text(both, Severity::error, true);

  Findings infos(1);
  for (int i = 0; i < 4; ++i) infos.add("REDUNDANT_KEYS", "animations[0].channels[1]", "keys");
  const std::vector<FileValidation> only = {apply_rules("b.glb", infos, ValidateRules{})};
  EXPECT_EQ(format_text(only, Severity::error, false).find("note:"), std::string::npos)
      << format_text(only, Severity::error, false);
  EXPECT_NE(format_text(only, Severity::error, true).find("b.glb: note: 3 more findings"), std::string::npos);
}

TEST(ValidateReport, FindingTextIsTheTextLineWithoutTheFile) {
  const Finding f{"NODE_LOOP", Severity::error, "nodes[3]", "3 -> 4 -> 3"};
  EXPECT_EQ(finding_text(f), "error: nodes[3]: 3 -> 4 -> 3 [NODE_LOOP]");
  const Finding whole{"FILE_UNREADABLE", Severity::error, "", "cannot open"};
  EXPECT_EQ(finding_text(whole), "error: cannot open [FILE_UNREADABLE]");
  Findings one;
  one.add("NODE_LOOP", "nodes[3]", "3 -> 4 -> 3");
  const std::vector<FileValidation> files = {apply_rules("x/a.glb", one, ValidateRules{})};
  EXPECT_NE(format_text(files, Severity::error).find("x/a.glb: error: nodes[3]: 3 -> 4 -> 3 [NODE_LOOP]\n"),
            std::string::npos);
}

TEST(ValidateReport, JsonHasTheSummaryAndEveryFinding) {
  const auto report = nlohmann::json::parse(format_json(two_files(), Severity::error));
  EXPECT_EQ(report["tool"], "skelpipe validate");
  EXPECT_EQ(report["fail_on"], "error");
  EXPECT_EQ(report["summary"]["files"], 2);
  EXPECT_EQ(report["summary"]["failed"], 1);
  EXPECT_EQ(report["summary"]["errors"], 1);
  EXPECT_EQ(report["summary"]["warnings"], 1);
  ASSERT_EQ(report["files"].size(), 2u);
  EXPECT_EQ(report["files"][0]["file"], "clips/good.glb");
  EXPECT_EQ(report["files"][0]["status"], "passed");
  EXPECT_EQ(report["files"][1]["status"], "failed");
  const auto& finding = report["files"][1]["findings"][1];
  EXPECT_EQ(finding["code"], "ROTATION_STEP_TOO_LARGE");
  EXPECT_EQ(finding["severity"], "warning");
  EXPECT_EQ(finding["path"], "animations[0].channels[2]");
  EXPECT_EQ(finding["message"], "node \"Arm<1>\" & \"x\"");
}

TEST(ValidateReport, JunitHasATestcasePerFileAndAFailureForFailingOnes) {
  const std::string xml = format_junit(two_files(), Severity::error);
  EXPECT_EQ(xml.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", 0), 0u);
  EXPECT_NE(xml.find("tests=\"2\" failures=\"1\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("<testcase classname=\"skelpipe.validate\" name=\"clips/good.glb\""), std::string::npos);
  EXPECT_NE(xml.find("<failure type=\"ACCESSOR_ANIMATION_INPUT_NON_INCREASING\""), std::string::npos);
  // Markup in names is escaped; the warning below fail_on goes to system-out, not the failure.
  EXPECT_NE(xml.find("node &quot;Arm&lt;1&gt;&quot; &amp; &quot;x&quot;"), std::string::npos) << xml;
  EXPECT_EQ(xml.find("Arm<1>"), std::string::npos);
  const auto out = xml.find("<system-out>");
  ASSERT_NE(out, std::string::npos);
  EXPECT_NE(xml.find("ROTATION_STEP_TOO_LARGE", out), std::string::npos);
}

TEST(ValidateReport, InvalidUtf8AndControlCharactersNeverReachTheReports) {
  Findings f;
  f.add("JOINT_NAME_MISMATCH", "nodes[0]", std::string("joint \"a\xff\xfe\x01z\xc3\xa9\xed\xa0\x80\""));
  std::vector<FileValidation> files = {apply_rules("x.glb", f, ValidateRules{})};
  const std::string text = format_text(files, Severity::error);
  EXPECT_NE(text.find("joint \"a\xEF\xBF\xBD\xEF\xBF\xBD?z\xc3\xa9\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD\""),
            std::string::npos) << text;  // é kept; 0xff, 0xfe, the surrogate's bytes replaced
  const auto report = nlohmann::json::parse(format_json(files, Severity::error));  // throws if invalid
  EXPECT_EQ(report["files"][0]["findings"][0]["code"], "JOINT_NAME_MISMATCH");
  const std::string xml = format_junit(files, Severity::error);
  EXPECT_EQ(xml.find('\x01'), std::string::npos);
  EXPECT_EQ(xml.find('\xff'), std::string::npos);
}

// ---- the stage -------------------------------------------------------------------------------

Result<std::unique_ptr<Stage>> make_stage(std::vector<std::pair<std::string, std::string>> options,
                                          const std::filesystem::path& base = {}) {
  class Source final : public OptionSource {
   public:
    Source(MapOptionSource map, std::filesystem::path base) : map_(std::move(map)), base_(std::move(base)) {}
    std::vector<std::string> names() const override { return map_.names(); }
    std::optional<Value> get(std::string_view n) const override { return map_.get(n); }
    std::string where() const override { return map_.where(); }
    std::filesystem::path base_dir() const override { return base_; }

   private:
    MapOptionSource map_;
    std::filesystem::path base_;
  };
  Source source(MapOptionSource(std::move(options), "test.yaml:3:5"), base);
  OptionReader in(&source, "validate");
  return validate_stage_info().make(in);
}

TEST(ValidateStage, DeclaresRulesFailOnAndEveryThreshold) {
  OptionReader describe(nullptr, "validate");
  ASSERT_TRUE(validate_stage_info().make(describe));
  std::set<std::string> names;
  for (const OptionDescription& d : describe.declared()) names.insert(d.name);
  for (const char* n : {"rules", "fail_on", "max_step_deg", "expect_fps", "max_joints",
                        "required_animations", "joint_name_pattern"})
    EXPECT_TRUE(names.count(n)) << n;
}

TEST(ValidateStage, LoadsItsRulesFileRelativeToThePipelineAndRejectsBadOnes) {
  TempDir dir;
  write(dir, "ok.yaml", "max_step_deg: 30\n");
  EXPECT_TRUE(make_stage({{"rules", "ok.yaml"}}, dir.path()));
  write(dir, "bad.yaml", "max_stp_deg: 30\n");
  auto bad = make_stage({{"rules", "bad.yaml"}}, dir.path());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message().find("bad.yaml:1:1"), std::string::npos) << bad.error().message();
  EXPECT_NE(bad.error().message().find("option 'rules'"), std::string::npos) << bad.error().message();
  auto missing = make_stage({{"rules", "nope.yaml"}}, dir.path());
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message().find("nope.yaml: cannot open"), std::string::npos);
  auto regex = make_stage({{"joint_name_pattern", "(["}});
  ASSERT_FALSE(regex);
  EXPECT_NE(regex.error().message().find("not a valid regular expression"), std::string::npos);
  auto fail_on = make_stage({{"fail_on", "warnings"}});
  ASSERT_FALSE(fail_on);
  EXPECT_NE(fail_on.error().message().find("did you mean \"warning\""), std::string::npos)
      << fail_on.error().message();
}

// A scene with one animation whose rotation turns 90 degrees between two keys: one
// ROTATION_STEP_TOO_LARGE warning under the default max_step_deg, none at 120.
Job job_with_a_big_step() {
  io::Asset asset;
  asset.path = "arm.glb";
  Node root;
  root.name = "root";
  asset.scene.nodes.push_back(root);
  Skin skin;
  skin.joints = {NodeId(0)};
  skin.inverse_bind_matrices = {Mat4(1.0)};
  asset.scene.skins.push_back(skin);
  asset.scene.nodes[0].skin = -1;
  Animation anim;
  anim.name = "turn";
  Sampler s;
  s.interpolation = Interpolation::linear;
  s.components = 4;
  s.times = {0.0, 1.0};
  const double h = std::sqrt(0.5);
  s.values = {0, 0, 0, 1, 0, 0, h, h};  // identity, then 90 degrees about z
  anim.samplers.push_back(s);
  anim.channels.push_back(Channel{NodeId(0), Path::rotation, 0});
  asset.scene.animations.push_back(anim);
  Job job;
  job.input = "arm.glb";
  job.asset = std::move(asset);
  return job;
}

TEST(ValidateStage, FailOnDecidesWhetherTheFileStops) {
  StageReport report;
  RunContext ctx{report, {}};
  Job job = job_with_a_big_step();
  auto lenient = make_stage({});
  ASSERT_TRUE(lenient);
  EXPECT_TRUE((*lenient)->run(job, ctx));  // a warning does not stop a file under fail_on: error
  ASSERT_FALSE(report.warnings.empty());
  EXPECT_EQ(report.warnings[0].code, "ROTATION_STEP_TOO_LARGE") << report.warnings[0].text();
  EXPECT_EQ(report.warnings[0].severity, Severity::warning);

  auto strict = make_stage({{"fail_on", "warning"}});
  ASSERT_TRUE(strict);
  Status s = (*strict)->run(job, ctx);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message().find("ROTATION_STEP_TOO_LARGE at animations[0].channels[0]"),
            std::string::npos) << s.error().message();

  auto relaxed = make_stage({{"fail_on", "warning"}, {"max_step_deg", "120"}});
  ASSERT_TRUE(relaxed);
  EXPECT_TRUE((*relaxed)->run(job, ctx));  // the stage's own option sets the threshold

  Job empty;
  auto never = make_stage({{"fail_on", "never"}});
  ASSERT_TRUE(never);
  EXPECT_FALSE((*never)->run(empty, ctx));  // no asset: put `load` first
}

}  // namespace
}  // namespace skelpipe
