// A pipeline file: inputs, a chain of stages, an output. The whole file is checked here, before
// any input is read: unknown stages or options (with a "did you mean"), wrong types, values out of
// range and inputs that match nothing are errors naming the YAML file, line and column.
//
//   version: 1
//   inputs: ["clips/**/*.glb"]        # files, folders or globs, relative to this file
//   output: "out/{stem}_30fps.glb"    # {stem} {name} {ext} {dir}; .gltf or .glb
//   on_error: continue                # or stop
//   stages:
//     - load: {}
//     - resample: { id: coarse, fps: 10 }   # `id`: a name for --set (any stage may have one)
//     - resample: { fps: 30 }
//     - write: {}
//
// Every error of the file is reported in one pass (check_pipeline), in file order: an error in
// one stage's options does not hide the next stage's, nor a bad `output` an unknown key, nor one
// bad option of a stage another (OptionReader::all_errors). Errors that follow from
// another one are left out: a misspelled key (`ouptut`, "did you mean `output`?") is not also
// reported as missing, a stage whose options are wrong still counts as given.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {

enum class OnError { stop, continue_on };

struct StageInstance {
  std::string name;
  std::unique_ptr<Stage> stage;
  std::string where;  // "pipeline/x.yaml:7:5"
  std::string id;     // the entry's `id:`, empty when it has none
  // What the stage was made from, for the runner's up-to-date check: every option's effective
  // value (after --set, defaults included) and the files its options name (a rules file).
  std::vector<std::string> options;
  std::vector<std::filesystem::path> files;
};

struct Pipeline {
  std::filesystem::path file;
  std::vector<std::string> inputs;  // as written; resolve with expand_inputs against file's folder
  std::string inputs_where;         // position of `inputs`, for errors
  std::string output;               // template; empty when nothing is written
  std::string output_where;
  OnError on_error = OnError::stop;
  bool overwrite = false;           // let an output's sidecars replace files no previous output
                                    // claims; never an input or a file an input refers to
  std::vector<StageInstance> stages;

  // The pipeline file's folder ("." for a file named without one).
  std::filesystem::path folder() const {
    return file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  }
};

// --set TARGET.OPTION=VALUE replaces an option, over the file's value. TARGET is
//   - a stage name (`resample.fps=30`): every stage of that name, however many there are;
//   - NAME#N (`resample#2.fps=30`): the N-th stage of that name in the file, counting from 1;
//   - an id (`coarse.fps=10`): the stage whose entry says `id: coarse`.
// An id is letters, digits, `_` and `-`, unique in the file and not the name of a stage (so that
// TARGET always means one thing); `id` is reserved: no stage has an option of that name.
// A TARGET that matches no stage is an error naming the --set as typed.
struct OptionOverride {
  std::string stage, option, value;  // stage: the TARGET as typed
  std::string text;                  // the whole argument as typed; empty: STAGE.OPTION=VALUE
  // "resample#2.fps=30", as typed (or rebuilt from the parts).
  std::string typed() const { return text.empty() ? stage + "." + option + "=" + value : text; }
};
Result<OptionOverride> parse_override(std::string_view text);

// How many errors check_pipeline lists; past that it counts them.
inline constexpr std::size_t kMaxPipelineErrors = 50;

// The outcome of checking a pipeline file: the pipeline when there is no error, else every error
// found (config errors, exit 2): the file's in file order (each starts with FILE:LINE:COL), then
// those of --set arguments that match no stage; the first kMaxPipelineErrors of them, and how
// many more there are.
struct PipelineCheck {
  std::optional<Pipeline> pipeline;
  std::vector<Error> errors;
  std::size_t more_errors = 0;
  bool ok() const { return pipeline.has_value(); }
};
PipelineCheck check_pipeline(const std::filesystem::path& file, const StageRegistry& registry,
                             std::span<const OptionOverride> overrides = {});

// Loads and checks a pipeline file: check_pipeline's pipeline, or its first error.
Result<Pipeline> load_pipeline(const std::filesystem::path& file, const StageRegistry& registry,
                               std::span<const OptionOverride> overrides = {});

}  // namespace skelpipe
