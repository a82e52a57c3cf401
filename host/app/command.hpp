// Subcommands of the crvios executable. Each lives in its own cmd_*.cpp file
// and registers itself with CRVIOS_COMMAND, so that adding a subcommand never
// touches another's file.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace crvios::cli {

/// Adds a subcommand to `app` and returns the function that runs it after
/// parsing; that function returns the process exit code.
using CommandFactory = std::function<std::function<int()>(CLI::App& app)>;

struct CommandRegistration {
  int order;  ///< position in --help
  CommandFactory factory;
};

std::vector<CommandRegistration>& commands();

struct CommandRegistrar {
  CommandRegistrar(int order, CommandFactory factory) { commands().push_back({order, std::move(factory)}); }
};

}  // namespace crvios::cli

#define CRVIOS_COMMAND_CONCAT2(a, b) a##b
#define CRVIOS_COMMAND_CONCAT(a, b) CRVIOS_COMMAND_CONCAT2(a, b)
/// CRVIOS_COMMAND(order, [](CLI::App& app) -> std::function<int()> {...})
#define CRVIOS_COMMAND(order, factory) \
  static const ::crvios::cli::CommandRegistrar CRVIOS_COMMAND_CONCAT(crvios_command_, __LINE__)(order, factory)
