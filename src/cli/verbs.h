// The skelpipe command line: one file per verb (<verb>_verb.cc), each adding its subcommand.
#pragma once

#include <functional>
#include <memory>

#include <CLI/CLI.hpp>

namespace skelpipe::cli {

// Exit codes of every verb (README, "Exit codes").
inline constexpr int kExitOk = 0;
inline constexpr int kExitDataError = 1;   // a bad input file, a failed stage
inline constexpr int kExitUsageError = 2;  // bad arguments or configuration

// The most files in parallel -j takes (run, validate); beyond the cores more only costs memory.
inline constexpr int kMaxJobs = 1024;

// A verb adds its subcommand (options bound to its own state) and returns what runs it when the
// subcommand was chosen. The returned function reports its own errors on stderr and returns the
// exit code.
using VerbRun = std::function<int()>;

VerbRun add_inspect_verb(CLI::App& app);
VerbRun add_sample_verb(CLI::App& app);
VerbRun add_copy_verb(CLI::App& app);
VerbRun add_rotation_verb(CLI::App& app);
VerbRun add_run_verb(CLI::App& app);
VerbRun add_check_verb(CLI::App& app);
VerbRun add_stages_verb(CLI::App& app);
VerbRun add_resample_verb(CLI::App& app);  // resample_verb.cc
VerbRun add_reduce_verb(CLI::App& app);    // reduce_verb.cc
VerbRun add_validate_verb(CLI::App& app);  // validate_verb.cc
VerbRun add_twists_verb(CLI::App& app);    // twists_verb.cc: the parent of export and import
VerbRun add_ik_verb(CLI::App& app);        // ik_verb.cc
VerbRun add_report_verb(CLI::App& app);    // report_verb.cc

// The sub-verbs of `twists`, added to the `twists` command.
VerbRun add_twists_export_verb(CLI::App& twists);  // twists_export_verb.cc
VerbRun add_twists_import_verb(CLI::App& twists);  // twists_import_verb.cc

}  // namespace skelpipe::cli
