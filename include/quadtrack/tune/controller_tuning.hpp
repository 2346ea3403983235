#pragma once
// Controller gain tuning (`tune controller`): the gain K of q' = J^+(p'_d + K e)
// (eq. 16), diagonal or full SPD (K = L L^T through a Cholesky factor with a
// positive, log-scaled diagonal), that minimises the worst settle time over
// crab steps in N directions beta, subject to the peak joint speed staying
// within a limit: an NLopt constrained algorithm (COBYLA by default). The
// controller's own speed scaling is switched off while tuning, so the limit is
// met by the gain, not by saturation.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "quadtrack/io/config.hpp"
#include "quadtrack/tune/optimizer.hpp"

namespace quadtrack::tune {

enum class GainForm { kDiagonal, kFull };
inline constexpr std::array<fields::EnumName<GainForm>, 2> kGainFormNames{{
    {GainForm::kDiagonal, "diagonal"}, {GainForm::kFull, "full"}}};
constexpr const auto& enumNames(GainForm) { return kGainFormNames; }
const char* gainFormName(GainForm form);  // its name in kGainFormNames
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
  static constexpr int kMaxDirections = 3600;  // of `directions`

  /// The settings of `tune controller` (its flags); k_min < k_max is validate()'s.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = ControllerTuningParams;
    a(field("max_joint_speed", &P::max_joint_speed_rad_s).unit("rad/s").positive()
          .flag("--max-joint-speed").doc("no |qdot_i| above this in any direction"));
    a(field("directions", &P::directions).in(1, kMaxDirections).optional().flag("--directions")
          .doc("step directions beta = 2 pi k / N"));
    a(field("r", &P::step_r_m).unit("m").positive().optional().flag("--r").doc("step length"));
    a(field("form", &P::form).optional().flag("--form")
          .doc("diagonal, or full (SPD through a Cholesky factor)"));
    a(field("k_min", &P::k_min).unit("1/s").optional().flag("--gain-bounds")
          .doc("lower bound of the diagonal gains, or of the squared Cholesky diagonal"));
    a(field("k_max", &P::k_max).unit("1/s").optional().flag("--gain-bounds")
          .doc("upper bound of the diagonal gains, or of the squared Cholesky diagonal"));
    a(field("max_evaluations", &P::max_evaluations).in(1, 1e6).expect("an integer in [1, 1e6]")
          .optional().flag("--max-evals").doc("objective evaluations"));
    a(field("algorithm", &P::algorithm).optional().flag("--algorithm")
          .doc("NLopt GLOBAL+LOCAL, GLOBAL or LOCAL (constrained)"));
    a(field("seed", &P::seed).optional().flag("--seed").doc("seed of NLopt's random algorithms"));
    a(field("jobs", &P::jobs).in(1, 256).optional().flag("--jobs")
          .doc("threads simulating directions in parallel"));
  }
};

/// Throws ParamError keyed by the field (ControllerTuningParams::Describe's
/// keys: "max_joint_speed", "directions", "r", "k_min", "k_max", ...).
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
