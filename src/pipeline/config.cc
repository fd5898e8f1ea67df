#include "skelpipe/pipeline/config.h"

#include <algorithm>
#include <charconv>
#include <climits>
#include <fstream>
#include <map>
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

// The errors of one pipeline file, listed in file order whatever order they were found in.
class ErrorList {
 public:
  explicit ErrorList(const std::filesystem::path& file) : prefix_(file.string() + ":") {}

  // An error whose message starts with a position in the file sorts by that position; one without
  // (a --set value) sorts at `fallback` (its stage), or after the file's errors when that is null.
  void add(Error error, const YAML::Mark& fallback = YAML::Mark::null_mark()) {
    Entry e{INT_MAX, INT_MAX, std::move(error)};
    if (!read_position(e.error.message(), e.line, e.col) && !fallback.is_null()) {
      e.line = fallback.line + 1;
      e.col = fallback.column + 1;
    }
    entries_.push_back(std::move(e));
  }
  bool empty() const { return entries_.empty(); }

  void move_to(PipelineCheck& out) {
    std::stable_sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
      return a.line != b.line ? a.line < b.line : a.col < b.col;
    });
    for (Entry& e : entries_) {
      if (out.errors.size() < kMaxPipelineErrors) out.errors.push_back(std::move(e.error));
      else ++out.more_errors;
    }
    entries_.clear();
  }

 private:
  struct Entry {
    int line, col;
    Error error;
  };
  // "FILE:LINE:COL: ..." (as yaml_position writes it).
  bool read_position(const std::string& message, int& line, int& col) const {
    if (message.compare(0, prefix_.size(), prefix_) != 0) return false;
    const char* p = message.data() + prefix_.size();
    const char* end = message.data() + message.size();
    auto r1 = std::from_chars(p, end, line);
    if (r1.ec != std::errc() || r1.ptr == end || *r1.ptr != ':') return false;
    auto r2 = std::from_chars(r1.ptr + 1, end, col);
    return r2.ec == std::errc() && r2.ptr != end && *r2.ptr == ':';
  }
  std::string prefix_;
  std::vector<Entry> entries_;
};

// `inputs`: a string or a list of strings; each bad entry is an error.
std::vector<std::string> string_list(const std::filesystem::path& file, const YAML::Node& node,
                                     const char* key, ErrorList& errors) {
  std::vector<std::string> out;
  if (node.IsScalar()) return {node.Scalar()};
  if (!node.IsSequence()) {
    errors.add(fail(position(file, node.Mark()), ": `", key, "` must be a string or a list of strings"));
    return out;
  }
  for (const YAML::Node& item : node) {
    if (!item.IsScalar()) errors.add(fail(position(file, item.Mark()), ": `", key, "` entries must be strings"));
    else out.push_back(item.Scalar());
  }
  return out;
}

bool valid_id(const std::string& id) {
  return !id.empty() && std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

// "resample#2" -> ("resample", 2); nullopt when TARGET has no '#'; 0 when N is not a number >= 1.
std::optional<std::pair<std::string, int>> split_position(std::string_view target) {
  const std::size_t hash = target.find('#');
  if (hash == std::string_view::npos) return std::nullopt;
  int n = 0;
  std::string_view digits = target.substr(hash + 1);
  auto r = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  if (r.ec != std::errc() || r.ptr != digits.data() + digits.size() || n < 1) n = 0;
  return std::pair<std::string, int>{std::string(target.substr(0, hash)), n};
}

// One entry of `stages`, as far as it could be read.
struct Entry {
  std::string name;   // empty when the entry is not `- NAME: {...}`
  bool known = false; // a registered stage
  std::string hint;   // unknown name: the stage it probably means
  std::string where;
  YAML::Mark mark;
  std::string id;
  int ordinal = 0;    // 1 for the first stage of its name, 2 for the second...
  std::unique_ptr<Stage> stage;
  std::vector<std::string> options;         // OptionReader::effective(), for the up-to-date record
  std::vector<std::filesystem::path> files; // OptionReader::named_files()
};

// An error about an override that matches no stage (or cannot apply), naming it as typed.
Error unmatched_override(const OptionOverride& o, const std::vector<Entry>& entries) {
  std::vector<std::string> targets;  // what TARGET could be: names and ids in the pipeline
  for (const Entry& e : entries) {
    if (e.known && std::find(targets.begin(), targets.end(), e.name) == targets.end()) targets.push_back(e.name);
    if (!e.id.empty()) targets.push_back(e.id);
  }
  const std::string flag = "--set " + o.typed();
  if (auto pos = split_position(o.stage)) {
    std::vector<std::string> where;
    for (const Entry& e : entries)
      if (e.name == pos->first) where.push_back(e.where);
    if (where.empty()) {
      std::string hint = did_you_mean(pos->first, targets);
      return fail(flag, ": the pipeline has no stage '", pos->first, "'",
                  hint.empty() ? "" : " (did you mean '" + hint + "'?)");
    }
    std::string list;
    for (std::size_t i = 0; i < where.size(); ++i)
      list += (i ? ", " : "") + pos->first + "#" + std::to_string(i + 1) + " at " + where[i];
    return fail(flag, ": the pipeline has ", where.size(), " '", pos->first, "' stage",
                where.size() == 1 ? "" : "s", " (", list, ")");
  }
  std::string hint = did_you_mean(o.stage, targets);
  return fail(flag, ": the pipeline has no stage '", o.stage, "' and no stage with `id: ", o.stage, "`",
              hint.empty() ? "" : " (did you mean '" + hint + "'?)");
}

bool override_matches(const OptionOverride& o, const Entry& e) {
  if (!e.known) return false;
  if (o.stage == e.name) return true;
  if (!e.id.empty() && o.stage == e.id) return true;
  auto pos = split_position(o.stage);
  return pos && pos->first == e.name && pos->second == e.ordinal;
}

// Reads one entry of `stages` into `entry`; its errors go to `errors`. `ids`: the ids so far.
void read_stage(const std::filesystem::path& file, const YAML::Node& node, const StageRegistry& registry,
                std::span<const OptionOverride> overrides, std::vector<bool>& matched,
                std::map<std::string, std::string>& ids, std::map<std::string, int>& counts,
                Entry& entry, ErrorList& errors) {
  entry.mark = node.Mark();
  entry.where = position(file, node.Mark());
  YAML::Node options;
  if (node.IsScalar()) {
    entry.name = node.Scalar();
  } else if (node.IsMap() && node.size() == 1) {
    auto kv = *node.begin();
    entry.name = kv.first.as<std::string>();
    options = kv.second;
  } else {
    errors.add(fail(entry.where, ": each stage is `- NAME: { options }`"));
    return;
  }
  const StageInfo* info = registry.find(entry.name);
  entry.known = info != nullptr;
  if (!info) {
    entry.hint = did_you_mean(entry.name, registry.names());
    std::string list;
    for (const std::string& n : registry.names()) list += (list.empty() ? "" : ", ") + n;
    errors.add(fail(entry.where, ": unknown stage '", entry.name, "'",
                    entry.hint.empty() ? "" : " (did you mean '" + entry.hint + "'?)", "; stages: ", list));
    return;
  }
  entry.ordinal = ++counts[entry.name];
  if (options && !options.IsNull() && !options.IsMap()) {
    for (std::size_t i = 0; i < overrides.size(); ++i) matched[i] = matched[i] || override_matches(overrides[i], entry);
    errors.add(fail(position(file, options.Mark()), ": options of stage '", entry.name,
                    "' must be a mapping, e.g. `- ", entry.name, ": { key: value }`"));
    return;
  }
  for (Error& e : duplicate_keys(file, options)) errors.add(std::move(e));
  if (options.IsMap())
    if (const YAML::Node id = options["id"]) {
      const std::string at = position(file, id.Mark());
      const std::string text = id.IsScalar() ? id.Scalar() : std::string();
      if (!valid_id(text)) {
        errors.add(fail(at, ": stage '", entry.name, "': `id` must be a word of letters, digits, _ and - (e.g. `id: coarse`)"));
      } else if (registry.find(text)) {
        errors.add(fail(at, ": stage '", entry.name, "': `id: ", text, "` is the name of a stage; --set ",
                        text, ".OPTION would mean every '", text, "' stage: choose another id"));
      } else if (auto [it, inserted] = ids.emplace(text, entry.where); !inserted) {
        errors.add(fail(at, ": stage '", entry.name, "': `id: ", text, "` is already the id of the stage at ",
                        it->second));
      } else {
        entry.id = text;
      }
    }
  std::vector<OptionValueOverride> stage_overrides;
  for (std::size_t i = 0; i < overrides.size(); ++i) {
    const OptionOverride& o = overrides[i];
    if (!override_matches(o, entry)) continue;
    matched[i] = true;
    if (o.option == "id") {
      errors.add(fail("--set ", o.typed(), ": `id` names a stage entry in the file; it cannot be set"),
                 entry.mark);
      continue;
    }
    stage_overrides.push_back({o.option, o.value, "--set " + o.stage + "." + o.option});
  }
  YamlOptionSource source(file, options, entry.where, std::move(stage_overrides), {"id"});
  OptionReader reader(&source, entry.name);
  auto stage = info->make(reader);
  // Every error of the stage's options, not only the first; a stage's own check of its values
  // (make's error) counts when the options themselves read cleanly.
  const std::vector<Error> option_errors = reader.all_errors();
  for (const Error& e : option_errors) errors.add(e, entry.mark);
  if (!option_errors.empty()) return;
  if (!stage) {
    errors.add(stage.error(), entry.mark);
    return;
  }
  entry.stage = std::move(*stage);
  entry.options = reader.effective();
  entry.files = reader.named_files();
}

// The checks on the whole list of stages: `load` first and only there; `write` with `output`.
void check_structure(const std::vector<Entry>& entries, Pipeline& p, bool output_given, ErrorList& errors) {
  const Entry* first_load = nullptr;
  for (const Entry& e : entries)
    if (e.name == "load" && !first_load) first_load = &e;
  if (!entries.empty() && entries.front().known && entries.front().name != "load")
    errors.add(fail(entries.front().where, ": the first stage must be `load`, got '", entries.front().name, "'",
                    first_load ? " (`load` is at " + first_load->where + ": move it first)" : std::string()));
  for (std::size_t i = 1; i < entries.size(); ++i)
    // The load a misplaced first stage pushed down is reported with that stage, not again here.
    if (entries[i].name == "load" && !(&entries[i] == first_load && entries.front().name != "load"))
      errors.add(fail(entries[i].where, ": `load` may only be the first stage"));
  // An unknown stage that probably means `write` counts as one: its error says so already.
  auto writes = [](const Entry& e) { return e.name == "write" || e.hint == "write"; };
  const auto write = std::find_if(entries.begin(), entries.end(), writes);
  if (write != entries.end() && write->known && !output_given)
    errors.add(fail(write->where, ": stage `write` but the pipeline has no `output` template"));
  if (write == entries.end() && !p.output.empty())
    errors.add(fail(p.output_where, ": `output` is set but no stage writes it (add `- write: {}`)"));
}

}  // namespace

Result<OptionOverride> parse_override(std::string_view text) {
  std::size_t dot = text.find('.'), eq = text.find('=');
  if (dot == std::string_view::npos || eq == std::string_view::npos || dot > eq || dot == 0 ||
      eq == dot + 1)
    return fail("--set ", text,
                ": expected STAGE.OPTION=VALUE (e.g. resample.fps=30), STAGE#N.OPTION=VALUE for the "
                "N-th stage of that name (resample#2.fps=30) or ID.OPTION=VALUE for the stage with "
                "that `id:`");
  OptionOverride o{std::string(text.substr(0, dot)), std::string(text.substr(dot + 1, eq - dot - 1)),
                   std::string(text.substr(eq + 1)), std::string(text)};
  if (auto pos = split_position(o.stage); pos && (pos->first.empty() || pos->second == 0))
    return fail("--set ", text, ": expected STAGE#N.OPTION=VALUE with N = 1, 2, ... counting the "
                "stages of that name from the top (e.g. resample#2.fps=30)");
  return o;
}

PipelineCheck check_pipeline(const std::filesystem::path& file, const StageRegistry& registry,
                             std::span<const OptionOverride> overrides) {
  PipelineCheck out;
  ErrorList errors(file);
  auto failed = [&](Error e) {
    errors.add(std::move(e));
    errors.move_to(out);
    return std::move(out);
  };
  auto loaded = load_yaml_file(file, "the pipeline file");
  if (!loaded) return failed(loaded.error());
  YAML::Node root = std::move(*loaded);
  if (!root.IsMap())
    return failed(fail(position(file, root.Mark()), ": a pipeline file is a YAML mapping (version, inputs, output, stages)"));

  Pipeline p;
  p.file = file;
  std::vector<Entry> entries;
  std::vector<bool> matched(overrides.size(), false);
  try {
    for (Error& e : duplicate_keys(file, root)) errors.add(std::move(e));
    // Keys a misspelled key probably means: given, though wrongly, so not reported as missing.
    std::set<std::string> misspelled;
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      if (top_level_keys().count(key)) continue;
      std::vector<std::string> keys(top_level_keys().begin(), top_level_keys().end());
      std::string hint = did_you_mean(key, keys);
      if (!hint.empty()) misspelled.insert(hint);
      errors.add(fail(position(file, kv.first.Mark()), ": unknown key `", key, "`",
                      hint.empty() ? "" : " (did you mean `" + hint + "`?)"));
    }
    const YAML::Node version = root["version"];
    if (!version) {
      if (!misspelled.count("version")) errors.add(fail(position(file, root.Mark()), ": missing `version: 1`"));
    } else if (!version.IsScalar() || version.Scalar() != "1") {
      errors.add(fail(position(file, version.Mark()), ": `version` must be 1 (the only pipeline format so far)"));
    }
    if (const YAML::Node inputs = root["inputs"]) {
      p.inputs = string_list(file, inputs, "inputs", errors);
      p.inputs_where = position(file, inputs.Mark());
    }
    const YAML::Node output = root["output"];
    const bool output_given = output || misspelled.count("output");
    if (output) {
      const std::string at = position(file, output.Mark());
      if (!output.IsScalar()) {
        errors.add(fail(at, ": `output` must be a string"));
      } else if (Status ext = check_output_extension(output.Scalar(), "`output`"); !ext) {
        errors.add(ext.error().at(at));
      } else {
        p.output = output.Scalar();
        p.output_where = at;
      }
    }
    if (const YAML::Node on_error = root["on_error"]) {
      std::string v = on_error.IsScalar() ? on_error.Scalar() : "";
      if (v == "stop") p.on_error = OnError::stop;
      else if (v == "continue") p.on_error = OnError::continue_on;
      else errors.add(fail(position(file, on_error.Mark()), ": `on_error` must be stop or continue"));
    }
    if (const YAML::Node overwrite = root["overwrite"]) {
      bool ok = overwrite.IsScalar() && (overwrite.Scalar() == "true" || overwrite.Scalar() == "false");
      if (!ok) errors.add(fail(position(file, overwrite.Mark()), ": `overwrite` must be true or false"));
      else p.overwrite = overwrite.Scalar() == "true";
    }

    const YAML::Node stages = root["stages"];
    if (!stages) {
      if (!misspelled.count("stages"))
        errors.add(fail(position(file, root.Mark()), ": missing `stages` (a list, starting with `- load: {}`)"));
    } else if (!stages.IsSequence() || stages.size() == 0) {
      errors.add(fail(position(file, stages.Mark()), ": `stages` must be a non-empty list"));
    } else {
      std::map<std::string, std::string> ids;  // id -> its stage's position
      std::map<std::string, int> counts;       // stages so far of each name
      for (const YAML::Node& node : stages) {
        Entry& entry = entries.emplace_back();
        try {
          read_stage(file, node, registry, overrides, matched, ids, counts, entry, errors);
        } catch (const YAML::Exception& e) {
          errors.add(fail(position(file, e.mark.is_null() ? node.Mark() : e.mark), ": ", e.msg));
        }
      }
      check_structure(entries, p, output_given, errors);
      for (std::size_t i = 0; i < overrides.size(); ++i)
        if (!matched[i]) errors.add(unmatched_override(overrides[i], entries));
    }
  } catch (const YAML::Exception& e) {
    errors.add(fail(position(file, e.mark), ": ", e.msg));
  }
  if (!errors.empty()) {
    errors.move_to(out);
    return out;
  }
  for (Entry& e : entries)
    p.stages.push_back({e.name, std::move(e.stage), e.where, e.id, std::move(e.options), std::move(e.files)});
  out.pipeline = std::move(p);
  return out;
}

Result<Pipeline> load_pipeline(const std::filesystem::path& file, const StageRegistry& registry,
                               std::span<const OptionOverride> overrides) {
  PipelineCheck check = check_pipeline(file, registry, overrides);
  if (!check.ok()) return check.errors.front();
  return std::move(*check.pipeline);
}

}  // namespace skelpipe
