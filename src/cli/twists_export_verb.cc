// skelpipe twists export IN OUT.npz: the `twists` stage with `export: OUT` on one file.
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/common.h"
#include "cli/stage_verb.h"
#include "skelpipe/io/asset_files.h"
#include "skelpipe/stages/resample.h"
#include "skelpipe/stages/twists.h"

namespace skelpipe::cli {
namespace {

// The maxima of one clip, from the stage's figures (stages/twists.h).
void print_clip(const StageReport& report, const std::string& at, const std::string& file,
                const TwistsOptions& options, std::ostream& out) {
  auto label = [&](const std::string& name) -> std::string {
    for (const Figure& f : report.figures)
      if (f.name == at + name) return f.label;
    return {};
  };
  char line[512];
  std::snprintf(line, sizeof line,
                "wrote %s (reference %s, up %s): %s x %s; max angle range %.4g deg (%s), max speed %.4g deg/s (%s), "
                "%zu source hemisphere flips, %zu steps over max_step_deg\n",
                file.c_str(), std::string(to_string(options.reference)).c_str(),
                std::string(to_string(options.up)).c_str(), counted(static_cast<std::size_t>(find_figure(report, at + "frames").value_or(0)), "frame").c_str(),
                counted(static_cast<std::size_t>(find_figure(report, at + "joints").value_or(0)), "joint").c_str(),
                find_figure(report, at + "max_angle_range_deg").value_or(0), label("max_angle_range_deg").c_str(),
                find_figure(report, at + "max_speed_deg_s").value_or(0), label("max_speed_deg_s").c_str(),
                static_cast<std::size_t>(find_figure(report, at + "hemisphere_flips").value_or(0)),
                static_cast<std::size_t>(find_figure(report, at + "steps_over_max_step").value_or(0)));
  out << line;
}

}  // namespace

VerbRun add_twists_export_verb(CLI::App& twists) {
  struct Args {
    std::string in, out;
    std::shared_ptr<StageFlags> flags;
  };
  auto args = std::make_shared<Args>();
  const StageInfo info = twists_stage_info();
  CLI::App* cmd = twists.add_subcommand(
      "export", "Export poses as exponential coordinates and twists (.npz in SMPL / AMASS layout, or .json)");
  cmd->add_option("IN", args->in, "input .gltf or .glb")->required();
  cmd->add_option("OUT", args->out,
                  "output .npz or .json; a template as the stage's `export` ({stem}, {name}, {dir}, "
                  "{animation}, {skin})")
      ->required();
  constexpr std::string_view kSkip[] = {"export"};
  constexpr std::pair<std::string_view, std::string_view> kAliases[] = {{"animations", "--animation"}};
  args->flags = add_stage_flags(*cmd, info, kSkip, kAliases);
  cmd->footer(
      "Keys: poses [F, 3J], trans [F, 3] (the root at J0 + trans), times [F], mocap_framerate (0 when the "
      "frames are not uniform), joint_names [J], parents [J], reference, up, twists [F, J, 6] (local, v "
      "first), spatial_twists [F, J, 6] (product of exponentials at rest), rest_translations [J, 3], "
      "offsets [F, J, 3]. With --up z the roots turn by +90 deg about X (AMASS's Z-up world). One file "
      "holds one animation of one skin: with several, select one (--animation, --skin) or put "
      "{animation} / {skin} in OUT. Options and figures: `skelpipe stages twists`.\n\n"
      "Examples:\n  skelpipe twists export walk.glb walk.npz --reference world_aligned --up z\n"
      "  skelpipe twists export clips.glb 'out/{animation}.npz' --fps 30");

  return [args] {
    // OUT is the stage's `export`; its errors name OUT rather than a flag.
    if (Status s = check_twists_template(args->out); !s) {
      print_error(s.error().at("OUT"));
      return kExitUsageError;
    }
    std::vector<std::pair<std::string, std::string>> given = args->flags->given();
    given.emplace_back("export", args->out);
    MapOptionSource source(std::move(given), "twists export", MapOptionSource::Names::flags);
    OptionReader reader(&source, "twists");
    auto options = read_twists_options(reader);
    if (!options) {
      print_error(options.error());
      return kExitUsageError;
    }
    auto asset = load(args->in);
    if (!asset) return kExitDataError;
    print_warnings(*asset);
    // The selection and the files, before anything is computed: several animations without
    // {animation}, or an OUT that would replace a file the input is made of, is a usage error.
    auto selected = select_animations(asset->scene, options->animations);
    if (!selected) {
      print_error(selected.error().at(args->in));
      return kExitDataError;
    }
    auto skin_ids = select_skins(asset->scene, options->skins);
    if (!skin_ids) {
      print_error(skin_ids.error().at(args->in));
      return kExitDataError;
    }
    std::error_code ec;
    const std::filesystem::path cwd = std::filesystem::current_path(ec);
    const std::vector<NamedFile> reads = io::asset_files(*asset);
    auto planned = plan_twists_exports(args->out, asset->scene, *selected, *skin_ids, args->in, {}, cwd, reads, {});
    if (!planned) {
      print_error(planned.error().at(args->in));
      return kExitUsageError;
    }
    Job job{args->in, {}, std::move(*asset), {}, {}};
    StageReport report;
    RunContext ctx{report, cwd};
    if (Status s = make_twists_stage(*options)->run(job, ctx); !s) {
      print_error(s.error());
      return kExitDataError;
    }
    print_warnings(report, args->in);
    for (const Figure& f : report.figures) {
      constexpr std::string_view kExported = "exported";
      if (f.name.size() < kExported.size() || f.name.compare(f.name.size() - kExported.size(), kExported.size(), kExported) != 0)
        continue;
      print_clip(report, f.name.substr(0, f.name.size() - kExported.size()), f.label, *options, std::cout);
    }
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
