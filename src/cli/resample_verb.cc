// skelpipe resample IN OUT --fps 30: the `resample` stage on one file.
#include <cstdio>
#include <ostream>

#include "cli/common.h"
#include "cli/stage_verb.h"
#include "skelpipe/stages/resample.h"

namespace skelpipe::cli {

VerbRun add_resample_verb(CLI::App& app) {
  return add_stage_verb(
      app, resample_stage_info(),
      "Resample animations onto a uniform time grid (same options as the `resample` stage)",
      "Values at the new times are the input's exact samples (STEP, LINEAR with slerp, CUBICSPLINE); "
      "the output is LINEAR, rotations share a hemisphere key to key, and the clip's last key time "
      "is always kept, so the duration (the last key time) never changes; the output starts at --start "
      "(0, where players start a clip). --measure-error reports the world-space error against the "
      "input over the whole clip, measured as `reduce` does. Everything that is not animation is "
      "written as it was read.\n\n"
      "Examples:\n  skelpipe resample walk.glb walk_30fps.glb --fps 30\n"
      "  skelpipe resample walk.glb walk_keys.glb --times 0,0.5,1 --animations walk --interpolation keep",
      [](const Scene& scene, const StageReport& report, std::ostream& out) {
        for (std::size_t i = 0; i < scene.animations.size(); ++i) {
          const std::string at = "animations[" + std::to_string(i) + "].";
          auto before = find_figure(report, at + "keys_before");
          auto after = find_figure(report, at + "keys_after");
          auto times = find_figure(report, at + "times");
          if (!before || !after) continue;
          out << "animations[" << i << "] \"" << scene.animations[i].name << "\": " << *before << " -> "
              << counted(static_cast<std::size_t>(*after), "key") << " ("
              << counted(static_cast<std::size_t>(times ? *times : 0), "time") << ")";
          if (auto max_m = find_figure(report, at + "max_error_m")) {
            char line[160];
            std::snprintf(line, sizeof line, ", max error %.4g m at t=%.4g s", *max_m,
                          find_figure(report, at + "worst_time_s").value_or(0));
            out << line;
            if (auto w = find_figure(report, at + "max_weight_error")) out << ", weights " << *w;
          }
          out << "\n" << vertex_error_line(report, at);
        }
      });
}

}  // namespace skelpipe::cli
