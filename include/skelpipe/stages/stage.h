// A stage is a thin wrapper around a pure function: the function does the work (and most tests
// call it); the stage reads options and plugs it into a pipeline.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/model/finding.h"
#include "skelpipe/stages/option_reader.h"
#include "skelpipe/util/write_claims.h"

namespace skelpipe {

struct StageReport;

// A curve a stage measured over a clip's timeline (IK: a foot's height before and after), for the
// `report` stage's charts. Not in `run --report`'s JSON, which keeps figures.
struct Series {
  std::string name;   // "animations[0].constraints[0].foot_height_after_m": as a figure is named
  std::string unit;   // "m"
  std::string label;  // for people: "LeftFoot height after"
  std::string chart;  // the chart it is drawn in with the stage's others of that name: "foot height"
  std::vector<double> t, y;  // times (s) and values, as many of each
};

struct StageRecord;

// One file going through a pipeline.
struct Job {
  std::filesystem::path input;
  std::filesystem::path output;    // empty when the pipeline writes nothing
  std::optional<io::Asset> asset;  // set by `load`
  // The folder the input was found under (pipeline/inputs.h InputFile::base): what {dir} of a
  // stage's own file template is relative to. Empty: the input's own folder.
  std::filesystem::path input_base;
  // The stages run on this job so far, in order, with their reports (the `report` stage draws
  // them). The runner appends each stage's record after it ran.
  std::vector<StageRecord> done;
};

// Figures a stage reports for one file ("max_error_m": 4.2e-5), shown in the run report.
struct Figure {
  Figure(std::string name_, double value_, std::string unit_ = {}, std::string label_ = {})
      : name(std::move(name_)), value(value_), unit(std::move(unit_)), label(std::move(label_)) {}
  std::string name;
  double value = 0;
  std::string unit;
  std::string label;  // what an index names, for people: the node's name of "worst_node"
};

// The name a report shows for node `node` of `scene`: its glTF name, else "node N"; empty for an
// invalid id (nothing measured).
std::string report_node_name(const Scene& scene, NodeId node);

// What a stage warns about in one file, as data: `skelpipe run` prints text() (or, for `validate`,
// the finding's own line), `run --report` keeps every field, and a stage with a `strict` option
// turns its own warnings into an error.
struct StageWarning {
  std::string code;                     // UPPER_SNAKE: "IK_UNREACHABLE"; validate: the check's code
  Severity severity = Severity::warning;
  std::string path;                     // glTF path: "animations[0]", "nodes[4]"; empty: the file
  std::optional<double> time_s;         // the clip time it is about, when there is one
  std::string message;                  // names the node, joint, key where there are some
  // "IK_UNREACHABLE at t=1.25 s, animations[0]: effector LeftFoot, 3.2 cm short" (without the
  // severity, which the printer puts first: "warning: FILE: TEXT").
  std::string text() const;
  bool operator==(const StageWarning&) const = default;
};

struct StageReport {
  std::vector<Figure> figures;
  std::vector<StageWarning> warnings;
  std::vector<Series> series;
  std::vector<std::filesystem::path> files;  // side files the stage wrote (stages/side_files.h)
  // A warning of severity `warning`.
  void warn(std::string code, std::string path, std::string message, std::optional<double> time_s = std::nullopt);
};

// What one stage did to one job.
struct StageRecord {
  std::string stage;  // its YAML name: "resample"
  double seconds = 0;
  StageReport report;
};

struct RunContext {
  StageReport& report;
  std::filesystem::path config_dir;  // relative paths in options resolve against this
  // The run's registry of files stages write besides its outputs (claim them all before writing
  // any); null outside a pipeline run (a verb: one input, nothing to share files with).
  WriteClaims* claims = nullptr;
};

class Stage {
 public:
  virtual ~Stage() = default;
  // Changes `job` in place. After an error the runner throws the job away; nothing
  // half-processed is ever written.
  virtual Status run(Job& job, RunContext& ctx) const = 0;
};

struct StageInfo {
  std::string_view name;     // YAML key, snake_case: "resample"
  std::string_view summary;  // one line, shown by `skelpipe stages`
  std::function<Result<std::unique_ptr<Stage>>(OptionReader&)> make;
};

// The stages a pipeline can name. Registration is one explicit list (builtin.cc), not static
// self-registration: linkers drop unreferenced objects from static libraries without a word.
class StageRegistry {
 public:
  void add(StageInfo info);
  const StageInfo* find(std::string_view name) const;
  const std::vector<StageInfo>& all() const { return stages_; }
  std::vector<std::string> names() const;

 private:
  std::vector<StageInfo> stages_;
};

void register_builtin_stages(StageRegistry& registry);

// The built-in stages (one file each in src/stages/).
StageInfo load_stage_info();
StageInfo write_stage_info();
StageInfo passthrough_stage_info();
StageInfo resample_stage_info();  // stages/resample.h
StageInfo reduce_stage_info();    // stages/reduce.h
StageInfo validate_stage_info();  // stages/validate.h
StageInfo twists_stage_info();    // stages/twists.h

}  // namespace skelpipe
