// Stage `report`: one self-contained HTML page per input, and an index page for the batch, that a
// person reads to judge what the pipeline did.
//
//   - report: { output: "{stem}.html", index: "index.html", frames: 6 }
//
// The page (no network, no script, charts as inline SVG, pictures as embedded PNG) shows, per
// animation: its keys after each stage; the joint error over time (sample/error_metric.h's four
// points per moved node, largest over the nodes) and, when the asset has a skinned mesh, the
// skinned-vertex error over time (mesh/vertex_error.h), both of the scene now against the file as
// read (io/source_scene.h); the curves stages recorded (StageReport::series: IK's foot height and
// speed before and after); a contact sheet, the skinned mesh at `frames` evenly spaced times
// before (grey) and after (blue), front and side views (mesh/raster.h), also written beside the
// page as "<page stem>_<animation>.png". Then every stage's warnings and validation findings with
// their glTF paths, and every stage's figures.
//
// The index (a file of the whole run, rewritten as each input finishes, atomically) lists every
// input reported so far, worst first: by skinned-vertex error, then joint error, then warnings.
// Both templates are filled as the pipeline's `output` is; the page must name the input ({stem}
// or {name}), the index must not (it is one file for the run). The scene is not changed.
#pragma once

#include <memory>
#include <string>

#include "skelpipe/error.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {

struct ReportOptions {
  std::string output = "{stem}.html";
  std::string index;  // empty: no index
  int frames = 6;     // contact sheet columns; 0: no pictures
};

// Times at most sampled for one chart curve (a longer clip is sampled uniformly).
inline constexpr std::size_t kMaxChartTimes = 1500;

Result<ReportOptions> read_report_options(OptionReader& in);
// `before`: what the pages compare against (the file of `skelpipe report IN BEFORE`), matched
// animation by animation by their index in the file; null: each input as its file has it.
// Precondition: `before` has the nodes of every input (the verb checks names and count).
std::unique_ptr<Stage> make_report_stage(ReportOptions options, std::shared_ptr<const Scene> before = nullptr);
StageInfo report_stage_info();

}  // namespace skelpipe
