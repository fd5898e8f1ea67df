#include "skelpipe/stages/option_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

namespace skelpipe {

std::string_view to_string(OptionType type) {
  switch (type) {
    case OptionType::boolean: return "bool";
    case OptionType::integer: return "integer";
    case OptionType::number: return "number";
    case OptionType::string: return "string";
    case OptionType::numbers: return "list of numbers";
    case OptionType::strings: return "list of strings";
    case OptionType::ranges: return "list of ranges";
    case OptionType::map: return "map";
    case OptionType::list: return "list of maps";
  }
  return "?";
}

MapOptionSource::MapOptionSource(std::vector<std::pair<std::string, std::string>> values,
                                 std::string where, Names names)
    : values_(std::move(values)), where_(std::move(where)), names_(names) {}

std::string MapOptionSource::flag(std::string_view name) const {
  return names_ == Names::flags ? flag_name(prefix_ + std::string(name)) : std::string();
}

std::string flag_name(std::string_view name) {
  std::string flag = "--" + std::string(name);
  for (char& c : flag)
    if (c == '_') c = '-';
  return flag;
}

std::vector<std::string> MapOptionSource::names() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : values_) {
    std::string top = k.substr(0, k.find('.'));  // "solver.method": option `solver`
    if (std::find(out.begin(), out.end(), top) == out.end()) out.push_back(top);
  }
  return out;
}

std::optional<OptionSource::Value> MapOptionSource::get(std::string_view name) const {
  const std::string inner_prefix = std::string(name) + ".";
  std::vector<std::pair<std::string, std::string>> inner;
  for (const auto& [k, v] : values_)
    if (k.size() > inner_prefix.size() && k.compare(0, inner_prefix.size(), inner_prefix) == 0)
      inner.emplace_back(k.substr(inner_prefix.size()), v);
  for (const auto& [k, v] : values_) {
    if (k != name) continue;
    Value value;
    value.where = names_ == Names::flags ? where_ : where_ + " " + prefix_ + k;
    std::string_view text = v;
    const bool bracketed = text.size() >= 2 && text.front() == '[' && text.back() == ']';
    if (bracketed) text = text.substr(1, text.size() - 2);
    auto split = [&value](std::string_view list) {
      std::stringstream ss{std::string(list)};
      std::string item;
      while (std::getline(ss, item, ',')) {
        item.erase(0, item.find_first_not_of(' '));
        item.erase(item.find_last_not_of(' ') + 1);
        if (!item.empty()) value.items.push_back(item);
      }
    };
    if (bracketed) {
      value.kind = Value::Kind::list;  // "[a, b]": a list whatever the option
      split(text);
    } else {
      // "a,b" is a list for a list option and the text itself for any other (a regex `{1,3}`).
      value.text = v;
      if (text.find(',') != std::string_view::npos) split(text);
    }
    for (const std::string& item : value.items) {
      Value element;
      element.text = item;
      element.where = element.key_where = value.where;
      value.elements.push_back(std::move(element));
    }
    value.key_where = value.where;
    return value;
  }
  if (!inner.empty()) {
    auto map = std::make_shared<MapOptionSource>(std::move(inner), where_, names_);
    map->prefix_ = prefix_ + inner_prefix;
    Value value;
    value.kind = Value::Kind::map;
    value.where = value.key_where = names_ == Names::flags ? where_ : where_ + " " + prefix_ + std::string(name);
    value.map = std::move(map);
    return value;
  }
  return std::nullopt;
}

OptionReader::OptionReader(const OptionSource* source, std::string stage)
    : source_(source), stage_(std::move(stage)) {}

namespace {

std::string format_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

std::string range_text(const OptionSpec& spec) {
  std::string r;
  if (spec.min) r += (spec.min_exclusive ? "> " : ">= ") + format_number(*spec.min);
  if (spec.max) r += (r.empty() ? "<= " : ", <= ") + format_number(*spec.max);
  if (!spec.choices.empty()) {
    for (std::string_view c : spec.choices) r += (r.empty() ? "" : " | ") + std::string(c);
  }
  return r;
}

static_assert(kMaxTypedNumber == 1e9, "read_number's messages say 1e9");

Result<double> read_number(std::string_view text, bool integer, const OptionSpec& spec) {
  const std::string quoted = "\"" + std::string(text) + "\"";
  std::string_view digits = text;
  if (!digits.empty() && digits.front() == '+' && digits.size() > 1 && digits[1] != '-') digits.remove_prefix(1);
  double v = 0;
  std::errc ec{};
  const char* end = digits.data() + digits.size();
  const char* stop = nullptr;
  if (integer) {
    long long i = 0;
    auto r = std::from_chars(digits.data(), end, i);
    ec = r.ec, stop = r.ptr;
    v = static_cast<double>(i);
  } else {
    auto r = std::from_chars(digits.data(), end, v, std::chars_format::general);
    ec = r.ec, stop = r.ptr;
  }
  if (digits.empty() || stop != end || (ec != std::errc() && ec != std::errc::result_out_of_range))
    return fail(integer ? "expected an integer, got " : "expected a number, got ", quoted);
  if (ec == std::errc::result_out_of_range || !std::isfinite(v))
    return fail("expected a finite number, got ", text);
  const bool below = spec.min && (spec.min_exclusive ? !(v > *spec.min) : !(v >= *spec.min));
  const bool above = spec.max && !(v <= *spec.max);
  if (below || above) return fail("must be ", range_text(spec), ", got ", text);
  if ((!spec.min && v < -kMaxTypedNumber) || (!spec.max && v > kMaxTypedNumber))
    return fail("must be within +-1e9 (no option takes more), got ", text);
  return v;
}

namespace {

std::string default_text(bool v) { return v ? "true" : "false"; }
std::string default_text(int v) { return std::to_string(v); }
std::string default_text(double v) { return format_number(v); }
std::string default_text(const std::string& v) { return v.empty() ? "" : "\"" + v + "\""; }
std::string default_text(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_number(v[i]);
  return s + "]";
}
std::string default_text(const std::vector<std::string>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s + "]";
}
std::string default_text(const std::vector<NumberRange>& v) {
  if (v.empty()) return "all";
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i)
    s += (i ? ", [" : "[") + format_number(v[i].first) + ", " + format_number(v[i].last) + "]";
  return s + "]";
}

// A value exactly, for the runner's up-to-date record (OptionReader::effective): numbers in the
// shortest form that reads back as the same double (29.97 and 29.97003 differ), strings quoted
// with \" and \\ escaped (["a, b"] and ["a", "b"] differ).
std::string exact_text(bool v) { return default_text(v); }
std::string exact_text(int v) { return default_text(v); }
std::string exact_text(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string exact_text(const std::string& v) {
  std::string s = "\"";
  for (char c : v) {
    if (c == '"' || c == '\\') s.push_back('\\');
    s.push_back(c);
  }
  return s + "\"";
}
std::string exact_text(const NumberRange& r) { return "[" + exact_text(r.first) + "," + exact_text(r.last) + "]"; }
template <typename T>
std::string exact_text(const std::vector<T>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + exact_text(v[i]);
  return s + "]";
}

// Scalar conversions; nullopt when the text is not of the type.
std::optional<bool> convert(const std::string& t, bool*) {
  if (t == "true" || t == "yes" || t == "on") return true;
  if (t == "false" || t == "no" || t == "off") return false;
  return std::nullopt;
}
std::optional<std::string> convert(const std::string& t, std::string*) { return t; }

std::string_view type_phrase(OptionType type) {
  switch (type) {
    case OptionType::boolean: return "true or false";
    case OptionType::integer: return "an integer";
    case OptionType::number: return "a number";
    case OptionType::string: return "a string";
    case OptionType::numbers: return "a list of numbers";
    case OptionType::strings: return "a list of strings";
    case OptionType::ranges: return "a list of [first, last] ranges (or all)";
    case OptionType::map: return "a map";
    case OptionType::list: return "a list of maps";
  }
  return "?";
}

}  // namespace

void OptionReader::declare(std::string_view name, OptionType type, const OptionSpec& spec,
                           std::string default_value) {
  OptionDescription d;
  d.name = std::string(name);
  d.type = type;
  d.default_value = std::move(default_value);
  d.doc = std::string(spec.doc);
  d.unit = std::string(spec.unit);
  d.range = range_text(spec);
  declared_.push_back(std::move(d));
}

template <typename T>
void OptionReader::read_value(std::string_view name, T& value, OptionType type, const OptionSpec& spec) {
  declare(name, type, spec, default_text(value));
  struct Effective {  // the value as it stands when reading ends, whichever way it ends
    std::vector<std::string>& out;
    std::string name;
    const T& value;
    ~Effective() { out.push_back(name + "=" + exact_text(value)); }
  } effective{effective_, prefix_ + std::string(name), value};
  if (!source_) return;
  auto given = source_->get(name);
  if (!given) {
    if (spec.required) errors_.push_back(error(name, "is required"));
    return;
  }
  const std::string at = given->where + ": " + subject(name) + ": ";
  auto bad_type = [&] {
    errors_.push_back(fail(at, "expected ", type_phrase(type),
                           given->kind == OptionSource::Value::Kind::scalar ? ", got \"" + given->text + "\""
                           : given->kind == OptionSource::Value::Kind::map  ? std::string(", got a map")
                                                                            : std::string()));
  };
  if constexpr (std::is_same_v<T, std::vector<NumberRange>>) {
    if (given->kind == OptionSource::Value::Kind::scalar && !given->null && given->text == "all") {
      value.clear();
      return;
    }
    if (given->kind != OptionSource::Value::Kind::list) {
      // A flag's "12:30,40:55" (or one range "12:30").
      if (given->kind != OptionSource::Value::Kind::scalar || given->null) return bad_type();
      OptionSource::Value one;
      one.text = given->text;
      one.where = given->where;
      if (given->items.empty()) given->elements = {one};
    }
    // `[]` would read as `all` (no restriction), the opposite of what an empty list of frames
    // seems to say: refused, so that `all` is only ever written as the word.
    if (given->elements.empty()) return errors_.push_back(fail(at, "an empty list of ranges; write `all` for no restriction"));
    T parsed;
    for (std::size_t i = 0; i < given->elements.size(); ++i) {
      const OptionSource::Value& e = given->elements[i];
      const std::string item_at = (e.where.empty() ? given->where : e.where) + ": " + subject(name) + ": ";
      std::vector<std::string> ends = e.items;
      if (e.kind == OptionSource::Value::Kind::scalar && !e.null) {
        const std::size_t colon = e.text.find(':');
        if (colon != std::string::npos) ends = {e.text.substr(0, colon), e.text.substr(colon + 1)};
      }
      if (ends.size() != 2) {
        errors_.push_back(fail(item_at, "item ", i + 1, ": expected a range [first, last] (or first:last)"));
        return;
      }
      NumberRange r;
      for (int k = 0; k < 2; ++k) {
        auto v = read_number(ends[static_cast<std::size_t>(k)], false, spec);
        if (!v) {
          errors_.push_back(fail(item_at, "item ", i + 1, ": ", v.error().message()));
          return;
        }
        (k ? r.last : r.first) = *v;
      }
      if (r.last < r.first) {
        errors_.push_back(fail(item_at, "item ", i + 1, ": the range [", ends[0], ", ", ends[1], "] ends before it begins"));
        return;
      }
      parsed.push_back(r);
    }
    value = std::move(parsed);
  } else if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<std::string>>) {
    // A list with a map or a list among its elements is no list of scalars.
    if (given->kind == OptionSource::Value::Kind::list && given->items.size() != given->elements.size() &&
        !given->elements.empty())
      return bad_type();
    if (given->kind != OptionSource::Value::Kind::list) {
      // A single scalar is a one-element list, unless its source split it already ("a,b").
      if (given->kind != OptionSource::Value::Kind::scalar || given->null) return bad_type();
      if (given->items.empty()) given->items = {given->text};
    }
    T parsed;
    for (std::size_t i = 0; i < given->items.size(); ++i) {
      if constexpr (std::is_same_v<T, std::vector<double>>) {
        auto v = read_number(given->items[i], false, spec);
        if (!v) {
          errors_.push_back(fail(at, "item ", i + 1, ": ", v.error().message()));
          return;
        }
        parsed.push_back(*v);
      } else {
        parsed.push_back(given->items[i]);
      }
    }
    value = std::move(parsed);
  } else {
    if (given->kind != OptionSource::Value::Kind::scalar || given->null) return bad_type();
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, int>) {
      auto v = read_number(given->text, std::is_same_v<T, int>, spec);
      if (v && std::is_same_v<T, int> && !(std::abs(*v) <= std::numeric_limits<int>::max()))
        v = fail("must be within +-", std::numeric_limits<int>::max(), ", got ", given->text);
      if (!v) {
        errors_.push_back(fail(at, v.error().message()));
        return;
      }
      value = static_cast<T>(*v);
    } else {
      auto v = convert(given->text, static_cast<T*>(nullptr));
      if (!v) return bad_type();
      if constexpr (std::is_same_v<T, std::string>) {
        if (!spec.choices.empty() &&
            std::find(spec.choices.begin(), spec.choices.end(), *v) == spec.choices.end()) {
          std::vector<std::string> choices(spec.choices.begin(), spec.choices.end());
          std::string hint = did_you_mean(*v, choices);
          errors_.push_back(fail(at, "\"", *v, "\" is not one of ", range_text(spec),
                              hint.empty() ? "" : " (did you mean \"" + hint + "\"?)"));
          return;
        }
      }
      value = *v;
    }
  }
}

std::string OptionReader::subject(std::string_view name) const {
  std::string flag = source_ ? source_->flag(name) : std::string();
  return flag.empty() ? "stage '" + stage_ + "': option '" + prefix_ + std::string(name) + "'" : flag;
}

void OptionReader::read(std::string_view n, bool& v, const OptionSpec& s) { read_value(n, v, OptionType::boolean, s); }
void OptionReader::read(std::string_view n, int& v, const OptionSpec& s) { read_value(n, v, OptionType::integer, s); }
void OptionReader::read(std::string_view n, double& v, const OptionSpec& s) { read_value(n, v, OptionType::number, s); }
void OptionReader::read(std::string_view n, std::string& v, const OptionSpec& s) { read_value(n, v, OptionType::string, s); }
void OptionReader::read(std::string_view n, std::vector<double>& v, const OptionSpec& s) { read_value(n, v, OptionType::numbers, s); }
void OptionReader::read(std::string_view n, std::vector<std::string>& v, const OptionSpec& s) { read_value(n, v, OptionType::strings, s); }
void OptionReader::read(std::string_view n, std::vector<NumberRange>& v, const OptionSpec& s) { read_value(n, v, OptionType::ranges, s); }

namespace {

// One scalar as a one-key map: a list element given as `- NODE_LOOP` for `- { code: NODE_LOOP }`.
class ScalarAsMap final : public OptionSource {
 public:
  ScalarAsMap(std::string key, OptionSource::Value value, std::filesystem::path base)
      : key_(std::move(key)), value_(std::move(value)), base_(std::move(base)) {}
  std::vector<std::string> names() const override { return {key_}; }
  std::optional<Value> get(std::string_view name) const override {
    if (name != key_) return std::nullopt;
    return value_;
  }
  std::string where() const override { return value_.where; }
  std::filesystem::path base_dir() const override { return base_; }

 private:
  std::string key_;
  OptionSource::Value value_;
  std::filesystem::path base_;
};

// A map given as null or not at all: no entries, positioned at `where`.
class EmptyMap final : public OptionSource {
 public:
  EmptyMap(std::string where, std::filesystem::path base) : where_(std::move(where)), base_(std::move(base)) {}
  std::vector<std::string> names() const override { return {}; }
  std::optional<Value> get(std::string_view) const override { return std::nullopt; }
  std::string where() const override { return where_; }
  std::filesystem::path base_dir() const override { return base_; }

 private:
  std::string where_;
  std::filesystem::path base_;
};

std::string_view kind_phrase(const OptionSource::Value& v) {
  if (v.null) return "nothing";
  switch (v.kind) {
    case OptionSource::Value::Kind::scalar: return "a scalar";
    case OptionSource::Value::Kind::list: return "a list";
    case OptionSource::Value::Kind::map: return "a map";
    case OptionSource::Value::Kind::other: return "something else";
  }
  return "?";
}

}  // namespace

void OptionReader::read_inner(const OptionSource* source, const std::string& prefix,
                              const std::optional<std::string>& declared_prefix,
                              const std::function<void(OptionReader&)>& body) {
  OptionReader inner(source, stage_);
  inner.prefix_ = prefix;
  body(inner);
  for (Error& e : inner.all_errors()) errors_.push_back(std::move(e));
  if (source)
    for (Error& e : source->problems()) errors_.push_back(std::move(e));
  effective_.insert(effective_.end(), inner.effective_.begin(), inner.effective_.end());
  named_files_.insert(named_files_.end(), inner.named_files_.begin(), inner.named_files_.end());
  if (declared_prefix)
    for (OptionDescription d : inner.declared_) {
      d.name = *declared_prefix + d.name;
      declared_.push_back(std::move(d));
    }
}

void OptionReader::read_map(std::string_view name, const OptionSpec& spec,
                            const std::function<void(OptionReader&)>& body) {
  declare(name, OptionType::map, spec);
  const std::string prefix = prefix_ + std::string(name) + ".";
  if (!source_) return read_inner(nullptr, prefix, std::string(name) + ".", body);
  std::optional<OptionSource::Value> given = source_->get(name);
  if (given && !given->null && given->kind != OptionSource::Value::Kind::map) {
    errors_.push_back(fail(given->where, ": ", subject(name), ": must be a map (KEY: VALUE, ...), got ",
                           kind_phrase(*given)));
    return;
  }
  if (!given && spec.required) errors_.push_back(error(name, "is required"));
  if (given && given->map) return read_inner(given->map.get(), prefix, std::nullopt, body);
  EmptyMap empty(given ? given->where : source_->where(), source_->base_dir());
  read_inner(&empty, prefix, std::nullopt, body);
}

void OptionReader::read_list(std::string_view name, const OptionSpec& spec,
                             const std::function<void(OptionReader&, std::size_t)>& body,
                             std::string_view scalar_key) {
  declare(name, OptionType::list, spec);
  if (!source_)
    return read_inner(nullptr, prefix_ + std::string(name) + "[0].", std::string(name) + "[].",
                      [&](OptionReader& r) { body(r, 0); });
  std::optional<OptionSource::Value> given = source_->get(name);
  if (!given) {
    if (spec.required) errors_.push_back(error(name, "is required"));
    return;
  }
  if (given->null) return;  // an empty list
  if (given->kind != OptionSource::Value::Kind::list) {
    errors_.push_back(fail(given->where, ": ", subject(name), ": must be a list of maps",
                           scalar_key.empty() ? "" : " (or of " + std::string(scalar_key) + "s)", ", got ",
                           kind_phrase(*given)));
    return;
  }
  for (std::size_t i = 0; i < given->elements.size(); ++i) {
    const OptionSource::Value& element = given->elements[i];
    const std::string item = std::string(name) + "[" + std::to_string(i) + "]";
    auto read_item = [&](OptionReader& r) { body(r, i); };
    if (element.kind == OptionSource::Value::Kind::map && element.map) {
      read_inner(element.map.get(), prefix_ + item + ".", std::nullopt, read_item);
    } else if (element.kind == OptionSource::Value::Kind::scalar && !element.null && !scalar_key.empty()) {
      ScalarAsMap one(std::string(scalar_key), element, source_->base_dir());
      read_inner(&one, prefix_ + item + ".", std::nullopt, read_item);
    } else if (element.kind == OptionSource::Value::Kind::scalar && element.null) {
      EmptyMap empty(element.where, source_->base_dir());
      read_inner(&empty, prefix_ + item + ".", std::nullopt, read_item);
    } else {
      errors_.push_back(fail(element.where, ": ", subject(item), ": must be a map (KEY: VALUE, ...)",
                             scalar_key.empty() ? "" : " or a " + std::string(scalar_key), ", got ",
                             kind_phrase(element)));
    }
  }
}

void OptionReader::read_variants(std::string_view name, const OptionSpec& spec,
                                 const std::vector<Variant>& variants) {
  declare(name, OptionType::list, spec);
  std::vector<std::string> kinds;
  for (const Variant& v : variants) kinds.emplace_back(v.kind);
  std::string kind_list;
  for (const std::string& k : kinds) kind_list += (kind_list.empty() ? "" : ", ") + k;
  if (!source_) {
    for (const Variant& v : variants) {
      const std::string at = std::string(name) + "[]." + std::string(v.kind);
      declare(at, OptionType::map, {.doc = v.doc});
      read_inner(nullptr, prefix_ + std::string(name) + "[0]." + std::string(v.kind) + ".", at + ".",
                 [&](OptionReader& r) { v.read(r, 0); });
    }
    return;
  }
  std::optional<OptionSource::Value> given = source_->get(name);
  if (!given) {
    if (spec.required) errors_.push_back(error(name, "is required"));
    return;
  }
  if (given->null) return;
  if (given->kind != OptionSource::Value::Kind::list) {
    errors_.push_back(fail(given->where, ": ", subject(name), ": must be a list of one-key maps (",
                           kind_list, "), got ", kind_phrase(*given)));
    return;
  }
  for (std::size_t i = 0; i < given->elements.size(); ++i) {
    const OptionSource::Value& element = given->elements[i];
    const std::string item = std::string(name) + "[" + std::to_string(i) + "]";
    std::vector<std::string> keys = element.map ? element.map->names() : std::vector<std::string>{};
    if (element.kind != OptionSource::Value::Kind::map || keys.size() != 1) {
      errors_.push_back(fail(element.where, ": ", subject(item), ": must be a map with one key naming its kind (",
                             kind_list, "), got ",
                             element.kind == OptionSource::Value::Kind::map
                                 ? std::to_string(keys.size()) + " keys"
                                 : std::string(kind_phrase(element))));
      continue;
    }
    const auto variant = std::find_if(variants.begin(), variants.end(),
                                      [&](const Variant& v) { return v.kind == keys[0]; });
    std::optional<OptionSource::Value> body = element.map->get(keys[0]);
    const std::string key_at = body && !body->key_where.empty() ? body->key_where : element.where;
    if (variant == variants.end()) {
      std::string hint = did_you_mean(keys[0], kinds);
      errors_.push_back(fail(key_at, ": ", subject(item), ": unknown kind '", keys[0], "'",
                             hint.empty() ? "" : " (did you mean '" + hint + "'?)", "; kinds: ", kind_list));
      continue;
    }
    const std::string prefix = prefix_ + item + "." + keys[0] + ".";
    auto read_item = [&](OptionReader& r) { variant->read(r, i); };
    if (body && body->kind == OptionSource::Value::Kind::map && body->map) {
      read_inner(body->map.get(), prefix, std::nullopt, read_item);
    } else if (!body || body->null) {
      EmptyMap empty(key_at, source_->base_dir());
      read_inner(&empty, prefix, std::nullopt, read_item);
    } else {
      errors_.push_back(fail(body->where, ": ", subject(item + "." + keys[0]), ": must be a map (KEY: VALUE, ...), got ",
                             kind_phrase(*body)));
    }
  }
}

bool OptionReader::given(std::string_view name) const {
  return source_ && source_->get(name).has_value();
}

std::vector<std::string> OptionReader::given_names() const {
  return source_ ? source_->names() : std::vector<std::string>{};
}

std::string OptionReader::where() const { return source_ ? source_->where() : std::string("<defaults>"); }

void OptionReader::add_error(Error error) { errors_.push_back(std::move(error)); }

std::string OptionReader::key_position(std::string_view name) const {
  std::optional<OptionSource::Value> given = source_ ? source_->get(name) : std::nullopt;
  if (!given) return source_ ? source_->where() : std::string("<defaults>");
  return given->key_where.empty() ? given->where : given->key_where;
}

Status OptionReader::finish() {
  std::vector<Error> all = all_errors();
  if (!all.empty()) return all.front();
  return Status::ok();
}

std::vector<Error> OptionReader::all_errors() const {
  std::vector<Error> all = errors_;
  if (!source_) return all;
  for (Error& e : source_->override_problems()) all.push_back(std::move(e));
  std::vector<std::string> known;
  for (const OptionDescription& d : declared_) known.push_back(d.name);
  for (const std::string& name : source_->names()) {
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    std::string hint = did_you_mean(name, known);
    auto where = source_->get(name);
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    const std::string at = !where ? source_->where() : !where->key_where.empty() ? where->key_where : where->where;
    // An inner map's keys are listed as its own: "options in solver: method, max_iterations".
    const std::string in = prefix_.empty() ? std::string() : " in " + prefix_.substr(0, prefix_.size() - 1);
    all.push_back(fail(at, ": stage '", stage_, "': unknown option '", prefix_,
                       name, "'", hint.empty() ? "" : " (did you mean '" + hint + "'?)",
                       known.empty() ? (prefix_.empty() ? std::string("; it takes no options") : "; it takes no keys")
                                     : "; options" + in + ": " + list));
  }
  return all;
}

std::filesystem::path OptionReader::resolve(const std::filesystem::path& path) const {
  std::filesystem::path resolved = path.is_absolute() || !source_ || source_->base_dir().empty()
                                       ? path : source_->base_dir() / path;
  named_files_.push_back(resolved);
  return resolved;
}

Error OptionReader::error(std::string_view name, std::string_view message) const {
  std::optional<OptionSource::Value> given = source_ ? source_->get(name) : std::nullopt;
  return fail(given ? given->where : (source_ ? source_->where() : std::string("<defaults>")),
              ": ", subject(name), ": ", message);
}

}  // namespace skelpipe
