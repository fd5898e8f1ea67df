// Stage `validate`: rules, the order of the checks, and the stage itself. The checks are in
// io/gltf_checks.cc (structure) and validate_quality.cc (quality and policy); the reports in
// validate_report.cc.
#include "skelpipe/stages/validate.h"

#include <algorithm>
#include <chrono>
#include <regex>

#include "skelpipe/io/gltf_checks.h"
#include "skelpipe/util/counted.h"
#include "skelpipe/util/glob.h"
#include "stages/yaml_options.h"

namespace skelpipe {
namespace {

// What one option's range cannot say: a pattern must compile, the rig height range must not be
// empty. The error points at the option.
Status check_rules(const OptionReader& in, const ValidateRules& rules) {
  if (rules.min_rig_height_m > 0 && rules.max_rig_height_m > 0 &&
      !(rules.min_rig_height_m < rules.max_rig_height_m))
    return in.error(in.given("min_rig_height_m") ? "min_rig_height_m" : "max_rig_height_m",
                    fail("min_rig_height_m ", rules.min_rig_height_m, " must be below max_rig_height_m ",
                         rules.max_rig_height_m).message());
  for (auto [name, pattern] : {std::pair<std::string_view, const std::string*>{"joint_name_pattern", &rules.joint_name_pattern},
                               {"animation_name_pattern", &rules.animation_name_pattern}}) {
    if (pattern->empty()) continue;
    try {
      std::regex re(*pattern, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      return in.error(name, std::string("\"") + *pattern + "\" is not a valid regular expression (" +
                                e.what() + ")");
    }
  }
  return Status::ok();
}

std::vector<std::string> catalogue_codes() {
  std::vector<std::string> codes;
  for (const CheckInfo& c : checks()) codes.emplace_back(c.code);
  return codes;
}

// `code`, checked against the catalogue ("did you mean" for a typo).
Status check_code(const std::string& code, const std::string& where) {
  if (find_check(code)) return Status::ok();
  std::string hint = did_you_mean(code, catalogue_codes());
  return fail(where, ": unknown check code '", code, "'",
              hint.empty() ? std::string("; `skelpipe validate --list-checks` lists them")
                           : " (did you mean '" + hint + "'?)");
}

bool ignored(const ValidateRules& rules, const std::filesystem::path& file, const Finding& f) {
  const std::string generic = file.generic_string();
  for (const ValidateRules::Ignore& ig : rules.ignore) {
    if (!ig.code.empty() && ig.code != f.code) continue;
    if (!ig.path.empty() && !wildcard_match(ig.path, f.path)) continue;
    // A file pattern without a folder matches the file name in any folder, like .gitignore.
    if (!ig.file.empty() && !glob_match(ig.file, generic) &&
        !(ig.file.find('/') == std::string::npos && glob_match(ig.file, file.filename().string())) &&
        !glob_match("**/" + ig.file, generic))
      continue;
    return true;
  }
  return false;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class ValidateStage final : public Stage {
 public:
  ValidateStage(ValidateRules rules, std::optional<Severity> fail_on)
      : rules_(std::move(rules)), fail_on_(fail_on) {}

  Status run(Job& job, RunContext& ctx) const override {
    if (!job.asset) return fail("validate: no asset loaded (put `load` before `validate`)");
    FileValidation v = validate_asset(*job.asset, rules_);
    ctx.report.figures.push_back({"errors", static_cast<double>(v.count(Severity::error)), ""});
    ctx.report.figures.push_back({"warnings", static_cast<double>(v.count(Severity::warning)), ""});
    ctx.report.figures.push_back({"infos", static_cast<double>(v.count(Severity::info)), ""});
    for (const Finding& f : v.findings) ctx.report.warnings.push_back({f.code, f.severity, f.path, std::nullopt, f.message});
    if (!fail_on_ || v.passed(*fail_on_)) return Status::ok();
    const auto first = std::find_if(v.findings.begin(), v.findings.end(),
                                    [&](const Finding& f) { return f.severity >= *fail_on_; });
    const std::string counts = counted(v.count(Severity::error), "error") + ", " +
                               counted(v.count(Severity::warning), "warning") + " (fail_on: " +
                               std::string(to_string(*fail_on_)) + ")";
    // Every listed one may be ignored (by path) while findings past the per-code cap, which have
    // no path to match, still count.
    if (first == v.findings.end())
      return fail("validate: ", counts, "; all of them past the per-code listing cap");
    return fail("validate: ", counts, "; first: ", first->code, " at ",
                first->path.empty() ? std::string("the file") : first->path, ": ", first->message);
  }

 private:
  ValidateRules rules_;
  std::optional<Severity> fail_on_;  // nullopt: never fail
};

}  // namespace

void read_rule_options(OptionReader& in, ValidateRules& r) {
  in.read("max_step_deg", r.max_step_deg,
          {.doc = "ROTATION_STEP_TOO_LARGE above this rotation between two neighbouring keys",
           .unit = "deg", .min = 0, .max = 180, .min_exclusive = true});
  in.read("redundant_run", r.redundant_run,
          {.doc = "REDUNDANT_KEYS for a run of at least this many identical keys", .min = 3});
  in.read("expect_fps", r.expect_fps,
          {.doc = "KEYS_OFF_RATE for key times off this frame rate; 0: not checked", .unit = "Hz",
           .min = 0, .max = 10000});
  in.read("bone_length_tolerance_m", r.bone_length_tolerance_m,
          {.doc = "BONE_LENGTH_ANIMATED above this change of a non-root joint's offset", .unit = "m",
           .min = 0, .min_exclusive = true});
  in.read("ibm_tolerance_m", r.ibm_tolerance_m,
          {.doc = "SKIN_IBM_REST_MISMATCH above this offset between bind and rest pose", .unit = "m",
           .min = 0, .min_exclusive = true});
  in.read("ibm_tolerance_deg", r.ibm_tolerance_deg,
          {.doc = "SKIN_IBM_REST_MISMATCH above this rotation between bind and rest pose",
           .unit = "deg", .min = 0, .max = 180, .min_exclusive = true});
  in.read("min_rig_height_m", r.min_rig_height_m,
          {.doc = "RIG_SIZE_IMPLAUSIBLE below this rest-pose height of the joints; 0: not checked",
           .unit = "m", .min = 0});
  in.read("max_rig_height_m", r.max_rig_height_m,
          {.doc = "RIG_SIZE_IMPLAUSIBLE above this rest-pose height (a rig in centimetres); 0: not "
                  "checked", .unit = "m", .min = 0});
  in.read("min_duration_s", r.min_duration_s,
          {.doc = "ANIMATION_TOO_SHORT below this clip length; 0: not checked", .unit = "s", .min = 0});
  in.read("max_duration_s", r.max_duration_s,
          {.doc = "ANIMATION_TOO_LONG above this clip length; 0: not checked", .unit = "s", .min = 0});
  in.read("max_joints", r.max_joints,
          {.doc = "SKIN_TOO_MANY_JOINTS above this many joints in a skin; 0: not checked", .min = 0});
  in.read("required_animations", r.required_animations,
          {.doc = "ANIMATION_MISSING for each of these animation names the file lacks"});
  in.read("joint_name_pattern", r.joint_name_pattern,
          {.doc = "JOINT_NAME_MISMATCH for joint names this regular expression does not match whole"});
  in.read("animation_name_pattern", r.animation_name_pattern,
          {.doc = "ANIMATION_NAME_MISMATCH for animation names it does not match whole"});
}

void read_rule_lists(OptionReader& in, ValidateRules& r) {
  in.read_map("severity", {.doc = "severity overrides, CHECK_CODE: error | warning | info | off (the last "
                                  "override of a code wins)"},
              [&](OptionReader& codes) {
                // The keys are check codes, not declared names: each one given is read as an option.
                std::vector<std::string> given = codes.given_names();
                if (codes.describing_only()) given = {"CHECK_CODE"};
                for (const std::string& code : given) {
                  std::string value;
                  codes.read(code, value, {.doc = "the severity of the findings of this check; off: not reported",
                                           .choices = {"error", "warning", "info", "off"}});
                  if (codes.describing_only()) continue;
                  if (Status s = check_code(code, codes.key_position(code)); !s) {
                    codes.add_error(s.error());
                    continue;
                  }
                  ValidateRules::Override o{code, std::nullopt};
                  if (value == "error") o.severity = Severity::error;
                  else if (value == "warning") o.severity = Severity::warning;
                  else if (value == "info") o.severity = Severity::info;
                  if (value == "off" || o.severity) r.severity.push_back(std::move(o));
                }
              });
  in.read_list(
      "ignore", {.doc = "findings to drop: a check code, or a map of code, path and file (at least one)"},
      [&](OptionReader& item, std::size_t) {
        ValidateRules::Ignore ignore;
        item.read("code", ignore.code, {.doc = "the check's code; empty: any"});
        item.read("path", ignore.path, {.doc = "glob on the finding's glTF path (\"nodes[1*]\"); empty: any"});
        item.read("file", ignore.file, {.doc = "glob on the file path (\"**/props/*.glb\"); empty: any"});
        if (item.describing_only()) return;
        if (ignore.code.empty() && ignore.path.empty() && ignore.file.empty())
          return item.add_error(fail(item.where(), ": an ignore entry needs at least one of code, path, file"));
        if (!ignore.code.empty())
          if (Status s = check_code(ignore.code, item.where()); !s) return item.add_error(s.error());
        r.ignore.push_back(std::move(ignore));
      },
      "code");
}

Result<ValidateRules> load_rules(const std::filesystem::path& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    return fail(file.string(), ": cannot open the rules file");
  } catch (const YAML::Exception& e) {
    return fail(yaml_position(file, e.mark), ": invalid YAML: ", yaml_error_text(e));
  }
  ValidateRules rules;
  try {
    if (root.IsNull()) return rules;  // an empty file: the defaults
    if (!root.IsMap())
      return fail(yaml_position(file, root.Mark()), ": a rules file is a map of rules (version: 1, max_step_deg: ...)");
    if (Status s = check_unique_keys(file, root); !s) return s.error();
    YamlOptionSource source(file, root, file.string());
    OptionReader in(&source, "validate");
    int version = 1;
    in.read("version", version, {.doc = "the rules file's format"});
    if (version != 1) in.add_error(in.error("version", "`version` must be 1"));
    read_rule_options(in, rules);
    read_rule_lists(in, rules);
    if (Status s = in.finish(); !s) return s.error();
    if (Status s = check_rules(in, rules); !s) return s.error();
  } catch (const YAML::Exception& e) {
    return fail(yaml_position(file, e.mark), ": ", e.msg);
  }
  return rules;
}

std::size_t FileValidation::count(Severity severity) const {
  return suppressed[static_cast<int>(severity)] +
         static_cast<std::size_t>(std::count_if(findings.begin(), findings.end(),
                                                [&](const Finding& f) { return f.severity == severity; }));
}

bool FileValidation::passed(Severity fail_on) const {
  for (int s = static_cast<int>(fail_on); s <= static_cast<int>(Severity::error); ++s)
    if (count(static_cast<Severity>(s))) return false;
  return true;
}

FileValidation apply_rules(const std::filesystem::path& file, const Findings& findings,
                           const ValidateRules& rules) {
  // The severity of `code` under the rules; nullopt when the check is off.
  auto severity_of = [&](const std::string& code, Severity given) -> std::optional<Severity> {
    std::optional<Severity> s = given;
    for (const ValidateRules::Override& o : rules.severity)  // the last override of a code wins
      if (o.code == code) s = o.severity;
    return s;
  };
  FileValidation out;
  out.file = file;
  for (Finding f : findings.all()) {
    auto severity = severity_of(f.code, f.severity);
    if (!severity) continue;
    f.severity = *severity;
    if (ignored(rules, file, f)) continue;
    out.findings.push_back(std::move(f));
  }
  for (const CheckInfo& check : checks()) {
    const std::size_t n = findings.suppressed(check.code);
    if (!n) continue;
    Finding unseen{std::string(check.code), check.severity, "", ""};
    auto severity = severity_of(unseen.code, check.severity);
    if (!severity) continue;
    unseen.severity = *severity;
    if (ignored(rules, file, unseen)) continue;  // by code or file; a path pattern needs the path
    out.suppressed[static_cast<int>(*severity)] += n;
  }
  return out;
}

FileValidation validate_file(const std::filesystem::path& file, const ValidateRules& rules) {
  const auto start = std::chrono::steady_clock::now();
  Findings findings;
  std::optional<io::Asset> asset = io::read_and_check(file, findings);
  if (asset) check_quality(*asset, rules, findings);
  FileValidation v = apply_rules(file, findings, rules);
  v.seconds = seconds_since(start);
  return v;
}

FileValidation validate_asset(const io::Asset& asset, const ValidateRules& rules) {
  const auto start = std::chrono::steady_clock::now();
  Findings findings;
  io::check_structure(asset, findings);
  check_quality(asset, rules, findings);  // the Scene exists, whatever the structure says
  FileValidation v = apply_rules(asset.path, findings, rules);
  v.seconds = seconds_since(start);
  return v;
}

StageInfo validate_stage_info() {
  return {"validate",
          "Check structure and animation quality (skelpipe validate --list-checks); stop the file "
          "on findings at or above fail_on.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            std::string rules_file, fail_on = "error";
            in.read("rules", rules_file,
                    {.doc = "rules file (YAML): thresholds, severity overrides, ignores; relative "
                            "to the pipeline file"});
            in.read("fail_on", fail_on,
                    {.doc = "stop the file when a finding is at least this severe",
                     .choices = {"error", "warning", "info", "never"}});
            ValidateRules rules;
            if (!rules_file.empty() && !in.describing_only()) {
              auto loaded = load_rules(in.resolve(rules_file));
              if (!loaded) return in.error("rules", loaded.error().message());
              rules = std::move(*loaded);
            }
            read_rule_options(in, rules);  // options given here win over the rules file
            read_rule_lists(in, rules);    // and add to its severity overrides and ignores
            if (Status s = in.finish(); !s) return s.error();
            if (Status s = check_rules(in, rules); !s) return s.error();
            std::optional<Severity> threshold;
            if (fail_on == "error") threshold = Severity::error;
            else if (fail_on == "warning") threshold = Severity::warning;
            else if (fail_on == "info") threshold = Severity::info;
            return std::unique_ptr<Stage>(std::make_unique<ValidateStage>(std::move(rules), threshold));
          }};
}

}  // namespace skelpipe
