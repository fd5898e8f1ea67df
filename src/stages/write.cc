// Stage `write`: writes the job's scene to its output path, atomically.
#include "skelpipe/io/gltf_writer.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {
namespace {

class WriteStage final : public Stage {
 public:
  Status run(Job& job, RunContext& ctx) const override {
    if (!job.asset) return fail("write: no scene loaded (the pipeline must start with load)");
    if (job.output.empty()) return fail("write: the pipeline has no `output`");
    std::error_code ec;
    if (!job.output.parent_path().empty()) std::filesystem::create_directories(job.output.parent_path(), ec);
    auto written = io::write_gltf(*job.asset, job.output);
    if (!written) return written.error();
    ctx.report.figures.push_back({"bytes_written", static_cast<double>(written->bytes), "B"});
    for (const std::string& w : written->warnings) ctx.report.warn("WRITE_WARNING", "", w);
    return Status::ok();
  }
};

}  // namespace

StageInfo write_stage_info() {
  return {"write", "Write the scene to the pipeline's `output` (.gltf or .glb), atomically.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            if (Status s = in.finish(); !s) return s.error();
            return std::unique_ptr<Stage>(std::make_unique<WriteStage>());
          }};
}

}  // namespace skelpipe
