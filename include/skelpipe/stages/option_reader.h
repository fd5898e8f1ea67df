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
// Options nest: a map of options (`solver: { method: dls, max_iterations: 30 }`), a list of maps
// (`ignore: [{ code: X, path: "nodes[*]" }]`) and a list of one-key maps whose key names the
// element's kind (`constraints: [{ reach: {...} }, { lock_contacts: {...} }]`) are declared with
// read_map / read_list / read_variants, whose body reads the inner keys with a reader of its own,
// as a stage reads its top level. The one declaration still serves everything: `skelpipe stages`
// lists the inner keys as `solver.method`, `ignore[].code`, `constraints[].reach.effector`;
// errors name them the same way with an index (`constraints[1].reach.effector`), positioned
// file:line:col at the inner key, and an unknown inner key gets a did-you-mean among the keys of
// its own map. A verb's flags reach inner maps with dotted names (`--solver.max-iterations 50`),
// as does `--set ik.solver.max_iterations=50`.
//
// Numbers are read by read_number(), the one reading of a number a person typed: option values
// here, and the command line's own numeric flags (src/cli/numbers.h).
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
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

enum class OptionType { boolean, integer, number, string, numbers, strings, ranges, map, list };

// An interval of numbers, [first, last] (frames or seconds): an element of a `ranges` option,
// written `[[12, 30], [40, 55]]` in YAML or `12:30,40:55` as a flag; the word `all` is the empty
// list (no restriction: what the option means by every frame).
struct NumberRange {
  double first = 0, last = 0;
  friend bool operator==(const NumberRange&, const NumberRange&) = default;
};
std::string_view to_string(OptionType type);

// What `skelpipe stages NAME` prints for one option.
struct OptionDescription {
  std::string name;           // inner keys of maps and lists: "solver.method", "ignore[].code"
  OptionType type = OptionType::string;
  std::string default_value;  // as YAML would spell it; empty for none
  std::string doc, unit, range;
};

// Where option values come from.
class OptionSource {
 public:
  struct Value {
    enum class Kind { scalar, list, map, other } kind = Kind::scalar;
    std::string text;                // scalar
    // A list's elements' texts when every element is a scalar (a scalar's own comma-separated
    // parts, if any).
    std::vector<std::string> items;
    std::vector<Value> elements;     // list: every element, scalars and maps, each positioned
    std::shared_ptr<const OptionSource> map;  // kind map: its entries, as a source of their own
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
  // What is wrong with the source itself (a key given twice in a YAML map), reported by the
  // reader of an inner map with its other errors.
  virtual std::vector<Error> problems() const { return {}; }
  // Overrides that reach nothing (a dotted `--set` into an option the file gives as a scalar or
  // a list), reported by this source's reader with its unknown options.
  virtual std::vector<Error> override_problems() const { return {}; }
};

// An OptionSource over (name, value) pairs: tests, one-shot verbs and --set. Lists are "[a, b]" or
// "a,b"; "a,b" given to an option that is not a list is that text (a pattern such as `{1,3}`).
// Dotted names are the keys of inner maps: ("solver.method", "dls") makes option `solver` a map
// holding `method`. Lists of maps cannot be spelled this way (they come from YAML).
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
  std::string prefix_;  // an inner map's: "solver." (flags keep their full dotted names)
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
  // Each range's ends lie in spec's range and first <= last.
  void read(std::string_view name, std::vector<NumberRange>& value, const OptionSpec& spec);

  // A nested map option. `body` declares and reads the map's keys on the reader it is given (its
  // errors and unknown keys are this reader's errors); a map not given reads as an empty one (every
  // inner default), so `body` always runs once. Given as anything but a map (or null): an error.
  void read_map(std::string_view name, const OptionSpec& spec, const std::function<void(OptionReader&)>& body);
  // A list of maps: `body(reader, index)` reads element `index` (0-based, as errors name it:
  // "ignore[2].code"). With `scalar_key`, an element given as a scalar stands for the one-key map
  // {scalar_key: element} ("- NODE_LOOP" for "- { code: NODE_LOOP }"). Without a source (help),
  // `body` runs once with index 0 to declare the element's keys.
  void read_list(std::string_view name, const OptionSpec& spec,
                 const std::function<void(OptionReader&, std::size_t)>& body, std::string_view scalar_key = {});
  // A list of one-key maps whose key picks one of `variants` (`- reach: { effector: RightHand }`);
  // the key's value is that variant's map, read by its `read`. Without a source, every variant's
  // body runs once (index 0) to declare its keys.
  struct Variant {
    std::string_view kind;  // the key: "reach"
    std::string_view doc;
    std::function<void(OptionReader&, std::size_t)> read;
  };
  void read_variants(std::string_view name, const OptionSpec& spec, const std::vector<Variant>& variants);

  bool given(std::string_view name) const;
  // The options given, in the source's order: for maps whose keys are data, not declared names
  // (validate's `severity: { CODE: off }`), which read each given key with read().
  std::vector<std::string> given_names() const;
  // `path` as given in an option, resolved against the source's base_dir().
  std::filesystem::path resolve(const std::filesystem::path& path) const;
  // The first of all_errors(), or ok.
  Status finish();
  // Every error met while reading (a bad option does not stop the others being read), then every
  // unknown option (with a "did you mean"), so that `check` can list them all at once.
  std::vector<Error> all_errors() const;
  // An error about one option, positioned where it was given (or at the stage).
  Error error(std::string_view name, std::string_view message) const;
  // Where this reader's map was given (an inner map's, a list element's), for errors about the
  // map as a whole.
  std::string where() const;
  // Where option `name`'s key was given ("rules.yaml:3:5"; the reader's map when it was not).
  std::string key_position(std::string_view name) const;
  // An error found by the caller (a value that is of the right type but wrong for the stage),
  // reported with the reader's own; finish() and all_errors() include it.
  void add_error(Error error);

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
  // "stage 'S': option 'NAME'" (NAME with this reader's prefix), or the flag the user typed
  // (OptionSource::flag).
  std::string subject(std::string_view name) const;
  void declare(std::string_view name, OptionType type, const OptionSpec& spec, std::string default_value = {});
  // Reads the map `value` (null: no source, help) with `body` on a reader for `prefix`, then takes
  // its errors, effective values and files; its declarations when `declared_prefix` is given.
  void read_inner(const OptionSource* source, const std::string& prefix,
                  const std::optional<std::string>& declared_prefix,
                  const std::function<void(OptionReader&)>& body);

  const OptionSource* source_;
  std::string stage_;
  std::string prefix_;  // an inner reader's path: "solver.", "constraints[1].reach."
  std::shared_ptr<const OptionSource> owned_;  // an inner reader's source, when it made one
  std::vector<OptionDescription> declared_;
  std::vector<Error> errors_;  // in read order
  std::vector<std::string> effective_;
  mutable std::vector<std::filesystem::path> named_files_;
};

}  // namespace skelpipe
