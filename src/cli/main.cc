// skelpipe: glTF 2.0 skeleton-animation pipeline. See README.md for every verb.
#include <map>
#include <string>

#include "cli/verbs.h"
#include "skelpipe/util/process_memory.h"

int main(int argc, char** argv) {
  using namespace skelpipe::cli;
  skelpipe::tune_memory_for_short_runs();
  CLI::App app{"skelpipe: load, inspect, sample and rewrite glTF 2.0 skeleton animation"};
  app.set_version_flag("--version", std::string("skelpipe ") + SKELPIPE_VERSION);
  app.require_subcommand(1);

  std::map<const CLI::App*, VerbRun> verbs;
  for (auto add : {add_run_verb, add_check_verb, add_stages_verb, add_validate_verb, add_inspect_verb, add_sample_verb,
                   add_copy_verb, add_rotation_verb, add_resample_verb, add_reduce_verb}) {
    VerbRun run = add(app);
    verbs.emplace(app.get_subcommands({}).back(), std::move(run));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsageError;  // prints help, version or the error
  }
  for (const CLI::App* chosen : app.get_subcommands()) return verbs.at(chosen)();
  return kExitUsageError;
}
