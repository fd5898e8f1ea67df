// skelpipe twists export: scaffold, replaced by the verb itself (issue 12).
#include "cli/verbs.h"

namespace skelpipe::cli {

VerbRun add_twists_export_verb(CLI::App& twists) {
  twists.add_subcommand("export", "(not built yet)");
  return [] { return kExitUsageError; };
}

}  // namespace skelpipe::cli
