#include "cli/numbers.h"

#include <sstream>

namespace skelpipe::cli {
namespace {

// The flag errors name: the long name of "-j,--jobs", as CLI11 names the option itself.
std::string long_name(const std::string& names) {
  std::string best;
  std::stringstream ss(names);
  std::string name;
  while (std::getline(ss, name, ','))
    if (best.empty() || name.rfind("--", 0) == 0) best = name;
  return best;
}

std::string help_of(const OptionSpec& spec) {
  std::string help(spec.doc);
  if (!spec.unit.empty()) help += " (" + std::string(spec.unit) + ")";
  if (std::string range = range_text(spec); !range.empty()) help += " [" + range + "]";
  return help;
}

}  // namespace

CLI::Option* add_parsed_option(CLI::App& cmd, const std::string& names,
                               std::function<Status(const std::string& text)> parse, std::string help,
                               std::string type) {
  // The option function runs once the whole command line is parsed; its ValidationError ends
  // the parse like CLI11's own, and main() prints it as one line.
  return cmd
      .add_option_function<std::string>(
          names,
          [parse = std::move(parse)](const std::string& text) {
            if (Status s = parse(text); !s) throw CLI::ValidationError(s.error().message());
          },
          std::move(help))
      ->type_name(std::move(type));
}

CLI::Option* add_number_option(CLI::App& cmd, const std::string& names, double& value,
                               const OptionSpec& spec) {
  return add_parsed_option(
      cmd, names,
      [&value, spec, flag = long_name(names)](const std::string& text) -> Status {
        auto v = read_number(text, false, spec);
        if (!v) return v.error().at(flag);
        value = *v;
        return Status::ok();
      },
      help_of(spec), kNumberType);
}

CLI::Option* add_number_option(CLI::App& cmd, const std::string& names, int& value,
                               const OptionSpec& spec) {
  return add_parsed_option(
      cmd, names,
      [&value, spec, flag = long_name(names)](const std::string& text) -> Status {
        auto v = read_number(text, true, spec);  // within +-1e9: fits an int
        if (!v) return v.error().at(flag);
        value = static_cast<int>(*v);
        return Status::ok();
      },
      help_of(spec), kIntegerType);
}

CLI::Option* add_numbers_option(CLI::App& cmd, const std::string& names, std::vector<double>& values,
                                const OptionSpec& spec) {
  return add_parsed_option(
      cmd, names,
      [&values, spec, flag = long_name(names)](const std::string& text) -> Status {
        std::vector<double> parsed;
        std::size_t begin = 0;
        while (true) {
          const std::size_t comma = std::min(text.find(',', begin), text.size());
          auto v = read_number(std::string_view(text).substr(begin, comma - begin), false, spec);
          if (!v) return v.error().at(flag + ": item " + std::to_string(parsed.size() + 1));
          parsed.push_back(*v);
          if (comma == text.size()) break;
          begin = comma + 1;
        }
        values = std::move(parsed);
        return Status::ok();
      },
      help_of(spec), kNumberListType);
}

}  // namespace skelpipe::cli
