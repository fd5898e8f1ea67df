// skelpipe twists export|import: exchange poses as exponential coordinates and twists (NumPy
// .npz in SMPL / AMASS layout, or JSON). Each sub-verb lives in its own file.
#include <map>
#include <utility>

#include "cli/verbs.h"

namespace skelpipe::cli {

VerbRun add_twists_verb(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "twists", "Export poses as exponential coordinates / twists (.npz, .json), or import SMPL / AMASS poses");
  cmd->require_subcommand(1);
  auto runs = std::make_shared<std::map<const CLI::App*, VerbRun>>();
  for (auto add : {add_twists_export_verb, add_twists_import_verb}) {
    VerbRun run = add(*cmd);
    runs->emplace(cmd->get_subcommands({}).back(), std::move(run));
  }
  return [cmd, runs]() {
    for (const CLI::App* chosen : cmd->get_subcommands())
      if (auto it = runs->find(chosen); it != runs->end()) return it->second();
    return kExitUsageError;
  };
}

}  // namespace skelpipe::cli
