#include "cli/stage_verb.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <vector>

#include "cli/common.h"
#include "cli/numbers.h"
#include "skelpipe/io/gltf_writer.h"

namespace skelpipe::cli {

std::optional<double> find_figure(const StageReport& report, std::string_view name) {
  for (const Figure& f : report.figures)
    if (f.name == name) return f.value;
  return std::nullopt;
}

std::string vertex_error_line(const StageReport& report, std::string_view at) {
  const std::string prefix(at);
  auto max_m = find_figure(report, prefix + "vertex_error_max_m");
  if (!max_m) return {};
  std::string where;
  for (const Figure& f : report.figures)
    if (f.name == prefix + "vertex_error_worst_vertex") where = f.label;
  char line[512];
  std::snprintf(line, sizeof line, "    skinned vertices: max %.4g m, mean %.3g m", *max_m,
                find_figure(report, prefix + "vertex_error_mean_m").value_or(0));
  std::string out = line;
  if (*max_m > 0) {
    std::snprintf(line, sizeof line, ", worst %s at t=%.4g s", where.c_str(),
                  find_figure(report, prefix + "vertex_error_worst_time_s").value_or(0));
    out += line;
  }
  return out + "\n";
}

namespace {

std::string type_name(OptionType type) {
  switch (type) {
    case OptionType::boolean: return "";
    case OptionType::integer: return kIntegerType;
    case OptionType::number: return kNumberType;
    case OptionType::string: return "TEXT";
    case OptionType::numbers: return kNumberListType;
    case OptionType::strings: return "A,B,...";
    case OptionType::ranges: return "A:B,...";
    case OptionType::map:  // no flag of their own: their inner keys are flags (--solver.method)
    case OptionType::list:
      break;
  }
  return "TEXT";
}

}  // namespace

std::vector<std::pair<std::string, std::string>> StageFlags::given() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const Flag& f : flags)
    if (f.cli->count() > 0) out.emplace_back(f.option, f.boolean ? std::string("true") : f.text);
  return out;
}

std::shared_ptr<StageFlags> add_stage_flags(CLI::App& cmd, const StageInfo& info,
                                            std::span<const std::string_view> skip,
                                            std::span<const std::pair<std::string_view, std::string_view>> aliases) {
  auto flags = std::make_shared<StageFlags>();
  // The stage's declarations, read without a source: names, types, defaults, documentation.
  OptionReader describe(nullptr, std::string(info.name));
  (void)info.make(describe);
  // A map is reached through its inner keys' dotted flags (--solver.max-iterations); a list of
  // maps, and everything inside one, only from a pipeline file.
  std::vector<const OptionDescription*> taken;
  for (const OptionDescription& d : describe.declared())
    if (std::find(skip.begin(), skip.end(), d.name) == skip.end() && d.type != OptionType::map &&
        d.type != OptionType::list && d.name.find("[]") == std::string::npos)
      taken.push_back(&d);
  flags->flags.resize(taken.size());  // no reallocation: CLI11 keeps pointers
  for (std::size_t i = 0; i < taken.size(); ++i) {
    const OptionDescription& d = *taken[i];
    StageFlags::Flag& f = flags->flags[i];
    f.option = d.name;
    f.boolean = d.type == OptionType::boolean;
    std::string flag = flag_name(d.name);
    for (const auto& [option, alias] : aliases)
      if (option == d.name) flag = std::string(alias) + "," + flag;
    std::string help = d.doc;
    if (!d.unit.empty()) help += " (" + d.unit + ")";
    if (!d.range.empty()) help += " [" + d.range + "]";
    if (f.boolean) {
      f.cli = cmd.add_flag(flag, f.set, help);
    } else {
      if (!d.default_value.empty() && d.default_value != "[]") help += "; default " + d.default_value;
      f.cli = cmd.add_option(flag, f.text, help)->type_name(type_name(d.type));
    }
  }
  return flags;
}

VerbRun add_stage_verb(CLI::App& app, const StageInfo& info, std::string description,
                       std::string footer, StageSummary summary) {
  struct Args {
    std::string in, out;
    std::shared_ptr<StageFlags> flags;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(std::string(info.name), std::move(description));
  cmd->add_option("IN", args->in, "input .gltf or .glb")->required();
  cmd->add_option("OUT", args->out, "output .gltf (+ .bin beside it) or .glb")->required();
  args->flags = add_stage_flags(*cmd, info);
  cmd->footer(std::move(footer));

  const StageInfo stage_info = info;
  return [args, stage_info, summary] {
    // Errors read as every verb's: "resample: --fps: must be > 0, <= 10000, got 0".
    MapOptionSource source(args->flags->given(), std::string(stage_info.name), MapOptionSource::Names::flags);
    OptionReader reader(&source, std::string(stage_info.name));
    auto stage = stage_info.make(reader);
    if (!stage) {
      print_error(stage.error());
      return kExitUsageError;
    }
    int exit_code = kExitOk;
    auto asset = load_input(args->in, args->out, exit_code);
    if (!asset) return exit_code;
    Job job{args->in, args->out, std::move(*asset), {}, {}};
    StageReport report;
    std::error_code ec;
    RunContext ctx{report, std::filesystem::current_path(ec)};
    if (Status s = (*stage)->run(job, ctx); !s) {
      print_error(s.error());
      return kExitDataError;
    }
    print_warnings(report, args->in);
    auto written = io::write_gltf(*job.asset, args->out);
    if (!written) {
      print_error(written.error());
      return kExitDataError;
    }
    for (const std::string& w : written->warnings) std::cerr << "warning: " << args->out << ": " << w << "\n";
    if (summary) summary(job.asset->scene, report, std::cout);
    std::cout << "wrote " << args->out << " (" << written->bytes << " bytes)\n";
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
