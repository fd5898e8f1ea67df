#include "stages/yaml_options.h"

#include <yaml-cpp/depthguard.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

namespace skelpipe {

std::string yaml_position(const std::filesystem::path& file, const YAML::Mark& mark) {
  if (mark.is_null()) return file.string();
  return file.string() + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

std::string yaml_error_text(const YAML::Exception& e) {
  if (const auto* deep = dynamic_cast<const YAML::DeepRecursion*>(&e))
    return "nested at least " + std::to_string(deep->depth()) +
           " levels deep, past the YAML reader's limit (no skelpipe file needs more than a few)";
  return e.msg;
}

Result<YAML::Node> load_yaml_file(const std::filesystem::path& file, std::string_view what) {
  std::ifstream in(file);
  if (!in) return fail(file.string(), ": cannot open ", what);
  std::stringstream text;
  text << in.rdbuf();
  try {
    return YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    return fail(yaml_position(file, e.mark), ": invalid YAML: ", yaml_error_text(e));
  }
}

std::vector<Error> duplicate_keys(const std::filesystem::path& file, const YAML::Node& map) {
  std::vector<Error> out;
  if (!map.IsMap()) return out;
  std::set<std::string> seen;
  for (const auto& kv : map) {
    std::string key = kv.first.as<std::string>();
    if (!seen.insert(key).second)
      out.push_back(fail(yaml_position(file, kv.first.Mark()), ": `", key, "` is given twice"));
  }
  return out;
}

Status check_unique_keys(const std::filesystem::path& file, const YAML::Node& map) {
  std::vector<Error> errors = duplicate_keys(file, map);
  if (errors.empty()) return Status::ok();
  return errors.front();
}

YamlOptionSource::YamlOptionSource(std::filesystem::path file, YAML::Node map, std::string where,
                                   std::vector<OptionValueOverride> overrides,
                                   std::vector<std::string> skip)
    : file_(std::move(file)),
      map_(std::move(map)),
      where_(std::move(where)),
      overrides_(std::move(overrides)),
      skip_(std::move(skip)) {}

bool YamlOptionSource::skipped(const std::string& key) const {
  return std::find(skip_.begin(), skip_.end(), key) != skip_.end();
}

std::vector<std::string> YamlOptionSource::names() const {
  std::vector<std::string> out;
  if (map_.IsMap())
    for (const auto& kv : map_)
      if (std::string key = kv.first.as<std::string>(); !skipped(key)) out.push_back(key);
  for (const OptionValueOverride& o : overrides_)
    if (std::find(out.begin(), out.end(), o.option) == out.end()) out.push_back(o.option);
  return out;
}

std::optional<OptionSource::Value> YamlOptionSource::get(std::string_view name) const {
  for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it)
    if (it->option == name) {
      auto v = MapOptionSource({{it->option, it->value}}, "").get(name);
      if (v) v->where = v->key_where = it->where;
      return v;
    }
  if (!map_.IsMap()) return std::nullopt;
  for (const auto& kv : map_) {
    if (kv.first.as<std::string>() != name || skipped(kv.first.as<std::string>())) continue;
    const YAML::Node& node = kv.second;
    Value v;
    v.where = yaml_position(file_, node.Mark());
    v.key_where = yaml_position(file_, kv.first.Mark());
    if (node.IsNull()) {
      v.null = true;
    } else if (node.IsScalar()) {
      v.text = node.Scalar();
    } else if (node.IsSequence()) {
      v.kind = Value::Kind::list;
      for (const YAML::Node& item : node) {
        if (!item.IsScalar()) {
          v.kind = Value::Kind::other;
          break;
        }
        v.items.push_back(item.Scalar());
      }
    } else {
      v.kind = Value::Kind::other;
    }
    return v;
  }
  return std::nullopt;
}

}  // namespace skelpipe
