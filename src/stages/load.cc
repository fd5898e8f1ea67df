// Stage `load`: reads the job's input file.
#include "skelpipe/stages/stage.h"

namespace skelpipe {
namespace {

class LoadStage final : public Stage {
 public:
  Status run(Job& job, RunContext& ctx) const override {
    auto asset = io::read_gltf(job.input);
    if (!asset) return asset.error();
    for (const std::string& w : asset->warnings) ctx.report.warn("READ_WARNING", "", w);
    job.asset = std::move(*asset);
    return Status::ok();
  }
};

}  // namespace

StageInfo load_stage_info() {
  return {"load", "Read the input glTF (.gltf or .glb); every pipeline starts with it.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            if (Status s = in.finish(); !s) return s.error();
            return std::unique_ptr<Stage>(std::make_unique<LoadStage>());
          }};
}

}  // namespace skelpipe
