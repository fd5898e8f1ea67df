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
  for (const OptionValueOverride& o : overrides_) {
    std::string top = o.option.substr(0, o.option.find('.'));  // "solver.method": option `solver`
    if (std::find(out.begin(), out.end(), top) == out.end()) out.push_back(top);
  }
  return out;
}

std::vector<Error> YamlOptionSource::problems() const { return duplicate_keys(file_, map_); }

std::vector<Error> YamlOptionSource::override_problems() const {
  std::vector<Error> out;
  if (!map_.IsMap()) return out;
  for (const OptionValueOverride& o : overrides_) {
    const std::size_t dot = o.option.find('.');
    if (dot == std::string::npos) continue;
    const std::string top = o.option.substr(0, dot);
    for (const auto& kv : map_) {
      if (kv.first.as<std::string>() != top || skipped(top)) continue;
      const YAML::Node& given = kv.second;
      if (given.IsMap() || given.IsNull() || !given.IsDefined()) break;  // value_of reaches into these
      out.push_back(fail(o.where, ": cannot set '", o.option, "' to \"", o.value, "\": option '", top,
                         "' is a ", given.IsSequence() ? "list" : "scalar", " in the file (",
                         yaml_position(file_, given.Mark()), "), not a map"));
      break;
    }
  }
  return out;
}

OptionSource::Value YamlOptionSource::value_of(const YAML::Node& node, std::vector<OptionValueOverride> inner) const {
  Value v;
  v.where = yaml_position(file_, node.Mark());
  if (node.IsMap() || (!node.IsDefined() && !inner.empty()) || (node.IsNull() && !inner.empty())) {
    v.kind = Value::Kind::map;
    std::string at = node.IsMap() ? v.where : inner.front().where;
    v.map = std::make_shared<YamlOptionSource>(file_, node.IsMap() ? node : YAML::Node(), std::move(at), std::move(inner));
  } else if (node.IsNull()) {
    v.null = true;
  } else if (node.IsScalar()) {
    v.text = node.Scalar();
  } else if (node.IsSequence()) {
    v.kind = Value::Kind::list;
    bool scalars = true;
    for (const YAML::Node& item : node) {
      v.elements.push_back(value_of(item, {}));
      v.elements.back().key_where = v.elements.back().where;
      if (item.IsScalar()) v.items.push_back(item.Scalar());
      else scalars = false;
    }
    if (!scalars) v.items.clear();
  } else {
    v.kind = Value::Kind::other;
  }
  return v;
}

std::optional<OptionSource::Value> YamlOptionSource::get(std::string_view name) const {
  for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it)
    if (it->option == name) {
      auto v = MapOptionSource({{it->option, it->value}}, "").get(name);
      if (v) v->where = v->key_where = it->where;
      return v;
    }
  // --set ik.solver.max_iterations=50: an override of a key inside the map `solver`.
  const std::string inner_prefix = std::string(name) + ".";
  std::vector<OptionValueOverride> inner;
  for (const OptionValueOverride& o : overrides_)
    if (o.option.size() > inner_prefix.size() && o.option.compare(0, inner_prefix.size(), inner_prefix) == 0)
      inner.push_back({o.option.substr(inner_prefix.size()), o.value, o.where});
  if (map_.IsMap())
    for (const auto& kv : map_) {
      if (kv.first.as<std::string>() != name || skipped(kv.first.as<std::string>())) continue;
      Value v = value_of(kv.second, std::move(inner));
      v.key_where = yaml_position(file_, kv.first.Mark());
      return v;
    }
  if (inner.empty()) return std::nullopt;
  Value v = value_of(YAML::Node(YAML::NodeType::Undefined), std::move(inner));
  v.where = v.key_where = v.map->where();
  return v;
}

}  // namespace skelpipe
