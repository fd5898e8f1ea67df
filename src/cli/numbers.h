// The command line's numbers, checked in one place. Every numeric flag of every verb is added
// here, and its text is read by read_number() (stages/option_reader.h), the same reading every
// stage option gets: the whole text is one finite decimal number ("30", "-0.5", "1e-4"; digits
// only for an integer) within the flag's range, and never beyond +-kMaxTypedNumber (1e9), so no
// flag can ask for a count nobody can allocate. A bad value is refused while the command line is
// parsed, before any file is read: main() prints one line naming the flag as typed,
//
//   error: sample: --fps: must be > 0, <= 100000, got 0
//
// and exits 2. The one-shot stage verbs (resample, reduce) pass their flags to the stage's own
// declarations instead (stage_verb.h), which read them with the same read_number() and name them
// the same way; rotation's VALUES are read with read_number() too ("value 2: ...").
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "skelpipe/error.h"
#include "skelpipe/stages/option_reader.h"

namespace skelpipe::cli {

// The type names --help shows for numbers. tests/cli/test_cli_numbers.py finds every numeric
// flag by them (and by CLI11's own FLOAT, INT, UINT, so a flag added without these helpers is
// found too).
inline constexpr const char* kNumberType = "NUM";
inline constexpr const char* kIntegerType = "INT";
inline constexpr const char* kNumberListType = "N1,N2,...";

// Adds option `names` ("--fps", "-j,--jobs") taking one number within `spec`. The help text is
// spec.doc, then the unit and the range: "sample i/N from 0 (Hz) [> 0, <= 100000]".
CLI::Option* add_number_option(CLI::App& cmd, const std::string& names, double& value,
                               const OptionSpec& spec);
CLI::Option* add_number_option(CLI::App& cmd, const std::string& names, int& value,
                               const OptionSpec& spec);
// A comma-separated list of numbers, each within `spec` ("--times 0,0.5,1"); an empty item or
// an empty list is refused.
CLI::Option* add_numbers_option(CLI::App& cmd, const std::string& names, std::vector<double>& values,
                                const OptionSpec& spec);

// A flag whose text `parse` reads (e.g. --shard I/N, read by parse_shard()); its error is
// refused the same way. `parse`'s message names the flag itself ("--shard 3/3: expected I/N").
CLI::Option* add_parsed_option(CLI::App& cmd, const std::string& names,
                               std::function<Status(const std::string& text)> parse, std::string help,
                               std::string type);

}  // namespace skelpipe::cli
