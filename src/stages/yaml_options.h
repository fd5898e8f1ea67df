// Options read from a YAML map (a pipeline stage's options, a validate rules file), with
// positions file:line:col for every error. Private to skelpipe_core: the only yaml-cpp users are
// this and src/pipeline/config.cc.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "skelpipe/error.h"
#include "skelpipe/stages/option_reader.h"

namespace skelpipe {

// "file:line:col" for a node of `file` (just the file when yaml-cpp has no mark).
std::string yaml_position(const std::filesystem::path& file, const YAML::Mark& mark);

// What a yaml-cpp exception says, for "FILE:LINE:COL: invalid YAML: <this>". yaml-cpp stops a
// document nested deeper than its depth limit with the text "bad file" (the message it passes to
// its depth guard); that one is named for what it is.
std::string yaml_error_text(const YAML::Exception& e);

// The YAML document of `file` (`what` names it in the errors: "the pipeline file"): "FILE: cannot
// open the pipeline file", or "FILE:LINE:COL: invalid YAML: ...".
Result<YAML::Node> load_yaml_file(const std::filesystem::path& file, std::string_view what);

// yaml-cpp keeps one of two equal keys without a word; a file with both is a mistake worth
// naming at the second one. duplicate_keys: one error per repeated key (empty for a non-map);
// check_unique_keys: the first of them.
std::vector<Error> duplicate_keys(const std::filesystem::path& file, const YAML::Node& map);
Status check_unique_keys(const std::filesystem::path& file, const YAML::Node& map);

// An option given outside the file (--set STAGE.OPTION=VALUE), which wins over the file's.
struct OptionValueOverride {
  std::string option, value, where;
};

// Inner maps (and maps inside lists) are YamlOptionSources of their own, positioned in the same
// file; `--set` overrides with dotted names ("solver.max_iterations") reach into them.
class YamlOptionSource final : public OptionSource {
 public:
  // `skip`: keys of `map` that are not options (read by the caller).
  YamlOptionSource(std::filesystem::path file, YAML::Node map, std::string where,
                   std::vector<OptionValueOverride> overrides = {},
                   std::vector<std::string> skip = {});
  std::vector<std::string> names() const override;
  std::optional<Value> get(std::string_view name) const override;
  std::string where() const override { return where_; }
  std::filesystem::path base_dir() const override { return file_.parent_path(); }
  std::vector<Error> problems() const override;  // keys given twice
  std::vector<Error> override_problems() const override;  // dotted overrides into a scalar / list

 private:
  bool skipped(const std::string& key) const;
  // A YAML value as an option value: inner maps and the maps among a list's elements become
  // sources of their own (with `inner`, the overrides of their keys).
  Value value_of(const YAML::Node& node, std::vector<OptionValueOverride> inner) const;
  std::filesystem::path file_;
  YAML::Node map_;
  std::string where_;
  std::vector<OptionValueOverride> overrides_;
  std::vector<std::string> skip_;
};

}  // namespace skelpipe
