#pragma once
// Lyapunov-decrease verification of the controller as implemented (docs/commands/verify.md).
// One controller step -- damped pseudo-inverse, joint-speed limit,
// the integrator and dt of ControllerParams, joints clamped to their limits --
// is the discrete map q_k -> q_{k+1} = integrateStep(...) (controller.hpp),
// and with it e_k -> e_{k+1}. The check is V(e_{k+1}) < V(e_k), V = 1/2 e^T K e
// (eq. 14), over a region of states (q, p_d) with the target fixed during the
// step (pdot_d = 0) as in Fig. 10, or (target_speed > 0) moving at a constant
// velocity v, |v| <= target_speed, as the walk's targets move: p_d(t_k + s) =
// p_d + s v, pdot_d = v, e_{k+1} = p_d + dt v - FK(q_{k+1}).
//
// Two methods, reported together: a large seeded sample of the region, and a
// multi-start local maximisation of V(e_{k+1}) / V(e_k) over the region (NLopt
// COBYLA: derivative-free, because the map has kinks where the damping, the
// speed limit or a joint clamp switches on) from the worst samples, from
// random states, and from probes placed where the paper's proof does not hold
// (joints at their limits, the singular stretched or folded elbow), which a
// uniform sample almost never hits. Neither is a proof: "holds" means that no
// state was found where V did not decrease.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"

namespace quadtrack::verify {

/// The states both searches cover, the falsifier's (LyapunovRegion) and the
/// certifier's (CertifyRegion, certify.hpp), described once: q within the joint
/// limits with sigma_min(J(q)) >= sigma_min_m, errors e = p_d - FK(q) with
/// error_min_m <= |e| <= radius_m, the target's velocity |v| <= target_speed_m_s.
struct StateRegion {
  double radius_m = 0.02;     // |e| <= radius [m], > 0
  double sigma_min_m = 0.0;   // sigma_min(J(q)) >= this [m/rad], >= 0
  /// Leave the states whose step clamps a joint at its limit out of the verdict
  /// (the falsifier counts them in LyapunovReport::excluded; the certifier cuts
  /// them out of the claim).
  bool exclude_clamped = false;
  double target_speed_m_s = 0.0;  // |v| <= this [m/s], v the target's velocity over the step
  /// |e| >= this [m]; not stated: 0 for a fixed target, else errorMinBound's
  /// (certify.hpp; resolveRegion), with the certifier's margin (the falsifier's:
  /// margin 0). A moving target is left behind near e = 0 by the step's
  /// curvature, so V cannot decrease there (docs/verification.md, "A moving target").
  std::optional<double> error_min_m;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = StateRegion;
    a(field("radius", &P::radius_m).unit("m").positive().optional().flag("--radius")
          .doc("|e| <= radius: targets within this distance of the foot"));
    a(field("sigma_min", &P::sigma_min_m).unit("m/rad").nonNegative().optional().flag("--sigma-min")
          .doc("only joint configurations with sigma_min(J) >= this"));
    a(field("exclude_clamped", &P::exclude_clamped).optional().flag("--exclude-clamped")
          .doc("leave states whose step clamps a joint out of the verdict"));
    a(field("target_speed", &P::target_speed_m_s).unit("m/s").nonNegative().optional()
          .flag("--target-speed").doc("the target moves at a constant velocity of at most this norm"));
    a(field("error_min", &P::error_min_m).unit("m").nonNegative().optional().flag("--error-min")
          .doc("only errors |e| >= this (not stated: 0, or the second-order bound with a moving target)"));
  }
};

/// The falsifier's region: StateRegion's states, with errors also at least
/// kMinErrorFraction radius_m.
struct LyapunovRegion : StateRegion {
  /// Errors smaller than this fraction of the radius are left out: V = 0 at e = 0.
  static constexpr double kMinErrorFraction = 1e-4;
};

struct LyapunovSearch {
  long samples = 100000;
  int starts = 32;  // optimisation starts (half from the worst samples)
  std::uint64_t seed = 1;
  int jobs = 1;                // threads (0: one per hardware thread)
  int max_evaluations = 2000;  // per optimisation start

  // Upper bounds: beyond them a typo asks for hours of work or a thread
  // count the system refuses, not a result.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = LyapunovSearch;
    a(field("samples", &P::samples).in(1, 1e9).expect("an integer in [1, 1e9]").optional()
          .flag("--samples").doc("random states"));
    a(field("starts", &P::starts).in(0, 100000).optional().flag("--starts")
          .doc("optimisation starts (half from the worst samples)"));
    a(field("seed", &P::seed).optional().flag("--seed").doc("random seed"));
    a(field("jobs", &P::jobs).in(0, 256).expect("an integer in [0, 256] (0: one per hardware thread)")
          .optional().flag("--jobs").doc("threads (0: one per hardware thread)"));
    a(field("max_evaluations", &P::max_evaluations).in(1, 1e9).expect("an integer >= 1").optional()
          .doc("NLopt evaluations per optimisation start"));
  }
};

/// Throws ParamError keyed by the field (the Describe keys: "radius",
/// "sigma_min", "samples", "starts", "jobs", ...) for out-of-range values.
void validate(const LyapunovRegion& region);
void validate(const LyapunovSearch& search);

/// What the paper's proof does not cover at a state, in this order: a joint
/// clamped at its limit, a singular (damped) Jacobian, the joint-speed limit;
/// otherwise the discrete step itself.
enum class DecreaseCause { kJointLimit, kSingularJacobian, kSpeedLimit, kIntegration };
inline constexpr std::array<fields::EnumName<DecreaseCause>, 4> kDecreaseCauseNames{{
    {DecreaseCause::kJointLimit, "joint_limit"},
    {DecreaseCause::kSingularJacobian, "singular_jacobian"},
    {DecreaseCause::kSpeedLimit, "speed_limit"},
    {DecreaseCause::kIntegration, "integration"}}};
constexpr const auto& enumNames(DecreaseCause) { return kDecreaseCauseNames; }
/// Its name in kDecreaseCauseNames.
const char* causeName(DecreaseCause cause);

/// Which part of a search found a state.
enum class FoundBy { kSampling, kProbe, kOptimisation, kCertify };
inline constexpr std::array<fields::EnumName<FoundBy>, 4> kFoundByNames{{
    {FoundBy::kSampling, "sampling"},
    {FoundBy::kProbe, "probe"},
    {FoundBy::kOptimisation, "optimisation"},
    {FoundBy::kCertify, "certify"}}};
constexpr const auto& enumNames(FoundBy) { return kFoundByNames; }

struct LyapunovState {
  Eigen::Vector3d q_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_d_H = Eigen::Vector3d::Zero();
  Eigen::Vector3d pdot_d_H = Eigen::Vector3d::Zero();  // the target's velocity over the step [m/s]
  Eigen::Vector3d e_H = Eigen::Vector3d::Zero();  // p_d - FK(q)
  Eigen::Vector3d q_next_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_next_H = Eigen::Vector3d::Zero();  // p_d + dt pdot_d - FK(q_next)
  double V_before = 0.0;
  double V_after = 0.0;
  double ratio = 0.0;          // V_after / V_before
  double vdot = 0.0;           // continuous law's dV/dt at the state (no clamp) [1/s * V]
  double sigma_min_m = 0.0;    // sigma_min(J(q))
  double lambda_m = 0.0;       // damping at q
  bool clamped = false;        // the step clamped a joint
  bool speed_limited = false;  // the command at q was scaled to the speed limit
  DecreaseCause cause = DecreaseCause::kIntegration;
  FoundBy found_by = FoundBy::kSampling;
};

/// The step from (q, p_d) with the controller as implemented (integrateStep
/// on the target p_d + t pdot_d, the walk's code path), with the quantities
/// above. Does not validate.
LyapunovState evaluateState(const LegParams& leg, const ControllerParams& params,
                            const Eigen::Vector3d& q_rad, const Eigen::Vector3d& p_d_H,
                            const Eigen::Vector3d& pdot_d_H = Eigen::Vector3d::Zero());

/// The region with error_min_m stated (0 for a fixed target, else
/// errorMinBound's with margin 0). Throws ParamError ("error_min") when it has none.
LyapunovRegion resolveRegion(const LegParams& leg, const ControllerParams& params,
                             const LyapunovRegion& region);

struct LyapunovReport {
  bool holds = true;                   // no state with V_after >= V_before found
  double worst_ratio = 0.0;            // largest V_after / V_before found (both methods)
  std::optional<LyapunovState> worst;  // the state of worst_ratio
  long samples = 0;
  int starts = 0;
  long excluded = 0;  // sampled states left out (exclude_clamped)

  double sampling_worst_ratio = 0.0;
  long sampling_violations = 0;                         // sampled states with V_after >= V_before
  fields::EnumCounts<DecreaseCause> violations_by_cause;  // of those, by cause
  /// Largest dV/dt / V over the samples [1/s] for the continuous law
  /// qdot = J^+ K e (no clamp): negative when it decreased V at every sample.
  double continuous_worst_rate = 0.0;

  int probes = 0;  // probe states (also optimisation starts)
  double probe_worst_ratio = 0.0;
  double optimisation_worst_ratio = 0.0;
  int optimisation_failures = 0;  // local searches where NLopt stopped with an error
};

/// Throws ParamError for invalid leg, controller, region or search, and
/// ("sigma_min_m") when no joint configuration within the limits reaches the
/// required sigma_min.
LyapunovReport verifyLyapunov(const LegParams& leg, const ControllerParams& params,
                              const LyapunovRegion& region, const LyapunovSearch& search);

/// The largest dt for which verifyLyapunov found decrease: doubling or halving
/// from params.dt_s, then bisection to kRelativePrecision. The bisection
/// assumes that a violation at dt persists at larger dt; it is not a proof.
struct MaxDtResult {
  std::optional<double> max_dt_s;          // none: violated at every dt tried
  double violated_dt_s = 0.0;              // smallest dt found violated (NaN: none)
  std::optional<LyapunovState> violation;  // the worst state at violated_dt_s
  int runs = 0;                            // verifyLyapunov calls
  std::string note;

  static constexpr double kRelativePrecision = 1e-3;
  static constexpr int kMaxDoublings = 40;
  static constexpr int kMaxHalvings = 30;
};

MaxDtResult findMaxDt(const LegParams& leg, const ControllerParams& params,
                      const LyapunovRegion& region, const LyapunovSearch& search);

}  // namespace quadtrack::verify
