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
  }
  return "?";
}

MapOptionSource::MapOptionSource(std::vector<std::pair<std::string, std::string>> values,
                                 std::string where, Names names)
    : values_(std::move(values)), where_(std::move(where)), names_(names) {}

std::string MapOptionSource::flag(std::string_view name) const {
  return names_ == Names::flags ? flag_name(name) : std::string();
}

std::string flag_name(std::string_view name) {
  std::string flag = "--" + std::string(name);
  for (char& c : flag)
    if (c == '_') c = '-';
  return flag;
}

std::vector<std::string> MapOptionSource::names() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : values_) out.push_back(k);
  return out;
}

std::optional<OptionSource::Value> MapOptionSource::get(std::string_view name) const {
  for (const auto& [k, v] : values_) {
    if (k != name) continue;
    Value value;
    value.where = names_ == Names::flags ? where_ : where_ + " " + k;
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
  }
  return "?";
}

}  // namespace

template <typename T>
void OptionReader::read_value(std::string_view name, T& value, OptionType type, const OptionSpec& spec) {
  OptionDescription d;
  d.name = std::string(name);
  d.type = type;
  d.default_value = default_text(value);
  d.doc = std::string(spec.doc);
  d.unit = std::string(spec.unit);
  d.range = range_text(spec);
  declared_.push_back(d);
  struct Effective {  // the value as it stands when reading ends, whichever way it ends
    std::vector<std::string>& out;
    std::string_view name;
    const T& value;
    ~Effective() { out.push_back(std::string(name) + "=" + exact_text(value)); }
  } effective{effective_, name, value};
  if (!source_) return;
  auto given = source_->get(name);
  if (!given) {
    if (spec.required) errors_.push_back(error(name, "is required"));
    return;
  }
  const std::string at = given->where + ": " + subject(name) + ": ";
  auto bad_type = [&] {
    errors_.push_back(fail(at, "expected ", type_phrase(type),
                        given->kind == OptionSource::Value::Kind::scalar ? ", got \"" + given->text + "\"" : std::string()));
  };
  if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<std::string>>) {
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
  return flag.empty() ? "stage '" + stage_ + "': option '" + std::string(name) + "'" : flag;
}

void OptionReader::read(std::string_view n, bool& v, const OptionSpec& s) { read_value(n, v, OptionType::boolean, s); }
void OptionReader::read(std::string_view n, int& v, const OptionSpec& s) { read_value(n, v, OptionType::integer, s); }
void OptionReader::read(std::string_view n, double& v, const OptionSpec& s) { read_value(n, v, OptionType::number, s); }
void OptionReader::read(std::string_view n, std::string& v, const OptionSpec& s) { read_value(n, v, OptionType::string, s); }
void OptionReader::read(std::string_view n, std::vector<double>& v, const OptionSpec& s) { read_value(n, v, OptionType::numbers, s); }
void OptionReader::read(std::string_view n, std::vector<std::string>& v, const OptionSpec& s) { read_value(n, v, OptionType::strings, s); }

bool OptionReader::given(std::string_view name) const {
  return source_ && source_->get(name).has_value();
}

Status OptionReader::finish() {
  std::vector<Error> all = all_errors();
  if (!all.empty()) return all.front();
  return Status::ok();
}

std::vector<Error> OptionReader::all_errors() const {
  std::vector<Error> all = errors_;
  if (!source_) return all;
  std::vector<std::string> known;
  for (const OptionDescription& d : declared_) known.push_back(d.name);
  for (const std::string& name : source_->names()) {
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    std::string hint = did_you_mean(name, known);
    auto where = source_->get(name);
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    const std::string at = !where ? source_->where() : !where->key_where.empty() ? where->key_where : where->where;
    all.push_back(fail(at, ": stage '", stage_, "': unknown option '",
                       name, "'", hint.empty() ? "" : " (did you mean '" + hint + "'?)",
                       known.empty() ? std::string("; it takes no options") : "; options: " + list));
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
