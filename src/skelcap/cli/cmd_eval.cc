// `skelcap eval <pred joints3d.csv> <gt joints3d.csv>`: MPJPE overall and per
// joint, median, PCK, mistracked frames by position and by bone direction,
// worst frames.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "skelcap/cli/command.h"
#include "skelcap/eval/metrics.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/joint_table.h"

namespace skelcap::cli {
namespace {

struct EvalArgs {
  std::string predicted;
  std::string truth;
  bool json = false;
  std::string json_out;
  EvalOptions options;
  double bone_off_deg = 30.0;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand(
      "eval", "Compare predicted joints (joints3d.csv) with the truth: MPJPE, PCK, mistracked frames");
  cmd->add_option("predicted", args->predicted, "Predicted joints3d.csv")->required()->check(CLI::ExistingFile);
  cmd->add_option("truth", args->truth, "Ground-truth joints3d.csv")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--json", args->json, "Print the result as JSON instead of a table");
  cmd->add_option("--json-out", args->json_out, "Also write the JSON result to this file");
  cmd->add_option("--mistrack-m", args->options.mistrack_threshold_m,
                  "A frame is mistracked when a joint is farther than this (metres)")
      ->capture_default_str();
  cmd->add_option("--bone-off-deg", args->bone_off_deg,
                  "A frame is off by direction when a bone points farther than this from the truth's (degrees)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  cmd->add_option("--worst", args->options.num_worst_frames, "How many worst frames to list")
      ->capture_default_str();
  cmd->callback([args] {
    const JointTable pred = ReadJointTable(args->predicted);
    const JointTable truth = ReadJointTable(args->truth);
    EvalOptions options = args->options;
    options.bone_threshold_rad = args->bone_off_deg * M_PI / 180.0;
    const EvalResult r = EvaluateJoints(pred, truth, options);
    if (args->json) {
      std::printf("%s\n", r.ToJson().dump(2).c_str());
    } else {
      std::printf("%s", r.Report().c_str());
    }
    if (!args->json_out.empty()) WriteFileAtomic(args->json_out, r.ToJson().dump(2) + "\n");
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(800, Setup);
}  // namespace skelcap::cli
