#include "skelpipe/pipeline/config.h"

#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "skelpipe/pipeline/inputs.h"
#include "stages/yaml_options.h"

namespace skelpipe {
namespace {

std::string position(const std::filesystem::path& file, const YAML::Mark& mark) {
  return yaml_position(file, mark);
}

const std::set<std::string>& top_level_keys() {
  static const std::set<std::string> keys = {"version", "inputs", "output", "on_error", "overwrite",
                                             "stages"};
  return keys;
}

Result<std::vector<std::string>> string_list(const std::filesystem::path& file, const YAML::Node& node,
                                             const char* key) {
  std::vector<std::string> out;
  if (node.IsScalar()) return std::vector<std::string>{node.Scalar()};
  if (!node.IsSequence())
    return fail(position(file, node.Mark()), ": `", key, "` must be a string or a list of strings");
  for (const YAML::Node& item : node) {
    if (!item.IsScalar())
      return fail(position(file, item.Mark()), ": `", key, "` entries must be strings");
    out.push_back(item.Scalar());
  }
  return out;
}

}  // namespace

Result<OptionOverride> parse_override(std::string_view text) {
  std::size_t dot = text.find('.'), eq = text.find('=');
  if (dot == std::string_view::npos || eq == std::string_view::npos || dot > eq || dot == 0 ||
      eq == dot + 1)
    return fail("--set ", text, ": expected STAGE.OPTION=VALUE (e.g. resample.fps=30)");
  return OptionOverride{std::string(text.substr(0, dot)), std::string(text.substr(dot + 1, eq - dot - 1)),
                        std::string(text.substr(eq + 1))};
}

Result<Pipeline> load_pipeline(const std::filesystem::path& file, const StageRegistry& registry,
                               std::span<const OptionOverride> overrides) {
  const std::string name = file.string();
  std::ifstream in(file);
  if (!in) return fail(name, ": cannot open the pipeline file");
  std::stringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    return fail(position(file, e.mark), ": invalid YAML: ", e.msg);
  }
  if (!root.IsMap()) return fail(position(file, root.Mark()), ": a pipeline file is a YAML mapping (version, inputs, output, stages)");

  Pipeline p;
  p.file = file;
  try {
    if (Status s = check_unique_keys(file, root); !s) return s.error();
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      if (!top_level_keys().count(key)) {
        std::vector<std::string> keys(top_level_keys().begin(), top_level_keys().end());
        std::string hint = did_you_mean(key, keys);
        return fail(position(file, kv.first.Mark()), ": unknown key `", key, "`",
                    hint.empty() ? "" : " (did you mean `" + hint + "`?)");
      }
    }
    const YAML::Node version = root["version"];
    if (!version) return fail(position(file, root.Mark()), ": missing `version: 1`");
    if (!version.IsScalar() || version.Scalar() != "1")
      return fail(position(file, version.Mark()), ": `version` must be 1 (the only pipeline format so far)");

    if (const YAML::Node inputs = root["inputs"]) {
      auto list = string_list(file, inputs, "inputs");
      if (!list) return list.error();
      p.inputs = std::move(*list);
      p.inputs_where = position(file, inputs.Mark());
    }
    if (const YAML::Node output = root["output"]) {
      if (!output.IsScalar()) return fail(position(file, output.Mark()), ": `output` must be a string");
      p.output = output.Scalar();
      p.output_where = position(file, output.Mark());
      if (Status s = check_output_extension(p.output, "`output`"); !s) return s.error().at(p.output_where);
    }
    if (const YAML::Node on_error = root["on_error"]) {
      std::string v = on_error.IsScalar() ? on_error.Scalar() : "";
      if (v == "stop") p.on_error = OnError::stop;
      else if (v == "continue") p.on_error = OnError::continue_on;
      else return fail(position(file, on_error.Mark()), ": `on_error` must be stop or continue");
    }
    if (const YAML::Node overwrite = root["overwrite"]) {
      bool ok = overwrite.IsScalar() && (overwrite.Scalar() == "true" || overwrite.Scalar() == "false");
      if (!ok) return fail(position(file, overwrite.Mark()), ": `overwrite` must be true or false");
      p.overwrite = overwrite.Scalar() == "true";
    }

    const YAML::Node stages = root["stages"];
    if (!stages) return fail(position(file, root.Mark()), ": missing `stages` (a list, starting with `- load: {}`)");
    if (!stages.IsSequence() || stages.size() == 0)
      return fail(position(file, stages.Mark()), ": `stages` must be a non-empty list");
    std::set<std::string> used;
    for (const YAML::Node& entry : stages) {
      const std::string where = position(file, entry.Mark());
      std::string stage_name;
      YAML::Node options;
      if (entry.IsScalar()) {
        stage_name = entry.Scalar();
      } else if (entry.IsMap() && entry.size() == 1) {
        auto kv = *entry.begin();
        stage_name = kv.first.as<std::string>();
        options = kv.second;
        if (options && !options.IsNull() && !options.IsMap())
          return fail(position(file, options.Mark()), ": options of stage '", stage_name,
                      "' must be a mapping, e.g. `- ", stage_name, ": { key: value }`");
      } else {
        return fail(where, ": each stage is `- NAME: { options }`");
      }
      if (Status s = check_unique_keys(file, options); !s) return s.error();
      const StageInfo* info = registry.find(stage_name);
      if (!info) {
        std::string hint = did_you_mean(stage_name, registry.names());
        std::string list;
        for (const std::string& n : registry.names()) list += (list.empty() ? "" : ", ") + n;
        return fail(where, ": unknown stage '", stage_name, "'",
                    hint.empty() ? "" : " (did you mean '" + hint + "'?)", "; stages: ", list);
      }
      used.insert(stage_name);
      std::vector<OptionValueOverride> stage_overrides;
      for (const OptionOverride& o : overrides)
        if (o.stage == stage_name)
          stage_overrides.push_back({o.option, o.value, "--set " + o.stage + "." + o.option});
      YamlOptionSource source(file, options, where, std::move(stage_overrides));
      OptionReader reader(&source, stage_name);
      auto stage = info->make(reader);
      if (!stage) return stage.error();
      if (Status s = reader.finish(); !s) return s.error();
      p.stages.push_back({stage_name, std::move(*stage), where, reader.effective(), reader.named_files()});
    }
    if (p.stages.front().name != "load")
      return fail(p.stages.front().where, ": the first stage must be `load`, got '", p.stages.front().name, "'");
    for (std::size_t i = 1; i < p.stages.size(); ++i)
      if (p.stages[i].name == "load") return fail(p.stages[i].where, ": `load` may only be the first stage");
    const bool writes = used.count("write") > 0;
    if (writes && p.output.empty()) {
      auto write = std::find_if(p.stages.begin(), p.stages.end(), [](const StageInstance& st) { return st.name == "write"; });
      return fail(write->where, ": stage `write` but the pipeline has no `output` template");
    }
    if (!writes && !p.output.empty())
      return fail(p.output_where, ": `output` is set but no stage writes it (add `- write: {}`)");
    for (const OptionOverride& o : overrides)
      if (!used.count(o.stage))
        return fail("--set ", o.stage, ".", o.option, ": the pipeline has no stage '", o.stage, "'");
  } catch (const YAML::Exception& e) {
    return fail(position(file, e.mark), ": ", e.msg);
  }
  return p;
}

}  // namespace skelpipe
