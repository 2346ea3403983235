#pragma once
// Controller gain tuning (`tune controller`): the gain K of q' = J^+(p'_d + K e)
// (eq. 16), diagonal or full SPD (K = L L^T through a Cholesky factor with a
// positive, log-scaled diagonal), that minimises the worst settle time over
// crab steps in N directions beta, subject to the peak joint speed staying
// within a limit: an NLopt constrained algorithm (COBYLA by default). The
// controller's own speed scaling is switched off while tuning, so the limit is
// met by the gain, not by saturation.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "quadtrack/io/config.hpp"
#include "quadtrack/tune/optimizer.hpp"

namespace quadtrack::tune {

enum class GainForm { kDiagonal, kFull };
const char* gainFormName(GainForm form);  // "diagonal", "full"
/// Throws ParamError("form", ...) for an unknown name.
GainForm gainFormFromName(const std::string& name);

struct ControllerTuningParams {
  double max_joint_speed_rad_s = 0.0;  // required: no |qdot_i| above it in any direction
  int directions = 8;                  // beta = 2 pi k / N, k = 0 .. N-1
  double step_r_m = 0.02;              // crab step length r [m] (Table II)
  GainForm form = GainForm::kDiagonal;
  double k_min = 0.1;     // gain bounds [1/s]: of the diagonal entries, or of the
  double k_max = 1000.0;  // Cholesky diagonal squared
  int max_evaluations = 300;
  OptimizerSpec algorithm{"", "LN_COBYLA"};
  std::uint64_t seed = 1;
  int jobs = 1;  // threads simulating directions in parallel
};

/// Throws ParamError keyed by the field ("max_joint_speed_rad_s", "directions",
/// "step_r_m", "k_min", "k_max", "max_evaluations", "jobs").
void validate(const ControllerTuningParams& params);

struct DirectionOutcome {
  double beta_rad = 0.0;
  bool converged = false;
  double settle_time_s =
      0.0;  // as `track` reports it (first sample after which |e| < 1 % |e0|); NaN if not
  double peak_joint_speed_rad_s = 0.0;
};

struct GainEvaluation {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::vector<DirectionOutcome> directions;
  double worst_settle_time_s = 0.0;  // NaN when some direction does not settle
  double peak_joint_speed_rad_s = 0.0;
  bool feasible = false;  // peak <= the limit
  /// What the tuner minimises: the worst settle time with the 1 % crossing
  /// interpolated between samples (so it changes continuously with K); a step
  /// that does not settle costs duration (1 + ln(|e_end| / (1 % |e0|))).
  double objective = 0.0;
};

/// Simulates the N crab steps from the leg's home with gain K (speed scaling
/// off). Throws ParamError for a K that is not SPD.
GainEvaluation evaluateGain(const io::LegConfig& config, const Eigen::Matrix3d& K,
                            const ControllerTuningParams& params);

struct ControllerTuningResult {
  GainEvaluation before;  // the leg file's K
  GainEvaluation after;   // tuned
  io::LegConfig tuned;    // the leg file with the tuned K and max_joint_speed = the limit
  int evaluations = 0;
  int replayed = 0;
  std::vector<std::string> stages;
  std::vector<std::string> warnings;
};

/// Everything that changes the result, for the checkpoint's fingerprint.
std::string controllerTuningJob(const io::LegConfig& config, const ControllerTuningParams& params);

/// Starts from the leg file's K scaled so that its peak speed is 90 % of the
/// limit. Throws ParamError("max_joint_speed_rad_s") when even K = k_min I exceeds
/// it, ("step_r_m") for a step the leg does not reach.
ControllerTuningResult tuneController(const io::LegConfig& config,
                                      const ControllerTuningParams& params,
                                      EvaluationJournal* journal,
                                      const ProgressCallback& progress = nullptr);

}  // namespace quadtrack::tune
