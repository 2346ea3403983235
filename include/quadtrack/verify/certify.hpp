#pragma once
// Certified Lyapunov decrease of the implemented controller step
// (docs/verification.md). Where verifyLyapunov (lyapunov.hpp) searches for a
// state whose step does not decrease V, certifyLyapunov proves that none
// exists, by branch and bound over boxes of states with interval arithmetic
// that rounds outward, and writes a certificate that checkCertificate re-checks
// with an independent enclosure.
//
// The claim, for the map q_k -> q_{k+1} = integrateStep(leg, controller, q_k)
// with the target p_d(t_k + s) = p_d + s v moving at a constant velocity v,
// |v| <= target_speed_m_s, during the step (v = 0: fixed): for every q in the
// joint box with sigma_min(J(q)) >= sigma_min_m and every e with
// error_min_m <= |e| <= radius_m, e != 0 (target p_d = FK(q) + e),
// V(e_{k+1}) <= (1 - margin) V(e_k), e_{k+1} = p_d + dt v - FK(q_{k+1}). With
// exclude_clamped the states whose step reaches beyond a joint limit (where
// integrateStep clamps) are cut out of the region; without it the clamp is
// part of the map.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/common/printable.hpp"
#include "quadtrack/common/fields.hpp"
#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/verify/lyapunov.hpp"

namespace quadtrack::verify {

/// The certifier's region: StateRegion's states (lyapunov.hpp, the same
/// description as the falsifier's) and the margin of the claim.
struct CertifyRegion : StateRegion {
  double margin = 0.0;        // G in [0, 1): V(e_{k+1}) <= (1 - G) V(e_k)

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = CertifyRegion;
    StateRegion::Describe(a);
    a(field("margin", &P::margin).interval(0.0, 1.0, false, true).expect("a number in [0, 1)")
          .optional().flag("--margin").doc("G: prove V(e_k+1) <= (1 - G) V(e_k)"));
  }
};

struct CertifySearch {
  long max_boxes = 20000000;   // boxes enclosed at most (budget)
  double time_limit_s = 600.0; // wall-clock budget [s]
  int jobs = 1;                // threads (0: one per hardware thread)
  bool keep_certificate = false;  // build CertifyReport::certificate
  // Boxes pending after the breadth-first start that are dealt over the MPI
  // ranks as subtrees (docs/verification.md, "Over MPI ranks"); the tree of a
  // finished search does not depend on it (1: the six roots are the subtrees).
  int frontier = 256;
  // Try the affine form of the step (docs/verification.md, "The affine form")
  // on the boxes the mean-value and direct forms leave open; the claim and the
  // certificate's format do not depend on it.
  bool affine_form = true;
  // Try RK4's cancelling form (docs/verification.md, "The cancelling form") on
  // the boxes the mean-value form leaves open, with a fixed target; the claim
  // and the certificate's format do not depend on it.
  bool cancelling_form = true;
  // Prove the claim at one reading of the first joint (the midpoint of its
  // limits) for every error, and carry it to every other reading by the
  // rotation about the first joint's axis (docs/verification.md, "Rotational
  // symmetry"): needs a K that commutes with that rotation and
  // exclude_clamped; the claim does not change, the certificate records it.
  bool rotation_symmetry = false;
  // Prove the claim on the half of the states with theta3 >= 0 and e_y >= 0
  // and carry it to the rest by two reflections (docs/verification.md,
  // "Mirror symmetry"): (q1, q2, q3; e) to (q1, -q2, -q3; e_x, e_y, -e_z) and
  // (q1, q2, q3; e) to (-q1, q2, q3; e_x, -e_y, e_z). Needs joint limits
  // symmetric about 0, no joint offsets and a diagonal K; the claim does not
  // change, the certificate records it.
  bool mirror_symmetry = false;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = CertifySearch;
    a(field("max_boxes", &P::max_boxes).in(1, 2e9).expect("an integer in [1, 2e9]").optional()
          .flag("--max-boxes").doc("boxes enclosed at most"));
    a(field("time_limit", &P::time_limit_s).unit("s").positive().optional().flag("--time-limit")
          .doc("wall-clock budget (per run with --find-max-dt)"));
    a(field("jobs", &P::jobs).in(0, 256).expect("an integer in [0, 256] (0: one per hardware thread)")
          .optional().flag("--jobs").doc("threads (0: one per hardware thread)"));
    a(field("keep_certificate", &P::keep_certificate).optional()
          .doc("build the certificate text (--certificate)"));
    a(field("frontier", &P::frontier).in(1, 1e6).expect("an integer in [1, 1e6]").optional()
          .doc("boxes pending after the breadth-first start, dealt over the MPI ranks"));
    a(field("affine_form", &P::affine_form).optional()
          .doc("try the affine form of the step on the boxes the other forms leave open"));
    a(field("cancelling_form", &P::cancelling_form).optional()
          .doc("try RK4's cancelling form on the boxes the mean-value form leaves open"));
    a(field("rotation_symmetry", &P::rotation_symmetry).optional().flag("--rotation-symmetry")
          .doc("prove at one first-joint reading and carry the proof to the others by the rotation "
               "about its axis (needs K_xx = K_yy, no coupling of x or y to another axis, and "
               "exclude_clamped)"));
    a(field("mirror_symmetry", &P::mirror_symmetry).optional().flag("--mirror-symmetry")
          .doc("prove on the states with theta3 >= 0 and e_y >= 0 and carry the proof to the others "
               "by two reflections (needs joint limits symmetric about 0, no joint offsets and a "
               "diagonal K)"));
  }
};

/// Throws ParamError keyed by the field ("radius", "sigma_min", "margin",
/// "target_speed", "error_min", "max_boxes", "time_limit", "jobs"); error_min
/// below radius, and > 0 when stated with target_speed > 0.
void validate(const CertifyRegion& region);

/// The smallest |e| at which one step decreases V by the factor 1 - margin with
/// a target moving at up to target_speed, by the step's second-order bound
/// (docs/verification.md, "A moving target"): with |qdot| <= (V + lambda_max(K)
/// |e|) / sigma_min and |d^2 FK[u, u]| <= H |u|^2 over the joint box,
/// |e_{k+1} - P(-dt K) e| <= dt^2 H |qdot|^2 / 2 (P the integrator's polynomial,
/// Euler's exact second-order term), and the decrease holds where
/// sqrt(lambda_max / lambda_min) dt^2 H (V + lambda_max r)^2 / (2 sigma_min^2)
/// <= (sqrt(1 - margin) - max_i |P(-dt lambda_i)|) r: the smaller root r of
/// that quadratic. 0 for target_speed 0; none when the quadratic has no root
/// (the target too fast for sigma_min and dt) or sigma_min is 0.
std::optional<double> errorMinBound(const LegParams& leg, const ControllerParams& controller,
                                    double sigma_min_m, double target_speed_m_s, double margin);

/// The region with error_min_m stated: 0 for a fixed target, errorMinBound's
/// for a moving one. Throws ParamError ("error_min") when it is not stated and
/// errorMinBound has none.
CertifyRegion resolveRegion(const LegParams& leg, const ControllerParams& controller,
                            const CertifyRegion& region);
void validate(const CertifySearch& search);

enum class Verdict { kCertified, kRefuted, kUnknown };
inline constexpr std::array<fields::EnumName<Verdict>, 3> kVerdictNames{{
    {Verdict::kCertified, "certified"}, {Verdict::kRefuted, "refuted"}, {Verdict::kUnknown, "unknown"}}};
constexpr const auto& enumNames(Verdict) { return kVerdictNames; }
const char* verdictName(Verdict verdict);  // its name in kVerdictNames

/// A state that violates the claim.
struct Counterexample {
  LyapunovState state;              // re-evaluated in double precision (evaluateState)
  double ratio_lower_bound = 0.0;   // the enclosure's lower bound of V_after / V_before (NaN:
                                    // the state uses a branch the enclosure does not cover)
  std::string enclosure_note;       // why the enclosure has no bound, else empty
};

/// Why a box is left undecided: the enclosure's decrease bound is not > 0, a
/// stage may use the damped inverse or be scaled by the speed limit, or the
/// box or time budget ran out first.
enum class UndecidedReason { kBound, kDamping, kSpeedLimit, kBudget };
inline constexpr std::array<fields::EnumName<UndecidedReason>, 4> kUndecidedReasonNames{{
    {UndecidedReason::kBound, "bound"},
    {UndecidedReason::kDamping, "damping"},
    {UndecidedReason::kSpeedLimit, "speed_limit"},
    {UndecidedReason::kBudget, "budget"}}};
constexpr const auto& enumNames(UndecidedReason) { return kUndecidedReasonNames; }

/// Why a box is left out of the claim: sigma_min below the bound, outside the
/// error ball, or (--exclude-clamped) every step clamps a joint.
enum class ExcludedReason { kSigma, kBall, kClamped };
inline constexpr std::array<fields::EnumName<ExcludedReason>, 3> kExcludedReasonNames{{
    {ExcludedReason::kSigma, "sigma"},
    {ExcludedReason::kBall, "ball"},
    {ExcludedReason::kClamped, "clamped"}}};
constexpr const auto& enumNames(ExcludedReason) { return kExcludedReasonNames; }

/// A box of states the budget left undecided: q, the cube face of the error
/// direction with its two free coordinates, and |e|_inf.
struct UndecidedBox {
  std::array<double, 9> lo{}, hi{};  // and [6..8]: u = v / target_speed ([0, 0]: fixed target)
  int face = 0;          // error direction e / |e|_inf on face (axis face/2, sign + for even)
  UndecidedReason reason = UndecidedReason::kBudget;
};

struct CertifyReport {
  Verdict verdict = Verdict::kUnknown;
  long proved = 0, undecided = 0, excluded = 0;  // leaves
  long total = 0;                                // boxes enclosed
  double proved_volume_fraction = 0.0;  // of the region's boxes (excluded ones left out)
  double worst_proved_bound = 0.0;      // max over proved leaves of the bound on V_after/V_before
  std::optional<Counterexample> counterexample;
  std::vector<UndecidedBox> undecided_boxes;  // the first kMaxListed
  fields::EnumCounts<UndecidedReason> undecided_by_reason;
  fields::EnumCounts<ExcludedReason> excluded_by_reason;
  double time_s = 0.0;
  std::string certificate;  // the certificate text (keep_certificate and kCertified)
  // The boxes held the first joint at one reading (CertifySearch::rotation_symmetry).
  bool rotation_symmetry = false;
  // The boxes covered theta3 >= 0 and e_y >= 0 only (CertifySearch::mirror_symmetry).
  bool mirror_symmetry = false;

  static constexpr std::size_t kMaxListed = 20;
};

/// Throws ParamError for invalid leg, controller, region or search, and
/// ("sigma_min_m") when no box of the joint space reaches sigma_min. Under
/// mpirun every rank must call it alike: the frontier's subtrees are split over
/// the ranks, in pieces rebalanced between rounds, and every rank returns the
/// same report, that of one process
/// unless the time limit ended the search (docs/verification.md, "Over MPI ranks").
CertifyReport certifyLyapunov(const LegParams& leg, const ControllerParams& controller,
                              const CertifyRegion& region, const CertifySearch& search);

/// The largest dt certified (doubling or halving from controller.dt_s, then
/// bisection to kRelativePrecision), beside the falsifier's (findMaxDt).
struct CertifiedMaxDt {
  std::optional<double> certified_max_dt_s;  // none: not certified at any dt tried
  std::optional<double> falsified_max_dt_s;  // the falsifier's largest dt that held
  int runs = 0;                              // certifyLyapunov calls
  std::string note;

  static constexpr double kRelativePrecision = 1e-2;
  static constexpr int kMaxSteps = 12;
};

CertifiedMaxDt findMaxCertifiedDt(const LegParams& leg, const ControllerParams& controller,
                                  const CertifyRegion& region, const CertifySearch& search,
                                  const LyapunovSearch& falsifier);

/// The outcome of re-checking a certificate.
struct CertificateCheck {
  long leaves = 0, proved = 0, excluded = 0;
  double worst_bound = 0.0;
  double dt_s = 0.0;
  CertifyRegion region;
  // The boxes hold the first joint at one reading, the rest by the rotation
  // (docs/verification.md, "Rotational symmetry").
  bool rotation_symmetry = false;
  // The boxes cover theta3 >= 0 and e_y >= 0, the rest by two reflections
  // (docs/verification.md, "Mirror symmetry").
  bool mirror_symmetry = false;
};

/// Re-checks a certificate's every leaf with an enclosure of its own
/// (Boost.Interval), independent of the search. Throws CertificateError when
/// the file is malformed, is for another leg or controller, or a leaf fails.
class CertificateError : public std::runtime_error {
 public:
  /// `what` quotes the file's text: its control characters (a NUL, which
  /// would end the message) are written as escapes.
  CertificateError(int line, const std::string& what)
      : std::runtime_error(printable(what)), line_(line) {}
  int line() const { return line_; }  // 0: not tied to a line

 private:
  int line_;
};

/// How checkCertificate runs; the result does not depend on it.
struct CertificateCheckSettings {
  int jobs = 1;  // threads (0: one per hardware thread)
  // Leaves read from the tree before they are checked together on the
  // threads (about 170 bytes each); a failure is reported at the first failing
  // line whatever the batch.
  int batch = 16384;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = CertificateCheckSettings;
    a(field("jobs", &P::jobs).in(0, 256).expect("an integer in [0, 256] (0: one per hardware thread)")
          .optional().flag("--jobs").doc("threads (0: one per hardware thread)"));
    a(field("batch", &P::batch).in(1, 1e7).expect("an integer in [1, 1e7]").optional()
          .doc("leaves read before they are checked together on the threads"));
  }
};

/// Throws ParamError ("jobs", "batch") for a thread count out of range.
CertificateCheck checkCertificate(const LegParams& leg, const ControllerParams& controller,
                                  const std::string& text, const CertificateCheckSettings& settings = {});

}  // namespace quadtrack::verify
