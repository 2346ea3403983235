#pragma once
// Interval enclosure of one step of the implemented controller over a box of
// states (docs/verification.md, "The enclosure"). Private to verify/: the
// certificate search (certify.cpp) uses it; the certificate checker
// (certificate_check.cpp) has its own, separate implementation on Boost.Interval.
//
// A state is (q, e) with e = rho c: c on face `face` of the cube [-1, 1]^3 (the
// face's axis fixed at +-1, the other two coordinates free) and rho >= 0, so
// |e|_inf = rho and V(e_{k+1}) / V(e_k) = (c - w)^T K (c - w) / c^T K c with
// w = (FK(q_{k+1}) - FK(q)) / rho, an expression without 1 / rho that stays
// finite (and is enclosed) at rho = 0.

#include <array>
#include <optional>
#include <string>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"
#include "verify/certificate_format.hpp"
#include "verify/interval.hpp"

namespace quadtrack::verify {

/// Box coordinates: q[0..2], the face's two free coordinates, rho, and the
/// target's velocity u[0..2] in units of the region's target speed (v = V u,
/// |u| <= 1; [0, 0] and never split when the target is fixed).
constexpr int kBoxDims = 9;
/// The coordinates of a fixed target's state (the affine form's symbols).
constexpr int kStateDims = 6;
constexpr int kRhoDim = 5;
constexpr int kVelocityDim = 6;  // the first of the three

struct StateBox {
  std::array<double, kBoxDims> lo{}, hi{};
  int face = 0;  // axis face / 2 fixed at +1 (face even) or -1 (face odd)
};

/// The three components of c: the fixed one is exact.
std::array<iv::Interval, 3> faceVector(const StateBox& box);
/// The box's u (the target's velocity over the region's target speed).
std::array<iv::Interval, 3> velocityVector(const StateBox& box);

/// The claim's constants.
struct StepModel {
  LegParams leg;
  ControllerParams controller;
  double radius_m = 0.0;     // |e|_2 <= radius
  double sigma_min_m = 0.0;  // sigma_min(J(q)) >= this
  double margin = 0.0;       // G: V(e_{k+1}) <= (1 - G) V(e_k)
  bool exclude_clamped = false;
  double target_speed_m_s = 0.0;  // V: the target moves at v = V u, |u| <= 1, during the step
  double error_min_m = 0.0;       // |e|_2 >= this (> 0 when V > 0)
  bool affine_form = true;  // the search tries refineWithAffine on the boxes the other forms leave open
  // The first joint is held at one reading (docs/verification.md, "Rotational
  // symmetry"): the region's exclusion is then a clamp of joints 2 or 3 only
  // (the first joint's limits do not bound the reduced state's step).
  bool rotation_symmetric = false;

  // The search tries the cancelling form (RK4, a fixed target) on the boxes
  // the mean-value form leaves open (docs/verification.md, "The cancelling form").
  bool cancelling_form = true;

  // Derived (makeStepModel): the step's linear part w = M c + R and the forms
  // of N' = c^T T c + 2 c^T Z R - R^T K R = c^T K c - (c - w)^T K (c - w) - G c^T K c.
  using Mat3 = std::array<std::array<iv::Interval, 3>, 3>;
  Mat3 K{}, A2{}, A3{}, A4{}, M{}, T{}, Z{};
  // RK4's cancelling form: R = sum_i Pg[i] Gamma_{i+2} + sum_i beta_i Phi_i with
  // Gamma, Phi the stages' Jacobian differences; its part at q is
  // sum_{x <= y} C[x][y] H(q)[rho b_x] b_y over b = (k1, k2 - k1, k3 - k1, k4 - k1);
  // E[i] = A_{i+2} - I (the stage errors' linear part less c).
  std::array<std::array<Mat3, 4>, 4> C{};
  std::array<Mat3, 3> Pg{}, E{};
};

/// error_min_m > 0 when target_speed_m_s > 0 (resolveRegion states it).
StepModel makeStepModel(const LegParams& leg, const ControllerParams& controller,
                        double radius_m, double sigma_min_m, double margin, bool exclude_clamped,
                        double target_speed_m_s = 0.0, double error_min_m = 0.0);

enum class BoxOutcome {
  kProved,
  kExcludedSigma,    // sigma_min(J) < S on the whole box
  kExcludedBall,     // |e| outside [error_min, radius], or |u| > 1, on the whole box
  kExcludedClamped,  // (--exclude-clamped) every step of the box clamps a joint
  kUndecidedDamping,  // a stage of the step may use the damped inverse
  kUndecidedSpeed,    // a stage may be scaled by the joint-speed limit
  kUndecidedBound,    // the enclosure of the decrease is not > 0
};
constexpr int kOutcomeCount = 7;
const char* outcomeName(BoxOutcome outcome);
inline bool isExcluded(BoxOutcome o) {
  return o == BoxOutcome::kExcludedSigma || o == BoxOutcome::kExcludedBall ||
         o == BoxOutcome::kExcludedClamped;
}
inline bool isUndecided(BoxOutcome o) {
  return o == BoxOutcome::kUndecidedDamping || o == BoxOutcome::kUndecidedSpeed ||
         o == BoxOutcome::kUndecidedBound;
}

struct BoxEnclosure {
  BoxOutcome outcome = BoxOutcome::kUndecidedBound;
  /// The part of the box that was enclosed, regionBox(model, box): what
  /// refineWithAffine encloses too, so that it cuts the box only once.
  StateBox region_box;
  /// Enclosure of N' / c^T K c - (the decrease beyond the margin, relative);
  /// valid when no exclusion or branch outcome came first.
  iv::Interval decrease;
  /// Upper bound of V(e_{k+1}) / V(e_k) over the box (kProved only).
  double ratio_bound = 1.0;
  /// kUndecidedDamping: at q itself (else only at some point of the step).
  bool damping_at_q = false;
  double sigma_lo = 0.0;  // lower bound of sigma_min(J(q)) over the box (once computed)
  double growth_23 = 0.0;  // how far B reaches beyond the box in q2, q3 [rad]
  /// The other forms were computed and left the bound open: refineWithAffine may prove it.
  bool affine_applies = false;
  /// The search tries the form on this box's trial bisections too (explicit
  /// Euler, the plain inverse, a step that may move q2 or q3 far).
  bool affine_in_trials = false;
  /// The other forms were computed, met no damped law and left the bound
  /// open: a trial half of a box with affine_in_trials (whatever its own step).
  bool affine_open = false;
  /// Some stage of the box's step may use the damped inverse.
  bool damped = false;
  /// kProved: the form whose bound is ratio_bound (the certificate's hint).
  ProofForm proved_by = ProofForm::kMeanValue;
};

/// The box with slices of q2 and q3 cut off where sigma_min(J(q)) < S on the
/// whole slice (those states are outside the region): the states of the box in
/// the region all lie in it (docs/verification.md, "The region's σ bound").
/// The box itself where it holds no state with sigma_min < S, or none in the
/// region, and for explicit Euler (whose search keeps its boxes whole).
StateBox regionBox(const StepModel& model, const StateBox& box);
/// Encloses the step over the box. Sound: every state of the box in the
/// region satisfies the claim when the outcome is kProved.
BoxEnclosure encloseStep(const StepModel& model, const StateBox& box);
/// Where the search tries the affine form: on every box of the tree that the
/// other forms leave open where it may pay (affine_applies: a large step, or
/// the damped law), and on both halves of every trial bisection of a box with
/// affine_in_trials (affine_open), so that the split chosen is the one that
/// lets the form prove the halves; the halves are scored alike whatever their
/// own steps (docs/verification.md, "The affine form").
enum class AffineScope { kTreeBox, kTrial };
/// Tries the affine form on the box of an enclosure that encloseStep left
/// undecided by its bound (over its region_box; about five enclosures' work),
/// and proves it when the form does.
void refineWithAffine(const StepModel& model, BoxEnclosure* enclosure,
                      AffineScope scope = AffineScope::kTreeBox);

// Exposed for the tests of each enclosure against sampled values.
namespace enclosure_detail {
using V3 = std::array<iv::Interval, 3>;
struct Kin {
  iv::Interval s1, c1, s2, c2, s23, c23, s3, c3;
  iv::Interval reach, du2, du3, dw2, dw3, det;
};
Kin kinematics(const LegParams& leg, const V3& q);
V3 jacobianTimes(const Kin& k, const V3& x);                  // J(q) x
V3 jacobianInverseTimes(const Kin& k, const V3& v);           // J(q)^-1 v
V3 jacobianDerivativeTimes(const LegParams& leg, const Kin& k, const V3& d,
                           const V3& b);  // d/dt [J(q + t d) b] at t = 0
/// d/ds [H(q + s g)[d] b] at s = 0 over a box of q (k = kinematics over it):
/// the third derivatives of FK contracted with g, d and b.
V3 jacobianSecondDerivativeTimes(const LegParams& leg, const Kin& k, const V3& g, const V3& d,
                                 const V3& b);
iv::Interval sigmaMin(const LegParams& leg, const Kin& k);    // sigma_min(J(q))
/// The control law's J^+ v at q: the plain inverse where sigma_min(J) is above
/// the damping threshold, J^T (J J^T + lambda^2 I)^-1 v with the implementation's
/// lambda(sigma) below it; over a box across the threshold, both. `sigma` is
/// sigmaMin over the same box (the caller has it already).
V3 controlRates(const DampingParams& damping, const Kin& k, iv::Interval sigma, const V3& v);
/// (FK(q + rho s) - FK(q)) / rho over q in Q (k = kinematics(Q)), without 1 / rho:
/// differences of sines and cosines as products with sin(rho s / 2) / rho.
V3 footDifference(const LegParams& leg, const Kin& k, const V3& Q, iv::Interval rho, const V3& s);
/// N' = c^T T c + 2 c^T Z R - R^T K R (the decrease beyond the margin times
/// V(e_k)) over the box by the affine form (verify/affine_form.hpp): R by the
/// direct form on affine forms over the box's six coordinates (rho: the box's
/// range cut at the ball). Only where the plain inverse holds at q and at every
/// stage point of every state of the box (and, without exclude_clamped, no
/// joint can reach a limit): else none.
struct AffineDecrease {
  iv::Interval n;
};
std::optional<AffineDecrease> affineDecrease(const StepModel& model, const StateBox& box, iv::Interval rho);
/// The same over second-order forms (iv::Quad, verify/affine_form.hpp): what
/// refineWithAffine uses where the direct form met the damped law
/// (docs/verification.md, "The second-order form of the damped law").
std::optional<AffineDecrease> secondOrderDecrease(const StepModel& model, const StateBox& box, iv::Interval rho);
}  // namespace enclosure_detail

}  // namespace quadtrack::verify
