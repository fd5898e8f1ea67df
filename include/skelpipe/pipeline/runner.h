// Runs a checked pipeline over its inputs: in parallel, deterministically, atomically.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "skelpipe/pipeline/config.h"
#include "skelpipe/pipeline/inputs.h"

namespace skelpipe {

struct RunOptions {
  std::vector<std::string> inputs;       // replace the file's inputs (relative to the working dir)
  std::optional<std::string> output;     // replace the file's output template
  int jobs = 0;                          // workers; 0 = the machine's cores
  bool dry_run = false;                  // plan only: say what would run or be skipped; write nothing
  ShardSpec shard;                       // this process's slice of the inputs
  bool force = false;                    // rerun files whose output is up to date
  std::string version;                   // skelpipe's version: part of every up-to-date record
  // Set by SIGINT: start no new file; files in flight are finished (the CLI aborts on a second).
  const std::atomic<bool>* interrupted = nullptr;
  std::string report;                    // --report FILE.json, checked by plan_run; empty: none
};

// planned: a dry run would run it; not_started: the run was interrupted, or stopped after a
// failure under `on_error: stop`, before this file began.
enum class FileStatus { ok, failed, skipped, planned, not_started };
std::string_view to_string(FileStatus status);  // "ok" ... "not started"

using StageTiming = StageRecord;

struct AnimationKeys {
  std::string name;
  std::size_t before = 0, after = 0;
};

struct FileResult {
  std::filesystem::path input, output;
  FileStatus status = FileStatus::planned;
  std::string error;  // with the stage and pipeline position in front
  double seconds = 0;
  std::vector<StageTiming> stages;
  std::vector<AnimationKeys> keys;
};

struct RunSummary {
  std::vector<FileResult> files;  // in input order
  int ok = 0, failed = 0, skipped = 0, planned = 0, not_started = 0;
  double seconds = 0;
  int jobs = 1;
};

// The plan: the inputs of this shard and their output paths, checked before anything is read
// or written (config errors, exit 2, at the output's YAML position or the flag): two inputs to
// one output; any file of an output (main file, .bin, image copies: io/asset_files.h) or the
// report that would replace a file the run reads (any input, or a buffer or image an input
// refers to, found from the inputs' JSON alone) or a file of another output, whatever
// `overwrite` says; an existing sidecar that no previous output claims, unless `overwrite: true`;
// a report whose folder does not exist. Every shard checks against every input's files.
struct PlannedFile {
  std::filesystem::path input, output;
  std::filesystem::path base;  // the folder the input was found under (InputFile::base): Job::input_base
};
Result<std::vector<PlannedFile>> plan_run(const Pipeline& pipeline, const RunOptions& options);

// Up to date. An output is skipped only when a record of what made it is found beside it and
// still holds: the contents (size and XXH64) of the input and of every file it refers to
// (buffers[].uri, images[].uri), of the pipeline file and of every file a stage's options name
// (a validate rules file); every stage's effective option values after --set, defaults
// included; skelpipe's version; and the (size, mtime_ns, inode) stamp of the output and of its
// own sidecars, as the run that wrote them left them.
//
// Inputs are compared by content, not by time: copies, `git checkout`, `cp -p`, coarse or skewed
// clocks on cluster file systems and same-second rewrites all mislead a time stamp, and reading an
// input costs little next to running it. Outputs are compared by stamp: skelpipe replaces an
// output by renaming a new file over it (a new inode), so a stamp sees any rewrite, by this tool
// or another, without hashing the output (only its JSON is read, for the names of its sidecars).
//
// The record is one small JSON file per output, `<output folder>/.skelpipe-state/<output name>.json`,
// written atomically (temporary file + rename) after the output, by the worker that wrote the
// output and by nobody else: no two workers of a run, and no two shards of a Slurm array (their
// slices are disjoint), ever write one record, so there is nothing to lock, on NFS or elsewhere;
// the shared folder `.skelpipe-state` is only ever created, never rewritten. A crash between output
// and record leaves the old record, which no longer matches the new output's stamp: the file
// reruns. A missing or unreadable record means "run".
std::filesystem::path state_path(const std::filesystem::path& output);
bool up_to_date(const Pipeline& pipeline, const PlannedFile& file, const RunOptions& options);

// The files of a glTF asset: the file itself, then its external buffers and images (relative
// URIs resolved against its folder; data: URIs left out). Just the file when it cannot be parsed.
// The paths of io::files_read() (io/asset_files.h), for the up-to-date record.
std::vector<std::filesystem::path> asset_files(const std::filesystem::path& file);

// Called once per finished file, from the worker that ran it (calls are serialised).
using ProgressFn = std::function<void(const FileResult&, std::size_t done, std::size_t total)>;

RunSummary run_pipeline(const Pipeline& pipeline, const std::vector<PlannedFile>& plan,
                        const RunOptions& options, const ProgressFn& progress = {});

// The run report (--report FILE.json) as JSON text.
std::string report_json(const Pipeline& pipeline, const RunSummary& summary);

}  // namespace skelpipe
