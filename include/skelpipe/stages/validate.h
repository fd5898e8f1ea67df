// Stage and verb `validate`: a CI gate for skinned and animated assets.
//
// Three layers of checks, one catalogue of codes (model/finding.h):
//  - structure (io/gltf_checks.h): references, node hierarchy, skins, JOINTS_n/WEIGHTS_n,
//    samplers, as the Khronos glTF-Validator checks them, under its codes;
//  - animation quality (check_quality below), on the Scene: hemisphere flips, large steps,
//    redundant keys, keys off the expected rate, animated joint scale and bone length, inverse bind
//    matrices against the rest pose, channels on non-joint nodes inside a skinned hierarchy, a rig
//    whose size says it is not in metres;
//  - project policy from the rules: clip durations, required animations, joint count, names.
// Rules (thresholds, severity overrides, ignores) come from a YAML rules file or the stage's own
// options; each rule is declared once (read_rule_options) for both.
#pragma once

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/model/finding.h"
#include "skelpipe/model/scene.h"
#include "skelpipe/stages/option_reader.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {

struct ValidateRules {
  // Quality thresholds.
  double max_step_deg = 60;             // ROTATION_STEP_TOO_LARGE above this between two keys
  int redundant_run = 3;                // REDUNDANT_KEYS for runs of at least this many equal keys
  double expect_fps = 0;                // KEYS_OFF_RATE when > 0
  double bone_length_tolerance_m = 1e-3;  // BONE_LENGTH_ANIMATED above this change (m)
  double ibm_tolerance_m = 1e-3;        // SKIN_IBM_REST_MISMATCH above this offset (m)...
  double ibm_tolerance_deg = 0.5;       // ...or this rotation (deg)
  // RIG_SIZE_IMPLAUSIBLE outside [min, max] of skeleton_height() (sample/pose.h) in model units,
  // which glTF says are metres: a rig in centimetres stands 100 times too tall. 0: that side is
  // not checked.
  double min_rig_height_m = 0.01;
  double max_rig_height_m = 20;
  // Policy; 0 / empty: not checked.
  double min_duration_s = 0;
  double max_duration_s = 0;
  int max_joints = 0;
  std::vector<std::string> required_animations;
  std::string joint_name_pattern;       // ECMAScript regex the whole name must match
  std::string animation_name_pattern;

  // What to do with findings: severity overrides (nullopt: the check is off) and ignores.
  struct Override {
    std::string code;
    std::optional<Severity> severity;
  };
  struct Ignore {
    std::string code;  // empty: any code
    std::string path;  // glob on the finding's glTF path ("nodes[1*]"); empty: any
    std::string file;  // glob on the file path ("**/props/*.glb"); empty: any
  };
  std::vector<Override> severity;
  std::vector<Ignore> ignore;
};

// Declares and reads every threshold and policy option of ValidateRules (not severity/ignore).
// One declaration serves the rules file, the stage options and `skelpipe stages validate`.
void read_rule_options(OptionReader& in, ValidateRules& rules);
// Declares and reads `severity` (a map of check codes to error | warning | info | off) and
// `ignore` (a list of codes or of maps with code, path, file), appending to `rules`: nested
// options of the one option mechanism, so the rules file and the stage's own options read them
// alike, with positions and did-you-mean inside each entry.
void read_rule_lists(OptionReader& in, ValidateRules& rules);

// Loads a rules file (YAML): `version`, every option of read_rule_options (the keys
// `skelpipe stages validate` lists but the stage's own `rules` and `fail_on`), `severity` and
// `ignore`:
//   version: 1
//   max_step_deg: 45
//   max_rig_height_m: 3
//   expect_fps: 30
//   required_animations: [idle, walk]
//   severity: { REDUNDANT_KEYS: off, KEYS_OFF_RATE: error }
//   ignore:
//     - { code: JOINT_SCALE_ANIMATED, file: "props/**" }
// Errors (config errors, exit 2) name the file, line and column.
Result<ValidateRules> load_rules(const std::filesystem::path& file);

// The quality and policy checks on the asset's Scene. Paths name glTF indices
// ("animations[0].channels[3]", "nodes[5]", "skins[0]") as in the source file (an animation's
// Animation::source_index, a channel's io::source_channel_index); messages name nodes and
// animations by name, keys by index and time. An asset built in code (no source) works too.
void check_quality(const io::Asset& asset, const ValidateRules& rules, Findings& findings);

// The findings of one file after the rules: severities overridden, ignored ones removed.
struct FileValidation {
  std::filesystem::path file;
  std::vector<Finding> findings;
  // Findings over the per-code cap (Findings): counted, not kept, by severity (info, warning,
  // error) after the rules; an ignore with a `path` cannot apply to them.
  std::size_t suppressed[3] = {0, 0, 0};
  double seconds = 0;  // wall time of the checks
  // Findings of `severity`, kept and suppressed.
  std::size_t count(Severity severity) const;
  std::size_t suppressed_total() const { return suppressed[0] + suppressed[1] + suppressed[2]; }
  bool passed(Severity fail_on) const;  // no finding at or above fail_on
};

FileValidation apply_rules(const std::filesystem::path& file, const Findings& findings,
                           const ValidateRules& rules);

// Reads and checks one file (structure, then quality when the Scene could be built).
FileValidation validate_file(const std::filesystem::path& file, const ValidateRules& rules);
// Checks an asset already read (the stage).
FileValidation validate_asset(const io::Asset& asset, const ValidateRules& rules);

// Reports over many files, in file order; a file fails with a finding at or above `fail_on`.
// Text is for people (one compiler-style line per finding, a verdict per file, a summary); JSON
// for programs; JUnit XML for CI servers (a testcase per file, its failing findings in one
// <failure>, the others in <system-out>).
// Text lists infos only with `list_infos` (they are counted either way); its note on findings
// over the per-code cap counts only those of the severities it lists.
std::string format_text(std::span<const FileValidation> files, Severity fail_on,
                        bool list_infos = true);
std::string format_json(std::span<const FileValidation> files, Severity fail_on);
std::string format_junit(std::span<const FileValidation> files, Severity fail_on);

// One finding as the text report prints it, without the file: "SEVERITY: PATH: MESSAGE [CODE]"
// (no "PATH: " for a finding about the whole file). The stage reports each finding so (in its
// StageReport warnings; `run` prints them as "FILE: " + this, as the verb does).
std::string finding_text(const Finding& finding);


}  // namespace skelpipe
