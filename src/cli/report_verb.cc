// skelpipe report IN [BEFORE] -o OUT.html: the `report` stage's page for one file, or for a
// before/after pair.
#include <filesystem>
#include <iostream>

#include "cli/common.h"
#include "cli/verbs.h"
#include "skelpipe/io/asset_files.h"
#include "skelpipe/stages/report.h"

namespace skelpipe::cli {

VerbRun add_report_verb(CLI::App& app) {
  struct Args {
    std::string in, before, out;
    int frames = 6;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("report", "Write the HTML report page of a glTF file, or of a before/after pair");
  cmd->add_option("IN", args->in, "the file to report on (after an edit)")->required();
  cmd->add_option("BEFORE", args->before, "the same clip before the edit (default: IN itself, so no error curves)");
  cmd->add_option("-o,--output", args->out, "the page (.html); its contact sheets go beside it as STEM_ANIMATION.png")
      ->required();
  cmd->add_option("--frames", args->frames, "times in each contact sheet (0: no pictures)")->check(CLI::Range(0, 24));
  cmd->footer(
      "The page is self-contained (no network, no script): per animation its keys, the joint error and the "
      "skinned-vertex error of IN against BEFORE over time, a contact sheet of the skinned mesh before (grey) and "
      "after (blue) from the front and the side; IN's warnings. BEFORE must have IN's nodes (same count and "
      "names); animations are compared by their index in the files.\n\n"
      "Examples:\n  skelpipe report walk.glb -o walk.html\n"
      "  skelpipe report walk_reduced.glb walk.glb -o walk_reduced.html");
  return [args] {
    if (!std::string_view(args->out).ends_with(".html")) {
      print_error(Error("--output must end in .html, got \"" + args->out + "\""));
      return kExitUsageError;
    }
    auto asset = load(args->in);
    if (!asset) return kExitDataError;
    print_warnings(*asset);
    std::shared_ptr<const Scene> before;
    if (!args->before.empty()) {
      auto b = load(args->before);
      if (!b) return kExitDataError;
      const Scene& x = asset->scene;
      const Scene& y = b->scene;
      bool same = x.nodes.size() == y.nodes.size();
      for (std::size_t n = 0; same && n < x.nodes.size(); ++n) same = x.nodes[n].name == y.nodes[n].name;
      if (!same) {
        print_error(Error(args->before + ": its nodes are not those of " + args->in + " (" +
                          std::to_string(y.nodes.size()) + " against " + std::to_string(x.nodes.size()) +
                          ", or their names differ): the two are not one clip before and after an edit"));
        return kExitUsageError;
      }
      before = std::make_shared<const Scene>(std::move(b->scene));
    }
    const std::vector<NamedFile> reads = io::asset_files(*asset);
    if (!may_write(args->out, "--output", reads)) return kExitUsageError;
    std::error_code ec;
    const std::filesystem::path cwd = std::filesystem::current_path(ec);
    Job job{args->in, {}, std::move(*asset), {}, {}};
    StageReport report;
    RunContext ctx{report, cwd};
    ReportOptions options{.output = args->out, .index = {}, .frames = args->frames};
    if (Status s = make_report_stage(options, before)->run(job, ctx); !s) {
      print_error(s.error());
      return kExitDataError;
    }
    print_warnings(report, args->in);
    std::cout << "wrote " << args->out << "\n";
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
