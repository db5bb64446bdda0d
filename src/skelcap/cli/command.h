// Subcommand registry of the `skelcap` binary. Each cmd_<name>.cc file in this
// folder defines one subcommand and registers it with SKELCAP_REGISTER_COMMAND;
// the files are compiled straight into the executable, so static
// registration is reliable. Flags bind directly to the fields of the stage's
// Options structs so that --help shows the real defaults.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace skelcap::cli {

// Adds a subcommand to `app` and sets its callback. The callback throws
// skelcap::Error on bad input; main() prints it and exits with status 1.
using CommandSetup = std::function<void(CLI::App& app)>;

struct CommandEntry {
  int order;  // position in --help (lower first)
  CommandSetup setup;
};

std::vector<CommandEntry>& CommandRegistry();

inline bool RegisterCommand(int order, CommandSetup setup) {
  CommandRegistry().push_back({order, std::move(setup)});
  return true;
}

}  // namespace skelcap::cli

#define SKELCAP_CLI_CONCAT_INNER(a, b) a##b
#define SKELCAP_CLI_CONCAT(a, b) SKELCAP_CLI_CONCAT_INNER(a, b)
// SKELCAP_REGISTER_COMMAND(order, setup_function)
#define SKELCAP_REGISTER_COMMAND(order, fn)                                 \
  static const bool SKELCAP_CLI_CONCAT(skelcap_cmd_registered_, __LINE__) = \
      ::skelcap::cli::RegisterCommand(order, fn)
