// `crvios conformance PLUGIN [--json] [--timeout S]`: runs the conformance
// suite on a plugin library file (every plugin in it), a directory (every
// library in it), or a plugin id (that plugin). --all tests every library on
// the search path. Exit 0 only if every mandatory check passes.
#include <unistd.h>

#include <iostream>

#include "command.hpp"
#include "crvios/host/conformance/suite.hpp"
#include "crvios/host/error.hpp"

CRVIOS_COMMAND(30, [](CLI::App& app) -> std::function<int()> {
  struct Args {
    std::string plugin;
    bool json = false;
    bool all = false;
    std::vector<std::string> dirs;
    crvios::conformance::Options options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand("conformance", "Run the plugin conformance suite (exit 0 if it conforms)");
  sub->add_option("PLUGIN", args->plugin, "Plugin library (.so), directory of libraries, or plugin id");
  sub->add_flag("--all", args->all, "Test every plugin library on the search path");
  sub->add_flag("--json", args->json, "Print the results as JSON");
  sub->add_option("--timeout", args->options.timeout_s, "Seconds allowed per check (default 20)")
      ->check(CLI::Range(0.1, 3600.0));
  sub->add_option("--seed", args->options.seed, "Seed of random parameter sets and synthetic noise (default 1)");
  sub->add_option("--cycles", args->options.cycles, "Load/unload cycles of library.cycles (default 20)")
      ->check(CLI::Range(1, 10000));
  sub->add_option("--path", args->dirs, "Extra plugin directory, for ids and --all")->expected(1, -1);
  return [args] {
    namespace c = crvios::conformance;
    if (args->all == !args->plugin.empty())
      throw crvios::InputError("conformance: give exactly one of PLUGIN or --all");
    const std::vector<c::Target> targets =
        args->all ? c::all_targets(args->dirs) : c::resolve_targets(args->plugin, args->dirs, args->options);
    if (targets.empty()) throw crvios::InputError("conformance: no plugin libraries found on the search path");
    const c::Report report = c::run(targets, args->options);
    if (args->json)
      std::cout << c::to_json(report).dump(2) << "\n";
    else
      std::cout << c::to_text(report, ::isatty(STDOUT_FILENO) != 0);
    return report.passed() ? 0 : 1;
  };
});
