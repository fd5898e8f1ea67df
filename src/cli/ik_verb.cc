// skelpipe ik IN OUT --lock LeftFoot:LeftUpLeg --lock RightFoot:RightUpLeg: foot locking with the
// `ik` stage on one file.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/common.h"
#include "cli/numbers.h"
#include "cli/stage_verb.h"
#include "skelpipe/io/gltf_writer.h"
#include "skelpipe/stages/ik.h"

namespace skelpipe::cli {

VerbRun add_ik_verb(CLI::App& app) {
  struct Args {
    std::string in, out;
    std::vector<std::string> locks;
    double blend_s = 0.1;
    bool no_orientation = false;
    std::shared_ptr<StageFlags> flags;
  };
  auto args = std::make_shared<Args>();
  const StageInfo info = ik_stage_info();
  CLI::App* cmd = app.add_subcommand(
      "ik", "Lock feet during their contacts with inverse kinematics (the `ik` stage's lock_contacts)");
  cmd->add_option("IN", args->in, "input .gltf or .glb")->required();
  cmd->add_option("OUT", args->out, "output .gltf (+ .bin beside it) or .glb")->required();
  cmd->add_option("--lock", args->locks,
                  "EFFECTOR:CHAIN_ROOT (joint names or node indices): lock this effector during its detected "
                  "contacts, turning the joints from CHAIN_ROOT down to it; repeatable")
      ->type_name("EFFECTOR:ROOT")
      ->required();
  add_number_option(*cmd, "--blend-s", args->blend_s,
                    {.doc = "ease in and out of each contact over this time; default 0.1", .unit = "s", .min = 0,
                     .max = 60});
  cmd->add_flag("--no-orientation", args->no_orientation, "hold the feet's positions only, not their rotations");
  args->flags = add_stage_flags(*cmd, info);
  cmd->footer(
      "Each --lock is a lock_contacts constraint with automatic contact detection (thresholds from the rig's "
      "height and the clip); all of them solve together per frame. Only the joints that turn get new rotation "
      "keys; everything else is written as it was read. Prints per constraint the horizontal slide during "
      "contacts before -> after and the frames out of reach. The other options (reach targets, limits, given "
      "contact frames) come from a pipeline file: `skelpipe stages ik`.\n\n"
      "Examples:\n  skelpipe ik walk.glb walk_locked.glb --lock LeftFoot:LeftUpLeg --lock RightFoot:RightUpLeg\n"
      "  skelpipe ik walk.glb out.glb --lock LeftFoot:LeftUpLeg --solver.method two_bone --root.adjust-height\n"
      "  skelpipe ik walk.glb out.glb --lock 12:9 --animations walk --strict");

  return [args] {
    MapOptionSource source(args->flags->given(), "ik", MapOptionSource::Names::flags);
    OptionReader reader(&source, "ik");
    auto options = read_ik_options(reader);
    if (!options) {
      print_error(options.error());
      return kExitUsageError;
    }
    for (const std::string& lock : args->locks) {
      const std::size_t colon = lock.rfind(':');
      if (colon == std::string::npos || colon == 0 || colon + 1 == lock.size()) {
        print_error(fail("ik: --lock: expected EFFECTOR:CHAIN_ROOT (e.g. LeftFoot:LeftUpLeg), got \"", lock, "\""));
        return kExitUsageError;
      }
      IkConstraint c;
      c.kind = IkConstraintKind::lock_contacts;
      c.effector = lock.substr(0, colon);
      c.chain_root = lock.substr(colon + 1);
      c.orientation = !args->no_orientation;
      c.blend_s = args->blend_s;
      options->constraints.push_back(std::move(c));
    }
    int exit_code = kExitOk;
    auto asset = load_input(args->in, args->out, exit_code);
    if (!asset) return exit_code;
    auto report = apply_ik(asset->scene, *options);
    if (!report) {
      print_error(report.error().at(args->in));
      return kExitDataError;
    }
    StageReport stage_report;
    stage_report.warnings = report->warnings;
    print_warnings(stage_report, args->in);
    auto written = io::write_gltf(*asset, args->out);
    if (!written) {
      print_error(written.error());
      return kExitDataError;
    }
    for (const std::string& w : written->warnings) std::cerr << "warning: " << args->out << ": " << w << "\n";
    for (const IkAnimationReport& a : report->animations) {
      char line[256];
      std::snprintf(line, sizeof line, "animations[%zu] \"%s\": %zu frames, %zu solved, %.3g iterations/frame (max %d), "
                    "%zu joints moved\n", a.animation, a.name.c_str(), a.frames, a.frames_solved, a.iterations_mean,
                    a.iterations_max, a.moved_joints.size());
      std::cout << line;
      for (std::size_t c = 0; c < a.constraints.size(); ++c) {
        const IkConstraintReport& r = a.constraints[c];
        std::snprintf(line, sizeof line,
                      "  constraints[%zu] %s: %zu contacts, slide %.4g m -> %.4g m, %zu frames out of reach\n", c,
                      r.effector.c_str(), r.contacts, r.slide_before_m, r.slide_after_m, r.frames_out_of_reach);
        std::cout << line;
      }
    }
    std::cout << "wrote " << args->out << " (" << written->bytes << " bytes)\n";
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
