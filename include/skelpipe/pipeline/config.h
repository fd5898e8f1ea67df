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
//     - resample: { fps: 30 }
//     - write: {}
#pragma once

#include <filesystem>
#include <memory>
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
  bool overwrite = false;           // allow an output to replace its own input
  std::vector<StageInstance> stages;

  // The pipeline file's folder ("." for a file named without one).
  std::filesystem::path folder() const {
    return file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  }
};

// --set STAGE.OPTION=VALUE: replaces the option of every stage of that name.
struct OptionOverride {
  std::string stage, option, value;
};
Result<OptionOverride> parse_override(std::string_view text);

// Loads and checks a pipeline file. Errors are config errors (exit 2).
Result<Pipeline> load_pipeline(const std::filesystem::path& file, const StageRegistry& registry,
                               std::span<const OptionOverride> overrides = {});

}  // namespace skelpipe
