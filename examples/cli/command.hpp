// Subcommands register themselves here, so each lives in its own file and main.cpp never
// changes when one is added: MORPHAGE_CLI_COMMAND(setupFunction) at namespace scope.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <vector>

namespace morphage_cli {

using CommandSetup = std::function<void(CLI::App&)>;

inline std::vector<CommandSetup>& commandRegistry() {
  static std::vector<CommandSetup> setups;
  return setups;
}
inline bool registerCommand(CommandSetup s) {
  commandRegistry().push_back(std::move(s));
  return true;
}

}  // namespace morphage_cli

#define MORPHAGE_CLI_CONCAT2(a, b) a##b
#define MORPHAGE_CLI_CONCAT(a, b) MORPHAGE_CLI_CONCAT2(a, b)
#define MORPHAGE_CLI_COMMAND(fn) \
  static const bool MORPHAGE_CLI_CONCAT(morphage_cli_registered_, __LINE__) = ::morphage_cli::registerCommand(fn)
