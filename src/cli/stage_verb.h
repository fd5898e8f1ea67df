// One-shot verbs that run a single stage on one file: `skelpipe resample IN OUT --fps 30`.
// The verb's flags are the stage's options, taken from the stage's one declaration (its
// StageInfo): option `tolerance_m` is the flag `--tolerance-m`, a boolean option is a flag that
// sets it to true, a list is comma-separated (`--animations walk,run`). The flags go through a
// MapOptionSource into StageInfo::make, so the verb checks exactly what a pipeline file would.
#pragma once

#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cli/verbs.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe::cli {

// Prints what the stage did (from its report) on `out`; `scene` is the scene after the stage.
using StageSummary = std::function<void(const Scene& scene, const StageReport& report, std::ostream& out)>;

// Adds subcommand `info.name`: load IN, run the stage, write OUT (.gltf or .glb). Exit codes:
// 0 done; 1 IN cannot be read, the stage fails or OUT cannot be written; 2 bad flags or options,
// or a file of OUT that would replace IN or a file IN refers to (cli/common.h, load_input).
VerbRun add_stage_verb(CLI::App& app, const StageInfo& info, std::string description,
                       std::string footer, StageSummary summary);

// The stage's options as flags of `cmd`, made as add_stage_verb makes them, except the options
// named in `skip` (a verb that takes one as a positional argument); `aliases` adds a flag
// spelling to an option ({"animations", "--animation"}). given() is what the user set, as
// (option, value) pairs for a MapOptionSource.
struct StageFlags {
  struct Flag {
    std::string option;  // the stage's option name
    bool boolean = false;
    std::string text;
    bool set = false;
    CLI::Option* cli = nullptr;
  };
  std::vector<Flag> flags;
  std::vector<std::pair<std::string, std::string>> given() const;
};
std::shared_ptr<StageFlags> add_stage_flags(
    CLI::App& cmd, const StageInfo& info, std::span<const std::string_view> skip = {},
    std::span<const std::pair<std::string_view, std::string_view>> aliases = {});

// The value of figure `name` in `report`, if the stage reported it.
std::optional<double> find_figure(const StageReport& report, std::string_view name);

// "    skinned vertices: max 1.2e-04 m, mean 3e-06 m, worst meshes[0].primitives[0] vertex 17, joint
// Head at t=0.5 s\n" from the vertex_error_* figures of animation prefix `at` ("animations[0].");
// empty when the stage measured none (no skinned mesh).
std::string vertex_error_line(const StageReport& report, std::string_view at);

}  // namespace skelpipe::cli
