// skelpipe twists import: scaffold, replaced by the verb itself (issue 12).
#include "cli/verbs.h"

namespace skelpipe::cli {

VerbRun add_twists_import_verb(CLI::App& twists) {
  twists.add_subcommand("import", "(not built yet)");
  return [] { return kExitUsageError; };
}

}  // namespace skelpipe::cli
