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
  bool dry_run = false;                  // plan only: list what would run
  ShardSpec shard;                       // this process's slice of the inputs
  bool force = false;                    // rerun files whose output is up to date
  const std::atomic<bool>* interrupted = nullptr;  // set by SIGINT: finish nothing new
  std::string report;                    // --report FILE.json, checked by plan_run; empty: none
};

enum class FileStatus { ok, failed, skipped, planned, interrupted };
std::string_view to_string(FileStatus status);

struct StageTiming {
  std::string stage;
  double seconds = 0;
  StageReport report;
};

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
  int ok = 0, failed = 0, skipped = 0, interrupted = 0;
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
};
Result<std::vector<PlannedFile>> plan_run(const Pipeline& pipeline, const RunOptions& options);

// Called once per finished file, from the worker that ran it (calls are serialised).
using ProgressFn = std::function<void(const FileResult&, std::size_t done, std::size_t total)>;

RunSummary run_pipeline(const Pipeline& pipeline, const std::vector<PlannedFile>& plan,
                        const RunOptions& options, const ProgressFn& progress = {});

// The run report (--report FILE.json) as JSON text.
std::string report_json(const Pipeline& pipeline, const RunSummary& summary);

}  // namespace skelpipe
