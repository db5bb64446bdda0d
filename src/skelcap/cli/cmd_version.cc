// `skelcap version`: the version and the libraries it was built with.
#include <Eigen/Core>
#include <cstdio>

#include "skelcap/cli/command.h"
#include "skelcap/core/data_dir.h"

namespace skelcap::cli {
namespace {

void Setup(CLI::App& app) {
  auto* cmd = app.add_subcommand("version", "Print the version, the bundled data folder and the libraries");
  cmd->callback([] {
    std::printf("skelcap 0.1.0\n");
    std::printf("Eigen %d.%d.%d\n", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION);
    std::printf("data: %s\n", DataDir().string().c_str());
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(1000, Setup);
}  // namespace skelcap::cli
