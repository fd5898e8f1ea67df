// skelpipe validate: the CI gate, as a verb (the `validate` stage for people without a pipeline).
#include <atomic>
#include <cstdio>
#include <iostream>
#include <thread>

#include "cli/common.h"
#include "cli/numbers.h"
#include "cli/verbs.h"
#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/atomic_file.h"
#include "skelpipe/pipeline/inputs.h"
#include "skelpipe/stages/validate.h"

namespace skelpipe::cli {
namespace {

struct ValidateArgs {
  std::vector<std::string> inputs;
  std::string rules;
  std::string format = "text";
  std::string output;
  int jobs = 0;
  bool warnings_as_errors = false;
  bool list_checks = false;
  bool quiet = false;
  bool verbose = false;
};

void print_checks() {
  std::printf("%-58s %-8s %-10s %s\n", "CODE", "SEVERITY", "GROUP", "FINDS");
  for (const CheckInfo& c : checks())
    std::printf("%-58s %-8s %-10s %s\n", std::string(c.code).c_str(),
                std::string(to_string(c.severity)).c_str(), std::string(to_string(c.group)).c_str(),
                std::string(c.summary).c_str());
}

// Validates `files` on `jobs` threads; results in file order, whatever finishes first.
std::vector<FileValidation> validate_all(const std::vector<std::filesystem::path>& files,
                                         const ValidateRules& rules, int jobs) {
  std::vector<FileValidation> results(files.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < files.size(); i = next++) results[i] = validate_file(files[i], rules);
  };
  jobs = std::max(1, std::min(jobs, static_cast<int>(files.size())));
  std::vector<std::thread> threads;
  for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  return results;
}

int run_validate(const ValidateArgs& a) {
  if (a.list_checks) {
    print_checks();
    return kExitOk;
  }
  if (a.inputs.empty()) {
    print_error(fail("validate: no input (give files, folders or globs, or --list-checks)"));
    return kExitUsageError;
  }
  ValidateRules rules;
  if (!a.rules.empty()) {
    auto loaded = load_rules(a.rules);
    if (!loaded) {
      print_error(loaded.error());
      return kExitUsageError;
    }
    rules = std::move(*loaded);
  }
  auto expanded = expand_inputs(a.inputs, std::filesystem::current_path());
  if (!expanded) {
    print_error(expanded.error().at("validate"));
    return kExitUsageError;
  }
  std::vector<std::filesystem::path> files = input_paths(*expanded);
  // Paths as the user spelled them: relative to the current folder when they were given so.
  for (std::filesystem::path& f : files) {
    std::error_code ec;
    auto rel = std::filesystem::relative(f, std::filesystem::current_path(), ec);
    if (!ec && !rel.empty() && rel.native().rfind("..", 0) != 0) f = rel;
  }
  if (!a.output.empty() && !may_write(a.output, "validate report -o", io::files_read(files)))
    return kExitUsageError;
  const int jobs = a.jobs > 0 ? a.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::vector<FileValidation> results = validate_all(files, rules, jobs);
  const Severity fail_on = a.warnings_as_errors ? Severity::warning : Severity::error;

  std::string report = a.format == "json"    ? format_json(results, fail_on)
                       : a.format == "junit" ? format_junit(results, fail_on)
                                             : format_text(results, fail_on, a.verbose);
  std::size_t failed = 0;
  for (const FileValidation& v : results) failed += v.passed(fail_on) ? 0 : 1;
  if (a.output.empty()) {
    std::fwrite(report.data(), 1, report.size(), stdout);
  } else {
    if (Status s = io::write_file_atomic(a.output, report); !s) {
      print_error(s.error().at(a.output));
      return kExitUsageError;
    }
    if (!a.quiet)
      std::fprintf(stderr, "validate: %s, %zu failed; %s report written to %s\n",
                   counted(results.size(), "file").c_str(), failed, a.format.c_str(), a.output.c_str());
  }
  return failed ? kExitDataError : kExitOk;
}

}  // namespace

VerbRun add_validate_verb(CLI::App& app) {
  auto args = std::make_shared<ValidateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "Check glTF files for broken structure and animation-quality problems (a CI gate).\n"
      "Exit 0: no file has an error (warnings allowed unless --warnings-as-errors); 1: some file "
      "failed; 2: bad arguments or rules file.");
  cmd->add_option("inputs", args->inputs, "glTF files, folders (searched recursively) or globs ('clips/**/*.glb')");
  cmd->add_option("--rules", args->rules, "rules file (YAML): thresholds, severity overrides, ignores, required animations")
      ->check(CLI::ExistingFile);
  cmd->add_option("--format", args->format, "report format")
      ->check(CLI::IsMember({"text", "json", "junit"}))
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output, "write the report to this file (atomically) instead of stdout");
  add_number_option(*cmd, "-j,--jobs", args->jobs,
                    {.doc = "files checked in parallel (0, the default: one per core)", .min = 0, .max = kMaxJobs});
  cmd->add_flag("--warnings-as-errors", args->warnings_as_errors, "a warning fails the file too");
  cmd->add_flag("--list-checks", args->list_checks, "print every check: code, default severity, what it finds");
  cmd->add_flag("-q,--quiet", args->quiet, "no summary line on stderr when writing --output");
  cmd->add_flag("-v,--verbose", args->verbose,
                "text format: list info findings too (redundant keys...); they are always counted, "
                "and json/junit always have them");
  return [args] { return run_validate(*args); };
}

}  // namespace skelpipe::cli
