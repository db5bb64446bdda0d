// `skelcap fit`: fit and track the skeletal model.
//   skelcap fit frame0.ply frame1.ply ... [--out joints3d.csv]
//       medial points (medial/medial_ply.h) of consecutive frames, tracked
//       from an automatic initialization; prints one status line per frame.
//   skelcap fit --synthetic [--frames N] [...]
//       tracks the synthetic walk of fit/synthetic_points.h and prints MPJPE
//       per joint, mistracked frames, iterations and time per frame (the
//       figures of docs/results/fit.md).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/cli/command.h"
#include "skelcap/core/error.h"
#include "skelcap/fit/synthetic_eval.h"
#include "skelcap/fit/tracker.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/medial/medial_ply.h"

namespace skelcap::cli {
namespace {

struct FitArgs {
  std::vector<std::string> inputs;
  std::string model_file;
  double height_m = 0.0;  // 0 = estimate from the first frame
  std::string out;
  bool synthetic = false;
  bool print_model = false;
  std::string backend = "dense";
  std::string prediction = "previous";
  SyntheticEvalOptions eval;
};

void BindFitOptions(CLI::App* cmd, FitOptions* fit) {
  cmd->add_option("--em-iterations", fit->max_em_iterations, "Max EM rounds per frame")
      ->capture_default_str();
  cmd->add_option("--lm-iterations", fit->lm_iterations_per_m_step, "LM iterations per M-step")
      ->capture_default_str();
  cmd->add_option("--em-tolerance", fit->em_tolerance,
                  "Stop EM when the log-likelihood/point changes less (nats)")
      ->capture_default_str();
  cmd->add_option("--nearest", fit->nearest_segments,
                  "Segments kept per point in the M-step (1-12)")
      ->capture_default_str();
  cmd->add_option("--outlier-class", fit->outlier_class, "Uniform outlier class (true/false)")
      ->capture_default_str();
  cmd->add_option("--outlier-probability", fit->outlier_probability, "Prior of the outlier class")
      ->capture_default_str();
  cmd->add_option("--sigma-scale", fit->sigma_scale, "Multiplies every segment sigma")
      ->capture_default_str();
  cmd->add_option("--anneal", fit->anneal_start_scale, "Sigma multiplier of the first EM round")
      ->capture_default_str();
  cmd->add_option("--anneal-iterations", fit->anneal_iterations, "EM rounds of annealing")
      ->capture_default_str();
  cmd->add_option("--limit-sigma", fit->limit_sigma_rad, "Joint-limit penalty width (rad, 0 = off)")
      ->capture_default_str();
  cmd->add_option("--floor-contact", fit->floor_contact_sigma_m,
                  "Sigma of the lower ankle at the ankle height above z = 0 (m, 0 = off)")
      ->capture_default_str();
  cmd->add_option("--limb-rescue", fit->limb_rescue_min_points,
                  "Unexplained thin points along a line from an elbow/knee that make the fit retry "
                  "that forearm/shin (0 = off; needs the PLYs' radii)")
      ->capture_default_str();
}

LmBackend ParseBackend(const std::string& s) {
  if (s == "dense") return LmBackend::kDenseLm;
  if (s == "ceres") return LmBackend::kCeres;
  SKELCAP_THROW("--backend must be 'dense' or 'ceres', got '" << s << "'");
}

Prediction ParsePrediction(const std::string& s) {
  if (s == "previous") return Prediction::kPrevious;
  if (s == "velocity") return Prediction::kConstantVelocity;
  if (s == "particles") return Prediction::kParticleFilter;
  SKELCAP_THROW("--prediction must be 'previous', 'velocity' or 'particles', got '" << s << "'");
}

void RunFiles(const FitArgs& args, const ModelSpec& spec, TrackerOptions options) {
  SKELCAP_REQUIRE(!args.inputs.empty(), "skelcap fit: give medial PLY files or --synthetic");
  JointTable table;
  std::unique_ptr<Tracker> tracker;
  for (size_t f = 0; f < args.inputs.size(); ++f) {
    const MedialPoints medial = ReadMedialPly(args.inputs[f]);
    if (!tracker) {
      double height = args.height_m;
      if (height <= 0) {
        height = EstimateHeightFromPoints(medial.points);
        SKELCAP_REQUIRE(IsPlausibleBodyHeight(height),
                        args.inputs[f] << ": cannot estimate the body height from " << medial.size()
                                       << " points; pass --height");
        std::printf("estimated height %.3f m\n", height);
      }
      tracker = std::make_unique<Tracker>(BodyModel(spec, height), options);
    }
    // The radii feed the limb rescue (FitOptions::limb_rescue_min_points), as in track.
    const TrackResult r = tracker->Step(medial.points, medial.radius_m);
    std::printf("%s: %s\n", args.inputs[f].c_str(), r.BriefReport().c_str());
    JointTable::Row row;
    row.frame = static_cast<int>(f);
    if (r.has_pose) row.joints = r.joints;
    table.rows.push_back(row);
  }
  if (!args.out.empty()) WriteJointTable(args.out, table);
}

void Setup(CLI::App& app) {
  auto args = std::make_shared<FitArgs>();
  auto* cmd = app.add_subcommand(
      "fit", "Fit/track the 24-DOF skeletal model to medial points (or to a synthetic walk)");
  cmd->add_option("inputs", args->inputs, "Medial-point PLY files of consecutive frames");
  cmd->add_option("--model", args->model_file, "Body model TOML file (default: built in)");
  cmd->add_option("--height", args->height_m, "Body height in metres (0 = estimate)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Write the 15-joint table (joints3d.csv)");
  cmd->add_flag("--print-model", args->print_model, "Print the built-in model file and exit");
  cmd->add_option("--backend", args->backend, "M-step solver: dense | ceres")
      ->capture_default_str();
  cmd->add_option("--prediction", args->prediction, "previous | velocity | particles")
      ->capture_default_str();
  cmd->add_option("--particles", args->eval.tracker.num_particles,
                  "Particles (prediction=particles)")
      ->capture_default_str();
  cmd->add_option("--reinitialize", args->eval.tracker.reinitialize,
                  "Re-initialize frames that look lost (true/false)")
      ->capture_default_str();
  BindFitOptions(cmd, &args->eval.tracker.fit);
  cmd->add_flag("--synthetic", args->synthetic, "Track the synthetic walk and print its accuracy");
  cmd->add_option("--frames", args->eval.num_frames, "Synthetic: frames")->capture_default_str();
  cmd->add_option("--length-error", args->eval.length_error,
                  "Synthetic: truth segment lengths scaled by U[1-e, 1+e]")
      ->capture_default_str();
  cmd->add_option("--truth-height", args->eval.truth_height_m, "Synthetic: walker's height (m)")
      ->capture_default_str();
  cmd->add_option("--model-height", args->eval.model_height_m, "Synthetic: model height (m)")
      ->capture_default_str();
  cmd->add_option("--outlier-fraction", args->eval.sampling.outlier_fraction,
                  "Synthetic: uniform outliers per body point")
      ->capture_default_str();
  cmd->add_option("--blobs", args->eval.sampling.num_phantom_blobs, "Synthetic: phantom blobs")
      ->capture_default_str();
  cmd->add_option("--torso-noise", args->eval.sampling.torso_noise_m, "Synthetic: torso noise (m)")
      ->capture_default_str();
  cmd->add_option("--limb-noise", args->eval.sampling.limb_noise_m, "Synthetic: limb noise (m)")
      ->capture_default_str();
  cmd->add_option("--speed", args->eval.walk.speed_mps, "Synthetic: walking speed (m/s)")
      ->capture_default_str();
  cmd->add_option("--heading", args->eval.walk.start_heading_rad, "Synthetic: start heading (rad)")
      ->capture_default_str();
  cmd->add_option("--seed", args->eval.seed, "Synthetic: random seed")->capture_default_str();
  cmd->callback([args] {
    if (args->print_model) {
      std::printf("%s", ModelSpec::DefaultToml());
      return;
    }
    const ModelSpec spec =
        args->model_file.empty() ? ModelSpec::Default() : ModelSpec::FromTomlFile(args->model_file);
    TrackerOptions options = args->eval.tracker;
    options.fit.backend = ParseBackend(args->backend);
    options.prediction = ParsePrediction(args->prediction);
    if (args->synthetic) {
      SyntheticEvalOptions eval = args->eval;
      eval.tracker = options;
      std::printf("%s", EvaluateSyntheticWalk(eval, spec).Report().c_str());
      return;
    }
    RunFiles(*args, spec, options);
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(600, Setup);
}  // namespace skelcap::cli
