// skelpipe run / check / stages: pipelines from YAML files.
#include <array>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <set>
#include <thread>

#include <fcntl.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "cli/common.h"
#include "cli/numbers.h"
#include "cli/verbs.h"
#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/atomic_file.h"
#include "skelpipe/pipeline/runner.h"
#include "skelpipe/stages/validate.h"

namespace skelpipe::cli {
namespace {

std::atomic<bool> g_interrupted{false};
std::atomic<int> g_parked{0};

// A thread told to stop dead for an abort: it never returns, and touches nothing on the way. Only
// this process's own tgkill parks a thread; a SIGUSR1 from elsewhere (Slurm's --signal=USR1@T
// warning before a time limit) is ignored rather than parking a worker forever.
extern "C" void park_thread(int, siginfo_t* info, void*) {
  if (!info || info->si_code != SI_TKILL || info->si_pid != ::getpid()) return;
  g_parked.fetch_add(1);
  for (;;) ::pause();
}

// Calls f(name) for each entry of the open folder `dir`, with system calls alone (no malloc): an
// abort runs while the other threads are parked wherever they were, perhaps holding malloc's lock.
template <typename F>
void for_each_entry(int dir, F f) {
  alignas(8) char buffer[8192];
  for (long n; (n = ::syscall(SYS_getdents64, dir, buffer, sizeof buffer)) > 0;)
    for (long at = 0; at < n;) {
      // struct linux_dirent64: d_ino (8 bytes), d_off (8), d_reclen (2), d_type (1), d_name.
      unsigned short reclen = 0;
      std::memcpy(&reclen, buffer + at + 16, sizeof reclen);
      f(static_cast<const char*>(buffer + at + 19));
      at += reclen;
    }
}

// SIGINT and SIGTERM (Slurm's notice before its kill): the first lets the files in flight finish
// and starts no new one; the second aborts at once. Both signals are blocked in every thread and
// taken by one watcher thread with sigwait, so that the abort runs as ordinary code: it parks every
// other thread (SIGUSR1, waits until each has stopped), so that none can create a file after the
// cleanup, removes this process's temporary files from every folder the run writes, and exits 130.
// Outputs already renamed into place are complete; nothing else of this run is left.
class Interrupts {
 public:
  explicit Interrupts(const std::vector<std::filesystem::path>& folders) : marker_(io::temporary_marker()) {
    for (const std::filesystem::path& f : folders) folders_.push_back(f.empty() ? "." : f.string());
    struct sigaction park {};
    park.sa_sigaction = park_thread;
    park.sa_flags = SA_SIGINFO;
    sigemptyset(&park.sa_mask);
    sigaction(SIGUSR1, &park, nullptr);
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);  // inherited by the workers started later
    std::thread([this, set] { watch(set); }).detach();
  }

 private:
  [[noreturn]] void watch(sigset_t set) {
    int signal = 0;
    sigwait(&set, &signal);
    g_interrupted.store(true);
    std::fprintf(stderr, "interrupted: finishing the files in flight, starting no new one "
                         "(interrupt again to abort at once)\n");
    sigwait(&set, &signal);
    abort_now();
  }

  [[noreturn]] void abort_now() {
    static constexpr char kMessage[] = "aborted: removing temporary files; no partial output is left\n";
    (void)!::write(2, kMessage, sizeof kMessage - 1);
    const long self = ::syscall(SYS_gettid);
    int signalled = 0;
    if (const int tasks = ::open("/proc/self/task", O_RDONLY | O_DIRECTORY | O_CLOEXEC); tasks >= 0) {
      for_each_entry(tasks, [&](const char* name) {
        if (name[0] < '0' || name[0] > '9') return;
        const long tid = std::strtol(name, nullptr, 10);
        if (tid != self && ::syscall(SYS_tgkill, ::getpid(), tid, SIGUSR1) == 0) ++signalled;
      });
      ::close(tasks);
    }
    // A thread in the middle of a system call stops when it returns; give that two seconds.
    for (int i = 0; i < 2000 && g_parked.load() < signalled; ++i) {
      struct timespec ms {0, 1000000};
      ::nanosleep(&ms, nullptr);
    }
    for (const std::string& folder : folders_) {
      const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (dir < 0) continue;
      // A listing that entries vanish from may skip some: list again until a pass removes none.
      for (bool removed = true; removed;) {
        removed = false;
        ::lseek(dir, 0, SEEK_SET);
        for_each_entry(dir, [&](const char* name) {
          if (std::strstr(name, marker_.c_str()) && ::unlinkat(dir, name, 0) == 0) removed = true;
        });
      }
      ::close(dir);
    }
    ::_exit(130);
  }

  std::string marker_;
  std::vector<std::string> folders_;
};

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
    print_findings(r);
    if (r.status == FileStatus::failed) {
      clear_bar();
      std::fprintf(stderr, "error: %s\n", r.error.c_str());
    } else if (!quiet_ && (!tty_ || verbose_) && (r.status != FileStatus::not_started || verbose_)) {
      // Files not started after an interrupt are counted in the summary line, not listed.
      clear_bar();
      std::fprintf(stderr, "%-7s %s%s%s (%.3f s)\n", std::string(to_string(r.status)).c_str(),
                   r.input.string().c_str(), r.output.empty() ? "" : " -> ",
                   r.output.string().c_str(), r.seconds);
      for (const StageTiming& s : r.stages)
        for (const std::filesystem::path& f : s.report.files)
          std::fprintf(stderr, "        + %s (%s)\n", f.string().c_str(), s.stage.c_str());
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
  // Every stage's warnings: what a `validate` stage found as `skelpipe validate` prints it, "FILE:
  // SEVERITY: PATH: MESSAGE [CODE]"; the others' as "FILE: SEVERITY: TEXT" (StageWarning::text()).
  // Infos with -v only, and under -q only errors. A CI log keeps every validate finding; of the
  // other stages' warnings (one per joint, often) the first kShownPerCode of a code in one stage
  // of one file, then a line counting the rest, which -v and `--report` keep.
  static constexpr int kShownPerCode = 3;
  void print_findings(const FileResult& r) {
    for (const StageTiming& s : r.stages) {
      std::map<std::string, int> seen;
      for (const StageWarning& w : s.report.warnings) {
        if ((w.severity == Severity::info && !verbose_) || (quiet_ && w.severity != Severity::error)) continue;
        if (s.stage != "validate" && w.severity != Severity::error && !verbose_ && ++seen[w.code] > kShownPerCode)
          continue;
        clear_bar();
        const std::string line = s.stage == "validate"
                                     ? finding_text(Finding{w.code, w.severity, w.path, w.message})
                                     : std::string(to_string(w.severity)) + ": " + w.text();
        std::fprintf(stderr, "%s: %s\n", r.input.string().c_str(), line.c_str());
      }
      for (const auto& [code, n] : seen)
        if (n > kShownPerCode)
          std::fprintf(stderr, "%s: note: %d more %s warnings from %s (-v shows them, --report keeps them)\n",
                       r.input.string().c_str(), n - kShownPerCode, code.c_str(), s.stage.c_str());
    }
  }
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

// The checked pipeline; nullopt after printing every error of the file (in file order, capped)
// and of the --set arguments.
std::optional<Pipeline> load_checked(const std::string& file, const std::vector<std::string>& sets) {
  std::vector<OptionOverride> overrides;
  std::vector<Error> bad_sets;
  for (const std::string& s : sets) {
    auto o = parse_override(s);
    if (o) overrides.push_back(*o);
    else bad_sets.push_back(o.error());
  }
  PipelineCheck check = check_pipeline(file, registry(), overrides);
  for (const Error& e : check.errors) print_error(e);
  if (check.more_errors) std::fprintf(stderr, "note: %zu more errors not shown\n", check.more_errors);
  for (const Error& e : bad_sets) print_error(e);
  if (!bad_sets.empty()) return std::nullopt;
  return std::move(check.pipeline);
}

constexpr const char* kSetHelp =
    "override an option: STAGE.OPTION=VALUE (every stage of that name), STAGE#N.OPTION=VALUE (the "
    "N-th, from 1) or ID.OPTION=VALUE (the stage with `id: ID`); repeatable";

}  // namespace

VerbRun add_run_verb(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run a pipeline file over its inputs");
  cmd->add_option("PIPELINE", args->pipeline, "the pipeline .yaml")->required();
  cmd->add_option("--input", args->inputs, "replace the file's inputs (files, folders, globs; repeatable)");
  cmd->add_option("--output", args->output, "replace the output template ({stem} {name} {ext} {dir})");
  cmd->add_option("--set", args->sets, kSetHelp);
  add_number_option(*cmd, "-j,--jobs", args->jobs,
                    {.doc = "files in parallel (0, the default: the machine's cores)", .min = 0, .max = kMaxJobs});
  cmd->add_option("--report", args->report, "write a JSON report of every file (status, stage times, figures)");
  cmd->add_flag("--dry-run", args->dry_run,
                "check, list the files that would run and those up to date; write nothing (no report)");
  add_parsed_option(
      *cmd, "--shard",
      [args](const std::string& text) -> Status {
        auto s = parse_shard(text);
        if (!s) return s.error();
        args->shard = *s;
        return Status::ok();
      },
      "run slice I of N (0 <= I < N) of the sorted inputs", "I/N");
  cmd->add_flag("--force", args->force, "rerun files whose output is up to date");
  cmd->add_flag("-q,--quiet", args->quiet, "only errors and the summary line");
  cmd->add_flag("-v,--verbose", args->verbose, "a line per file with stage timings");
  cmd->footer(
      "The whole file, and every output against every input (their JSON), is checked before any file "
      "runs. Relative paths in the file resolve against its folder; --input and --output against the "
      "working directory. Outputs are written atomically; "
      "an output is skipped as up to date (unless --force) when its input and the files it refers to, "
      "the pipeline file and the files it names, the option values after --set and skelpipe's version "
      "are all as they were when it was written (recorded in .skelpipe-state/ beside the outputs). "
      "Interrupt (Ctrl-C, SIGTERM) finishes the files in flight; a second interrupt aborts at once.\n"
      "--set resample.fps=30 sets every `resample` stage; with two of them, --set resample#2.fps=30 "
      "sets the second only, and --set coarse.fps=10 the one whose entry says "
      "`- resample: { id: coarse, fps: 10 }`.\n"
      "Exit: 0 all files ok, 1 a file failed, 2 configuration error, 130 interrupted.\n\n"
      "Examples:\n  skelpipe run pipeline/default.yaml\n"
      "  skelpipe run pipeline/batch-resample.yaml --input 'clips/**/*.glb' -j 8 --report run.json\n"
      "  skelpipe run pipeline/batch-resample.yaml --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT");
  return [args] {
    auto pipeline = load_checked(args->pipeline, args->sets);
    if (!pipeline) return kExitUsageError;
    RunOptions options;
    options.inputs = args->inputs;
    if (!args->output.empty()) options.output = args->output;
    options.jobs = args->jobs;
    options.dry_run = args->dry_run;
    options.force = args->force;  // --set values are part of the up-to-date record
    options.version = SKELPIPE_VERSION;
    options.interrupted = &g_interrupted;
    options.report = args->report;  // checked by plan_run before the first file runs
    options.shard = args->shard;
    auto plan = plan_run(*pipeline, options);
    if (!plan) {
      print_error(plan.error());
      return kExitUsageError;
    }
    {
      std::set<std::filesystem::path> folders;  // every folder this run may write a file in
      for (const PlannedFile& f : *plan)
        if (!f.output.empty()) {
          folders.insert(f.output.parent_path());
          folders.insert(state_path(f.output).parent_path());
        }
      if (!args->report.empty()) folders.insert(std::filesystem::path(args->report).parent_path());
      // Never deleted: its watcher thread lives as long as the process.
      [[maybe_unused]] static const Interrupts* const interrupts =
          new Interrupts(std::vector<std::filesystem::path>(folders.begin(), folders.end()));
    }

    Progress progress(args->quiet, args->verbose);
    RunSummary summary = run_pipeline(*pipeline, *plan, options,
                                      [&progress](const FileResult& r, std::size_t d, std::size_t t) { progress(r, d, t); });
    if (args->dry_run) {
      for (const FileResult& r : summary.files)
        std::printf("%s%s%s%s\n", r.input.string().c_str(), r.output.empty() ? "" : " -> ", r.output.string().c_str(),
                    r.status == FileStatus::skipped ? "  # up to date: would be skipped" : "");
      std::fprintf(stderr, "dry run: %s: %d would run, %d up to date; nothing written\n",
                   counted(summary.files.size(), "file").c_str(), summary.planned, summary.skipped);
      return g_interrupted.load() ? 130 : kExitOk;
    }
    bool report_failed = false;
    if (!args->report.empty()) {
      std::string json = report_json(*pipeline, summary);
      const std::filesystem::path folder = std::filesystem::path(args->report).parent_path();
      std::error_code ec;
      if (!folder.empty()) std::filesystem::create_directories(folder, ec);  // as the outputs' folders
      if (Status s = io::write_file_atomic(args->report, json); !s) {
        print_error(s.error());  // the summary and the exit code still follow
        report_failed = true;
      }
    }
    std::string not_started;
    if (summary.not_started)
      not_started = ", " + std::to_string(summary.not_started) + " not started" +
                    (g_interrupted.load() ? " (interrupted)" : " (stopped after a failure)");
    std::fprintf(stderr, "%s: %d ok, %d failed, %d skipped%s in %.2f s (%.1f files/s, %s)\n",
                 counted(summary.files.size(), "file").c_str(), summary.ok, summary.failed, summary.skipped,
                 not_started.c_str(), summary.seconds,
                 summary.seconds > 0 ? static_cast<double>(summary.ok) / summary.seconds : 0.0,
                 counted(static_cast<std::size_t>(summary.jobs), "job").c_str());
    if (summary.failed) {
      std::fprintf(stderr, "failed:\n");
      for (const FileResult& r : summary.files)
        if (r.status == FileStatus::failed) std::fprintf(stderr, "  %s\n", r.input.string().c_str());
    }
    if (g_interrupted.load()) return 130;
    return summary.failed || report_failed ? kExitDataError : kExitOk;
  };
}

VerbRun add_check_verb(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd =
      app.add_subcommand("check", "Check a pipeline file without running it (of the inputs, only their JSON is read)");
  cmd->add_option("PIPELINE", args->pipeline, "the pipeline .yaml")->required();
  cmd->add_option("--set", args->sets, kSetHelp);
  cmd->footer("Catches unknown stages and options, wrong types, values out of range and inputs that match "
              "nothing, each with file:line:col: every error of the file in one pass, in file order "
              "(the first 50, then how many more). Exit 0 when the file is good, 2 otherwise; 1 when the file "
              "is good but an input's GLB container or JSON cannot be read.");
  return [args] {
    auto pipeline = load_checked(args->pipeline, args->sets);
    if (!pipeline) return kExitUsageError;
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
    // The file is good; an input whose container or JSON the reader refuses is a data error, as
    // in `run` (exit 1). Only the JSON is read, through the reader's own checks.
    bool unreadable = false;
    for (const PlannedFile& f : *plan)
      if (auto parts = io::referenced_files(f.input); !parts) {
        print_error(parts.error());
        unreadable = true;
      }
    if (unreadable) return kExitDataError;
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
    // Every stage entry also takes `id:` (pipeline/config.h), which is no option of the stage.
    const char* kIdNote = "\nIn a pipeline file every stage also takes `id: NAME`, so that "
                          "`--set NAME.OPTION=VALUE` sets that one entry.\n";
    if (reader.declared().empty()) {
      std::printf("\n  (no options)\n%s", kIdNote);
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
    std::printf("%s", kIdNote);
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
