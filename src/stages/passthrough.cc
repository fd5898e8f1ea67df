// Stage `passthrough`: changes nothing. It exists so that a pipeline of load -> passthrough ->
// write tests the whole mechanism (and proves that untouched data round trips).
#include "skelpipe/stages/stage.h"

namespace skelpipe {
namespace {

class PassthroughStage final : public Stage {
 public:
  Status run(Job& job, RunContext& ctx) const override {
    if (!job.asset) return fail("passthrough: no scene loaded (the pipeline must start with load)");
    std::size_t keys = 0;
    for (const Animation& a : job.asset->scene.animations)
      for (const Sampler& s : a.samplers) keys += s.key_count();
    ctx.report.figures.push_back({"keys", static_cast<double>(keys), ""});
    return Status::ok();
  }
};

}  // namespace

StageInfo passthrough_stage_info() {
  return {"passthrough", "Change nothing (tests a pipeline end to end); reports the key count.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            if (Status s = in.finish(); !s) return s.error();
            return std::unique_ptr<Stage>(std::make_unique<PassthroughStage>());
          }};
}

}  // namespace skelpipe
