// skelpipe reduce IN OUT --tolerance-m 1e-4: the `reduce` stage on one file.
#include <cstdio>
#include <ostream>

#include "cli/common.h"
#include "cli/stage_verb.h"
#include "skelpipe/stages/reduce.h"

namespace skelpipe::cli {

VerbRun add_reduce_verb(CLI::App& app) {
  return add_stage_verb(
      app, reduce_stage_info(),
      "Drop keyframes within a world-space tolerance (same options as the `reduce` stage)",
      "The error is measured through the whole hierarchy over the whole clip (every key time, the "
      "midpoints between them, 32 points across each CUBICSPLINE segment, and just before each STEP "
      "jump): each moved node's position and three points --shell-m from it along its axes. After "
      "reducing, the stage measures the real error and puts keys back until it is <= --tolerance-m "
      "(or --tolerance-of-height times the rig's height, its +Y extent at rest); the figures printed "
      "are that measurement. With a skinned mesh the skinned vertices are measured too, and "
      "--tolerance-vertex-m bounds them (the joint tolerance is derived from the vertices' lever "
      "over their joints: mesh/vertex_error.h).\n\n"
      "Examples:\n  skelpipe reduce walk.glb walk_small.glb --tolerance-m 1e-4\n"
      "  skelpipe reduce mocap.glb mocap_small.glb --tolerance-m 5e-4 --drop-rest --max-gap-s 1\n"
      "  skelpipe reduce fox_cm.glb fox_small.glb --tolerance-of-height 1e-4\n"
      "  skelpipe reduce walk.glb walk_small.glb --tolerance-vertex-m 1e-3",
      [](const Scene& scene, const StageReport& report, std::ostream& out) {
        const double height = find_figure(report, "skeleton_height_m").value_or(1.0);
        for (std::size_t i = 0; i < scene.animations.size(); ++i) {
          const std::string at = "animations[" + std::to_string(i) + "].";
          auto before = find_figure(report, at + "keys_before");
          auto after = find_figure(report, at + "keys_after");
          if (!before || !after) continue;
          const double max_m = find_figure(report, at + "max_error_m").value_or(0);
          const double mean_m = find_figure(report, at + "mean_error_m").value_or(0);
          const int worst = static_cast<int>(find_figure(report, at + "worst_node").value_or(-1));
          const double worst_t = find_figure(report, at + "worst_time_s").value_or(0);
          char line[512];
          std::snprintf(line, sizeof line,
                        "animations[%zu] \"%s\": %.0f -> %.0f key%s (%.1f%%), max error %.4g m "
                        "(%.3g of height %.3g m), mean %.3g m",
                        i, scene.animations[i].name.c_str(), *before, *after, *after == 1 ? "" : "s",
                        *before > 0 ? 100.0 * *after / *before : 100.0, max_m, max_m / height, height,
                        mean_m);
          out << line;
          if (worst >= 0 && static_cast<std::size_t>(worst) < scene.nodes.size()) {
            std::snprintf(line, sizeof line, ", worst at node %d \"%s\", t=%.4g s", worst,
                          scene.nodes[static_cast<std::size_t>(worst)].name.c_str(), worst_t);
            out << line;
          }
          const double restored = find_figure(report, at + "keys_restored").value_or(0);
          if (restored > 0) out << "; " << counted(static_cast<std::size_t>(restored), "key") << " put back after measuring";
          out << "\n" << vertex_error_line(report, at);
          for (const char* path : {"translation", "rotation", "scale", "weights"}) {
            auto pb = find_figure(report, at + path + ".keys_before");
            auto pa = find_figure(report, at + path + ".keys_after");
            if (pb && pa) out << "    " << path << ": " << *pb << " -> " << *pa << "\n";
          }
        }
      });
}

}  // namespace skelpipe::cli
