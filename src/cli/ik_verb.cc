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
    double max_speed_mps = 0, max_height_m = 0, min_duration_s = 0;
    CLI::Option *max_speed = nullptr, *max_height = nullptr, *min_duration = nullptr;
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
  args->max_speed = add_number_option(
      *cmd, "--max-speed-mps", args->max_speed_mps,
      {.doc = "contact detection: enter a contact below this speed; default auto (from the rig's height and the clip)",
       .unit = "m/s", .min = 0, .min_exclusive = true});
  args->max_height = add_number_option(
      *cmd, "--max-height-m", args->max_height_m,
      {.doc = "contact detection: enter a contact below this height above the clip's lowest point; default auto",
       .unit = "m", .min = 0, .min_exclusive = true});
  args->min_duration = add_number_option(
      *cmd, "--min-duration-s", args->min_duration_s,
      {.doc = "contact detection: shorter contacts are dropped; default the stage's", .unit = "s", .min = 0,
       .max = 3600});
  cmd->add_flag("--no-orientation", args->no_orientation, "hold the feet's positions only, not their rotations");
  args->flags = add_stage_flags(*cmd, info);
  cmd->footer(
      "Each --lock is a lock_contacts constraint with automatic contact detection (thresholds from the rig's "
      "height and the clip); all of them solve together per frame. Only the joints that turn get new rotation "
      "keys; everything else is written as it was read. Prints per constraint the horizontal slide during "
      "contacts before -> after, the frames out of reach and the contact thresholds used (--max-speed-mps, "
      "--max-height-m and --min-duration-s apply to every --lock) and, with a skinned mesh, how far the skinned "
      "vertices moved (max, mean, where). The other options (reach targets, limits, given "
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
    for (const std::string& lock : args->locks)
      if (lock.find(':') == std::string::npos || lock.front() == ':' || lock.back() == ':') {
        print_error(fail("ik: --lock: expected EFFECTOR:CHAIN_ROOT (e.g. LeftFoot:LeftUpLeg), got \"", lock, "\""));
        return kExitUsageError;
      }
    int exit_code = kExitOk;
    auto asset = load_input(args->in, args->out, exit_code);
    if (!asset) return exit_code;
    // Split each --lock where both sides are joints of the file (joint names may hold ':').
    for (const std::string& lock : args->locks) {
      auto sides = split_ik_lock(asset->scene, lock);
      if (!sides) {
        print_error(sides.error().at(args->in));
        return kExitUsageError;
      }
      IkConstraint c;
      c.kind = IkConstraintKind::lock_contacts;
      c.effector = sides->first;
      c.chain_root = sides->second;
      c.orientation = !args->no_orientation;
      c.blend_s = args->blend_s;
      if (args->max_speed->count()) c.detect.max_speed_mps = args->max_speed_mps;
      if (args->max_height->count()) c.detect.max_height_m = args->max_height_m;
      if (args->min_duration->count()) c.detect.min_duration_s = args->min_duration_s;
      options->constraints.push_back(std::move(c));
    }
    StageReport stage_report;
    auto report = run_ik(*asset, *options, stage_report);
    if (!report) {
      print_error(report.error().at(args->in));
      return kExitDataError;
    }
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
                      "  constraints[%zu] %s: %zu contacts, slide %.4g m -> %.4g m, %zu frames out of reach; "
                      "contacts below %.3g m/s and %.3g m\n",
                      c, r.effector.c_str(), r.contacts, r.slide_before_m, r.slide_after_m, r.frames_out_of_reach,
                      r.max_speed_mps, r.max_height_m);
        std::cout << line;
      }
      std::cout << vertex_error_line(stage_report, "animations[" + std::to_string(a.animation) + "].");
    }
    std::cout << "wrote " << args->out << " (" << written->bytes << " bytes)\n";
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
