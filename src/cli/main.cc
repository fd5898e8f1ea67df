// skelpipe: glTF 2.0 skeleton-animation pipeline. See README.md for every verb.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "cli/verbs.h"
#include "skelpipe/stages/option_reader.h"
#include "skelpipe/util/process_memory.h"

namespace {

using namespace skelpipe::cli;

// A usage error, as every verb prints errors: one line, exit 2.
int usage_error(const std::string& message) {
  std::cerr << "error: " << message << "\n";
  return kExitUsageError;
}

// CLI11 and cli/numbers.h name an option in errors by its long name ("--jobs: ..."); when the
// user typed a short alias instead ("-j 0x"), the message names that.
std::string as_typed(const CLI::App& verb, std::string message, const std::vector<std::string>& args) {
  for (const CLI::Option* opt : verb.get_options()) {
    if (opt->get_lnames().empty()) continue;
    const std::string long_name = "--" + opt->get_lnames().front();
    if (message.rfind(long_name + ":", 0) != 0) continue;
    auto typed = [&args](const std::string& name) {
      return std::any_of(args.begin() + 1, args.end(), [&name](const std::string& a) {
        return a.rfind(name, 0) == 0 && (a.size() == name.size() || name.size() == 2 || a[name.size()] == '=');
      });
    };
    if (typed(long_name)) return message;
    for (const std::string& s : opt->get_snames())
      if (typed("-" + s)) return "-" + s + message.substr(long_name.size());
  }
  return message;
}

}  // namespace

int main(int argc, char** argv) {
  skelpipe::tune_memory_for_short_runs();
  CLI::App app{"skelpipe: load, inspect, sample and rewrite glTF 2.0 skeleton animation"};
  app.set_version_flag("--version", std::string("skelpipe ") + SKELPIPE_VERSION);
  app.require_subcommand(1);
  app.footer("`skelpipe help VERB` (or `skelpipe VERB --help`) shows a verb's flags.");

  std::map<const CLI::App*, VerbRun> verbs;
  std::vector<std::string> names;
  for (auto add : {add_run_verb, add_check_verb, add_stages_verb, add_validate_verb, add_inspect_verb, add_sample_verb,
                   add_copy_verb, add_rotation_verb, add_resample_verb, add_reduce_verb, add_twists_verb,
                   add_ik_verb, add_report_verb}) {
    VerbRun run = add(app);
    const CLI::App* cmd = app.get_subcommands({}).back();
    names.push_back(cmd->get_name());
    verbs.emplace(cmd, std::move(run));
  }

  // The verb is the first argument. `skelpipe help [VERB]` is `skelpipe [VERB] --help`; a word
  // that is no verb gets a did-you-mean instead of CLI11's "argument was not expected".
  std::vector<std::string> args(argv, argv + argc);
  auto is_verb = [&names](const std::string& word) {
    return std::find(names.begin(), names.end(), word) != names.end();
  };
  auto unknown_verb = [&](const std::string& word) {
    std::string hint = skelpipe::did_you_mean(word, names);
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    return usage_error("unknown verb '" + word + "'" + (hint.empty() ? "" : " (did you mean '" + hint + "'?)") +
                       "; verbs: " + list + " (skelpipe help VERB)");
  };
  if (args.size() >= 2 && args[1] == "help") {
    if (args.size() > 3) return usage_error("help: takes at most one verb (skelpipe help VERB)");
    if (args.size() == 3 && args[2].rfind("-", 0) == 0) args.pop_back();  // `help --help`
    if (args.size() == 3 && !is_verb(args[2])) return unknown_verb(args[2]);
    args.erase(args.begin() + 1);
    args.push_back("--help");
  } else if (args.size() >= 2 && !args[1].empty() && args[1][0] != '-' && !is_verb(args[1])) {
    return unknown_verb(args[1]);
  }
  std::vector<const char*> argv2;
  for (const std::string& a : args) argv2.push_back(a.c_str());

  try {
    app.parse(static_cast<int>(argv2.size()), argv2.data());
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // One line, as every error: "error: VERB: --fps: must be > 0, got 0".
    const CLI::App* verb = nullptr;
    for (const CLI::App* chosen : app.get_subcommands()) verb = chosen;
    if (!verb && args.size() < 2) return usage_error("no verb given (skelpipe help lists them)");
    if (!verb) return usage_error(e.what());
    return usage_error(verb->get_name() + ": " + as_typed(*verb, e.what(), args));
  }
  for (const CLI::App* chosen : app.get_subcommands()) {
    // Library errors are values at every boundary; should one still throw, it is one line and
    // exit 1, not std::terminate.
    try {
      return verbs.at(chosen)();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s: %s\n", chosen->get_name().c_str(), e.what());
      return kExitDataError;
    }
  }
  return kExitUsageError;
}
