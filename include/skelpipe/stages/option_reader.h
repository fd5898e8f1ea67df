// Stage options: each option is declared once, and that one declaration parses it, supplies its
// default, checks its type and range, and documents it for `skelpipe stages NAME`.
//
//   ResampleOptions o;                      // defaults live in the struct
//   in.read("fps", o.fps, {.doc = "output rate", .unit = "Hz", .min = 0, .min_exclusive = true});
//   if (Status s = in.finish(); !s) return s.error();   // unknown keys, wrong types, ranges
//
// Values come from an OptionSource: the YAML of a pipeline file (src/pipeline/), a map in tests,
// or the flags of a one-shot verb. Stages never see yaml-cpp.
//
// Numbers are read by read_number(), the one reading of a number a person typed: option values
// here, and the command line's own numeric flags (src/cli/numbers.h).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/util/did_you_mean.h"  // did_you_mean(), used with the options

namespace skelpipe {

struct OptionSpec {
  std::string_view doc;                  // one line, shown by `skelpipe stages NAME`
  std::string_view unit = {};            // "s", "Hz", "m", "deg"; empty when unitless
  std::optional<double> min = {};        // numbers: allowed range
  std::optional<double> max = {};
  bool min_exclusive = false;            // min itself not allowed ("> 0")
  std::vector<std::string_view> choices = {};  // strings: the allowed values
  bool required = false;
};

enum class OptionType { boolean, integer, number, string, numbers, strings };
std::string_view to_string(OptionType type);

// What `skelpipe stages NAME` prints for one option.
struct OptionDescription {
  std::string name;
  OptionType type = OptionType::string;
  std::string default_value;  // as YAML would spell it; empty for none
  std::string doc, unit, range;
};

// Where option values come from.
class OptionSource {
 public:
  struct Value {
    enum class Kind { scalar, list, other } kind = Kind::scalar;
    std::string text;                // scalar
    std::vector<std::string> items;  // list of scalars (a scalar's own comma-separated parts, if any)
    bool null = false;               // scalar given as null / ~
    std::string where;               // the value's position: "pipeline/x.yaml:12:7", "--set resample.fps"
    std::string key_where;           // the option name's position; `where` when there is none
  };
  virtual ~OptionSource() = default;
  virtual std::vector<std::string> names() const = 0;  // every option given
  virtual std::optional<Value> get(std::string_view name) const = 0;
  virtual std::string where() const = 0;  // the stage's own position, for errors without an option
  // How errors name option `name`: empty for "stage 'S': option 'NAME'" (a pipeline file, --set);
  // the flag as the user typed it ("--tolerance-m") when the options are a one-shot verb's flags.
  virtual std::string flag(std::string_view /*name*/) const { return {}; }
  // The folder relative paths in option values resolve against (a pipeline file's folder);
  // empty: the current directory.
  virtual std::filesystem::path base_dir() const { return {}; }
};

// An OptionSource over (name, value) pairs: tests, one-shot verbs and --set. Lists are "[a, b]" or
// "a,b"; "a,b" given to an option that is not a list is that text (a pattern such as `{1,3}`).
// Every value is positioned at `where` followed by its name ("test.yaml:3:5 fps"); with
// `Names::flags` the values are a verb's flags: positioned at `where` ("skelpipe reduce") and
// named by flag_name() in errors ("skelpipe reduce: --tolerance-m: must be > 0, got 0").
class MapOptionSource final : public OptionSource {
 public:
  enum class Names { options, flags };
  MapOptionSource(std::vector<std::pair<std::string, std::string>> values, std::string where,
                  Names names = Names::options);
  std::vector<std::string> names() const override;
  std::optional<Value> get(std::string_view name) const override;
  std::string where() const override { return where_; }
  std::string flag(std::string_view name) const override;

 private:
  std::vector<std::pair<std::string, std::string>> values_;
  std::string where_;
  Names names_;
};

// The command-line flag of option `name`: "tolerance_m" -> "--tolerance-m".
std::string flag_name(std::string_view name);

// No number typed by a person is accepted beyond this magnitude unless its option declares a
// wider range: no option has a use for more (1e9 s is 31 years, 1e9 m reaches past the moon),
// and such a value is a typo or an overflow in a script (1e308), which would otherwise turn into
// a count of frames or threads.
inline constexpr double kMaxTypedNumber = 1e9;

// The one reading of a number typed by a person. `text` must be, whole, a decimal or scientific
// number ("30", "-0.5", ".5", "+2", "1e-4"; for `integer`, digits only: "8", "-1"); NaN, infinity,
// hex and trailing text are refused. The value must lie in `spec`'s range (min, max,
// min_exclusive), and within +-kMaxTypedNumber on any side the spec leaves open. The error is the
// message alone, to follow "OPTION: " or "FLAG: ": `expected a number, got "thirty"`,
// `must be > 0, got 0`.
Result<double> read_number(std::string_view text, bool integer, const OptionSpec& spec);

// `spec`'s range as help and errors write it: "> 0, <= 10000", "a | b | c"; empty when open.
std::string range_text(const OptionSpec& spec);

class OptionReader {
 public:
  // `source` null: nothing is read; the reader only records declarations (for help).
  OptionReader(const OptionSource* source, std::string stage);

  void read(std::string_view name, bool& value, const OptionSpec& spec);
  void read(std::string_view name, int& value, const OptionSpec& spec);
  void read(std::string_view name, double& value, const OptionSpec& spec);
  void read(std::string_view name, std::string& value, const OptionSpec& spec);
  void read(std::string_view name, std::vector<double>& value, const OptionSpec& spec);
  void read(std::string_view name, std::vector<std::string>& value, const OptionSpec& spec);

  bool given(std::string_view name) const;
  // `path` as given in an option, resolved against the source's base_dir().
  std::filesystem::path resolve(const std::filesystem::path& path) const;
  // The first of all_errors(), or ok.
  Status finish();
  // Every error met while reading (a bad option does not stop the others being read), then every
  // unknown option (with a "did you mean"), so that `check` can list them all at once.
  std::vector<Error> all_errors() const;
  // An error about one option, positioned where it was given (or at the stage).
  Error error(std::string_view name, std::string_view message) const;

  const std::vector<OptionDescription>& declared() const { return declared_; }
  // Every option read, with the value it has after reading ("fps=30", defaults included; numbers
  // exact, strings quoted: "fps=29.97003", "animations=[\"a, b\"]"), in read order; and every path resolve() gave (files an option names, e.g. a rules file). The
  // runner's up-to-date check fingerprints both (pipeline/runner.h).
  const std::vector<std::string>& effective() const { return effective_; }
  const std::vector<std::filesystem::path>& named_files() const { return named_files_; }
  bool describing_only() const { return source_ == nullptr; }

 private:
  template <typename T>
  void read_value(std::string_view name, T& value, OptionType type, const OptionSpec& spec);
  // "stage 'S': option 'NAME'", or the flag the user typed (OptionSource::flag).
  std::string subject(std::string_view name) const;

  const OptionSource* source_;
  std::string stage_;
  std::vector<OptionDescription> declared_;
  std::vector<Error> errors_;  // in read order
  std::vector<std::string> effective_;
  mutable std::vector<std::filesystem::path> named_files_;
};

}  // namespace skelpipe
