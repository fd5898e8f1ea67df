// skelpipe run / check / stages: pipelines from YAML files.
#include <array>
#include <csignal>
#include <cstdio>
#include <iostream>

#include <unistd.h>

#include "cli/common.h"
#include "cli/numbers.h"
#include "cli/verbs.h"
#include "skelpipe/io/atomic_file.h"
#include "skelpipe/pipeline/runner.h"

namespace skelpipe::cli {
namespace {

std::atomic<bool> g_interrupted{false};

extern "C" void on_interrupt(int) { g_interrupted.store(true); }

const StageRegistry& registry() {
  static const StageRegistry r = [] {
    StageRegistry reg;
    register_builtin_stages(reg);
    return reg;
  }();
  return r;
}

// Progress on stderr: a bar on a terminal, one line per file otherwise (CI logs).
class Progress {
 public:
  Progress(bool quiet, bool verbose) : quiet_(quiet), verbose_(verbose), tty_(::isatty(2) == 1) {}

  void operator()(const FileResult& r, std::size_t done, std::size_t total) {
    using namespace std::chrono;
    const double elapsed = duration<double>(steady_clock::now() - start_).count();
    if (r.status == FileStatus::failed) {
      clear_bar();
      std::fprintf(stderr, "error: %s\n", r.error.c_str());
    } else if (!quiet_ && (!tty_ || verbose_)) {
      clear_bar();
      std::fprintf(stderr, "%-7s %s%s%s (%.3f s)\n", std::string(to_string(r.status)).c_str(),
                   r.input.string().c_str(), r.output.empty() ? "" : " -> ",
                   r.output.string().c_str(), r.seconds);
      if (verbose_)
        for (const StageTiming& s : r.stages) std::fprintf(stderr, "          %-12s %.4f s\n", s.stage.c_str(), s.seconds);
    }
    if (tty_ && !quiet_) {
      const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0;
      const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0;
      constexpr int kWidth = 30;
      const int filled = total ? static_cast<int>(kWidth * done / total) : kWidth;
      std::fprintf(stderr, "\r[%s%s] %zu/%zu  %.1f files/s  ETA %.0f s ", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(kWidth - filled), ' ').c_str(), done, total, rate, eta);
      bar_shown_ = true;
      if (done == total) clear_bar();
    }
  }

 private:
  void clear_bar() {
    if (bar_shown_) std::fprintf(stderr, "\r%80s\r", "");
    bar_shown_ = false;
  }
  bool quiet_, verbose_, tty_;
  bool bar_shown_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

struct RunArgs {
  std::string pipeline;
  std::vector<std::string> inputs;
  std::string output;
  std::vector<std::string> sets;
  int jobs = 0;
  std::string report;
  bool dry_run = false;
  ShardSpec shard;
  bool force = false, quiet = false, verbose = false;
};

Result<Pipeline> load_checked(const std::string& file, const std::vector<std::string>& sets) {
  std::vector<OptionOverride> overrides;
  for (const std::string& s : sets) {
    auto o = parse_override(s);
    if (!o) return o.error();
    overrides.push_back(*o);
  }
  return load_pipeline(file, registry(), overrides);
}

}  // namespace

VerbRun add_run_verb(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run a pipeline file over its inputs");
  cmd->add_option("PIPELINE", args->pipeline, "the pipeline .yaml")->required();
  cmd->add_option("--input", args->inputs, "replace the file's inputs (files, folders, globs; repeatable)");
  cmd->add_option("--output", args->output, "replace the output template ({stem} {name} {ext} {dir})");
  cmd->add_option("--set", args->sets, "override an option: STAGE.OPTION=VALUE (repeatable)");
  add_number_option(*cmd, "-j,--jobs", args->jobs,
                    {.doc = "files in parallel (0, the default: the machine's cores)", .min = 0, .max = kMaxJobs});
  cmd->add_option("--report", args->report, "write a JSON report of every file (status, stage times, figures)");
  cmd->add_flag("--dry-run", args->dry_run, "check and list the files that would run; write nothing");
  add_parsed_option(
      *cmd, "--shard",
      [args](const std::string& text) -> Status {
        auto s = parse_shard(text);
        if (!s) return s.error();
        args->shard = *s;
        return Status::ok();
      },
      "run slice I of N (0 <= I < N) of the sorted inputs", "I/N");
  cmd->add_flag("--force", args->force, "rerun files whose output is newer than input and pipeline");
  cmd->add_flag("-q,--quiet", args->quiet, "only errors and the summary");
  cmd->add_flag("-v,--verbose", args->verbose, "a line per file with stage timings");
  cmd->footer(
      "The whole file is checked before any input is read. Relative paths in the file resolve against "
      "its folder; --input and --output against the working directory. Outputs are written atomically; "
      "an output newer than its input and the pipeline is skipped unless --force or --set (file times "
      "cannot tell which option values made an output; for the same reason, outputs made under --set "
      "look up to date to a later run without it: give that run --force).\n"
      "Exit: 0 all files ok, 1 a file failed, 2 configuration error, 130 interrupted.\n\n"
      "Examples:\n  skelpipe run pipeline/default.yaml\n"
      "  skelpipe run pipeline/batch-resample.yaml --input 'clips/**/*.glb' -j 8 --report run.json\n"
      "  skelpipe run pipeline/batch-resample.yaml --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT");
  return [args] {
    auto pipeline = load_checked(args->pipeline, args->sets);
    if (!pipeline) {
      print_error(pipeline.error());
      return kExitUsageError;
    }
    RunOptions options;
    options.inputs = args->inputs;
    if (!args->output.empty()) options.output = args->output;
    options.jobs = args->jobs;
    options.dry_run = args->dry_run;
    // File times cannot tell which option values made an output: with --set, every file runs.
    options.force = args->force || !args->sets.empty();
    options.interrupted = &g_interrupted;
    options.shard = args->shard;
    auto plan = plan_run(*pipeline, options);
    if (!plan) {
      print_error(plan.error());
      return kExitUsageError;
    }
    struct sigaction action {};
    action.sa_handler = on_interrupt;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);

    Progress progress(args->quiet, args->verbose);
    RunSummary summary = run_pipeline(*pipeline, *plan, options,
                                      [&progress](const FileResult& r, std::size_t d, std::size_t t) { progress(r, d, t); });
    if (args->dry_run)
      for (const FileResult& r : summary.files)
        std::printf("%s%s%s\n", r.input.string().c_str(), r.output.empty() ? "" : " -> ", r.output.string().c_str());
    if (!args->report.empty()) {
      std::string json = report_json(*pipeline, summary);
      if (Status s = io::write_file_atomic(args->report, json); !s) {
        print_error(s.error());
        return kExitDataError;
      }
    }
    if (!args->quiet || summary.failed)
      std::fprintf(stderr, "%s: %d ok, %d failed, %d skipped%s in %.2f s (%.1f files/s, %s)\n",
                   counted(summary.files.size(), "file").c_str(), summary.ok, summary.failed, summary.skipped,
                   summary.interrupted ? (", " + std::to_string(summary.interrupted) + " not run (interrupted)").c_str() : "",
                   summary.seconds, summary.seconds > 0 ? static_cast<double>(summary.ok) / summary.seconds : 0.0,
                   counted(static_cast<std::size_t>(summary.jobs), "job").c_str());
    if (summary.failed) {
      std::fprintf(stderr, "failed:\n");
      for (const FileResult& r : summary.files)
        if (r.status == FileStatus::failed) std::fprintf(stderr, "  %s\n", r.input.string().c_str());
    }
    if (g_interrupted.load()) return 130;
    return summary.failed ? kExitDataError : kExitOk;
  };
}

VerbRun add_check_verb(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("check", "Check a pipeline file without reading any input");
  cmd->add_option("PIPELINE", args->pipeline, "the pipeline .yaml")->required();
  cmd->add_option("--set", args->sets, "override an option: STAGE.OPTION=VALUE (repeatable)");
  cmd->footer("Catches unknown stages and options, wrong types, values out of range and inputs that match "
              "nothing, each with file:line:col. Exit 0 when the file is good, 2 otherwise.");
  return [args] {
    auto pipeline = load_checked(args->pipeline, args->sets);
    if (!pipeline) {
      print_error(pipeline.error());
      return kExitUsageError;
    }
    if (pipeline->inputs.empty()) {  // they come from `run --input`
      std::printf("%s: ok (%s; inputs from --input)\n", args->pipeline.c_str(),
                  counted(pipeline->stages.size(), "stage").c_str());
      return kExitOk;
    }
    auto plan = plan_run(*pipeline, RunOptions{});
    if (!plan) {
      print_error(plan.error());
      return kExitUsageError;
    }
    std::printf("%s: ok (%s, %s)\n", args->pipeline.c_str(), counted(pipeline->stages.size(), "stage").c_str(),
                counted(plan->size(), "input").c_str());
    return kExitOk;
  };
}

VerbRun add_stages_verb(CLI::App& app) {
  auto name = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("stages", "List the stages, or show one stage's options");
  cmd->add_option("NAME", *name, "a stage name");
  return [name] {
    if (name->empty()) {
      for (const StageInfo& s : registry().all())
        std::printf("  %-14s %s\n", std::string(s.name).c_str(), std::string(s.summary).c_str());
      std::printf("\n`skelpipe stages NAME` shows a stage's options.\n");
      return kExitOk;
    }
    const StageInfo* info = registry().find(*name);
    if (!info) {
      std::string hint = did_you_mean(*name, registry().names());
      print_error(fail("no stage '", *name, "'", hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
      return kExitUsageError;
    }
    OptionReader reader(nullptr, *name);
    (void)info->make(reader);
    std::printf("%s: %s\n", std::string(info->name).c_str(), std::string(info->summary).c_str());
    if (reader.declared().empty()) {
      std::printf("\n  (no options)\n");
      return kExitOk;
    }
    // Columns as wide as their longest entry, so a long name, type or default never shifts the
    // description of its row.
    std::vector<std::array<std::string, 4>> rows{{"option", "type", "default", "description"}};
    for (const OptionDescription& d : reader.declared()) {
      std::string type(to_string(d.type));
      if (!d.unit.empty()) type += " (" + d.unit + ")";
      rows.push_back({d.name, type, d.default_value.empty() ? "-" : d.default_value,
                      d.doc + (d.range.empty() ? "" : " [" + d.range + "]")});
    }
    std::array<int, 3> width{};
    for (const auto& row : rows)
      for (std::size_t c = 0; c < width.size(); ++c) width[c] = std::max(width[c], static_cast<int>(row[c].size()));
    std::printf("\n");
    for (const auto& row : rows)
      std::printf("  %-*s  %-*s  %-*s  %s\n", width[0], row[0].c_str(), width[1], row[1].c_str(), width[2],
                  row[2].c_str(), row[3].c_str());
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
