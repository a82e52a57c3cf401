// The crvios executable: parses the command line and runs one subcommand.
#include <algorithm>
#include <csignal>
#include <exception>
#include <iostream>

#include "command.hpp"
#include "crvios/host/error.hpp"

namespace crvios::cli {
std::vector<CommandRegistration>& commands() {
  static std::vector<CommandRegistration> all;
  return all;
}
}  // namespace crvios::cli

int main(int argc, char** argv) {
  // Past a file size limit (ulimit -f) the default SIGXFSZ kills the process
  // mid-line; ignored, the write fails with EFBIG and the run stops cleanly
  // as on a full disk.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"crvios: resource-aware visual-inertial odometry host"};
  app.require_subcommand(1);
  auto& registered = crvios::cli::commands();
  std::sort(registered.begin(), registered.end(),
            [](const auto& a, const auto& b) { return a.order < b.order; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
  for (const auto& c : registered) {
    const size_t before = app.get_subcommands({}).size();
    auto run = c.factory(app);
    const auto subs = app.get_subcommands({});
    if (subs.size() > before) runners.emplace_back(subs.back(), std::move(run));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" with code 0; every real command-line
    // mistake is an input error: exit 2, like any other bad input.
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const crvios::InputError& e) {
    std::cerr << "crvios: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "crvios: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
