// The one skelcap binary: `skelcap <command> [options]`.
#include <algorithm>
#include <cstdio>
#include <exception>

#include "skelcap/cli/command.h"
#include "skelcap/core/error.h"

namespace skelcap::cli {

std::vector<CommandEntry>& CommandRegistry() {
  static std::vector<CommandEntry> registry;
  return registry;
}

}  // namespace skelcap::cli

int main(int argc, char** argv) {
  CLI::App app{"skelcap: markerless 3D skeletal motion capture from calibrated multi-view video"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "skelcap 0.1.0");
  auto& registry = skelcap::cli::CommandRegistry();
  std::stable_sort(registry.begin(), registry.end(),
                   [](const auto& a, const auto& b) { return a.order < b.order; });
  for (const auto& entry : registry) entry.setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const skelcap::Error& e) {
    std::fprintf(stderr, "skelcap: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "skelcap: unexpected error: %s\n", e.what());
    return 2;
  }
  return 0;
}
