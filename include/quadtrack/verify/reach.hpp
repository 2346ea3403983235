#pragma once
// Crab-step reachability (docs/commands/verify.md). A leg stands with its foot at its
// home position p_0 = FK(home) in its hip frame H; a crab step of length r in
// direction beta moves the foot along the straight segment from p_0 to
// p_0 + r [sin beta, cos beta, 0] (eq. 11). r_max(beta) is the largest r for
// which every point of that segment has a joint solution within the joint
// limits (and, with sigma_min_m > 0, a Jacobian whose smallest singular value
// is at least sigma_min_m) on the same analytic IK branch as home (same elbow
// sign, foot on the same side of the first joint's axis): the leg moves its
// joints continuously during a step and cannot jump to another branch, which
// would need theta1 turned by pi or the elbow flipped through a singular pose.
//
// reachEnvelope() finds r_max with Ipopt: maximise r over r and one joint
// configuration q_j per sample point s_j = j/M of the segment, subject to
// FK(q_j) = p_0 + s_j r d (eq. 9), the joint bounds and the branch, with exact
// first and second derivatives. marchReach() is the brute-force reference: a
// march along the segment with the analytic IK. Ipopt is not part of this
// header.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/leg/leg.hpp"
#include "quadtrack/leg/robot.hpp"
#include "quadtrack/leg/step_reach.hpp"

namespace quadtrack::verify {

struct ReachParams {
  int directions = 72;       // N: beta_k = 2 pi k / N, k = 0 .. N-1
  int segment_samples = 16;  // M: the segment is constrained at s = j/M, j = 0 .. M
  double sigma_min_m = 0.0;  // required sigma_min(J) [m/rad]; 0 = joint limits only
  bool warm_start = true;    // start each direction from its neighbour's solution
  int max_iterations = 300;  // Ipopt iterations per direction

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = ReachParams;
    a(field("directions", &P::directions).in(1, 100000).optional().flag("--directions")
          .doc("number of directions N: beta_k = 2 pi k / N"));
    a(field("segment_samples", &P::segment_samples).in(1, 1000).optional()
          .flag("--segment-samples").doc("points of the segment that Ipopt constrains at first"));
    a(field("sigma_min", &P::sigma_min_m).unit("m/rad").nonNegative().optional().flag("--sigma-min")
          .doc("required smallest singular value of J along the step; 0: joint limits only"));
    a(field("warm_start", &P::warm_start).optional()
          .doc("start each direction from its neighbour's solution (--no-warm-start: false)"));
    a(field("max_iterations", &P::max_iterations).in(1, 1e9).expect("an integer >= 1").optional()
          .doc("Ipopt iterations per direction"));
  }
};

/// Throws ParamError (keys "directions", "segment_samples", "sigma_min",
/// "max_iterations") for N < 1, M < 1, a negative or non-finite sigma_min, or
/// max_iterations < 1.
void validate(const ReachParams& params);

/// One Ipopt solve.
struct SolveSummary {
  std::string status;  // Ipopt's return status name, e.g. "Solve_Succeeded"
  int iterations = 0;
  bool usable = false;  // succeeded (or acceptable) and the solution passed its check
};

struct DirectionReach {
  double beta_rad = 0.0;  // in the frame the caller asked about
  double r_max_m = 0.0;   // NaN when the solve failed
  SolveSummary solve;
  bool warm_started = false;
  int leg = 0;  // for a robot: the index of the leg that limits this direction
};

struct ReachEnvelope {
  std::vector<DirectionReach> directions;
  double min_r_max_m = 0.0;      // over the solved directions (NaN if none)
  double argmin_beta_rad = 0.0;  // where it is (NaN if none)
  int iterations = 0;            // Ipopt iterations, all directions and legs
  int failures = 0;              // directions without a usable solve
};

/// r_max for each direction of the hip frame (in the given order; each solve is
/// warm-started from the previous one when params.warm_start). A failed solve
/// is reported in its entry and does not stop the others. Throws ParamError for
/// an invalid leg or params, and ("sigma_min_m") when sigma_min(J) at home is
/// below sigma_min.
std::vector<DirectionReach> reachInDirections(const LegParams& leg, const ReachParams& params,
                                              const std::vector<double>& betas_H_rad);

/// The envelope of a robot's crab gait: for body directions beta_k = 2 pi k / N,
/// r_max(beta_k) = min over legs of the leg's r_max in its own hip frame,
/// beta_k + yaw (robot.hpp). `per_leg` (if given) receives each leg's envelope
/// at the same body directions. A direction where some leg failed is failed.
ReachEnvelope reachEnvelope(const RobotParams& robot, const ReachParams& params,
                            std::vector<ReachEnvelope>* per_leg = nullptr);

/// One leg in its hip frame (a robot of one leg with yaw 0).
ReachEnvelope reachEnvelope(const LegParams& leg, const ReachParams& params);

/// The analytic reach predicate and the brute-force reference r_max(beta)
/// live in the core (quadtrack/leg/step_reach.hpp) so that the walk checks
/// its feet with the same code.
using quadtrack::marchReach;
using quadtrack::reachableOnHomeBranch;

/// The nearest reachable point to a target, by Ipopt: minimise |FK(q) - p|^2
/// over q within the limits (and sigma_min(J) >= sigma_min_m) from several
/// starts (IK branches, home, a grid over the joint box).
struct NearestPoint {
  bool reachable = false;                               // distance <= kReachableTolerance_m
  Eigen::Vector3d q_rad = Eigen::Vector3d::Zero();      // the nearest point's joints
  Eigen::Vector3d nearest_H = Eigen::Vector3d::Zero();  // FK(q) [m]
  double distance_m = 0.0;
  double sigma_min_m = 0.0;  // sigma_min(J(q))
  int starts = 0;            // Ipopt solves run
  int failures = 0;          // of which without a usable result
  int iterations = 0;

  static constexpr double kReachableTolerance_m = 1e-7;
};

/// Throws ParamError for an invalid leg, a non-finite point or sigma_min.
NearestPoint nearestReachable(const LegParams& leg, const Eigen::Vector3d& p_H,
                              double sigma_min_m = 0.0);

/// A planned crab step checked against a robot's envelope at its own direction.
struct StepCheck {
  double r_m = 0.0;
  double beta_rad = 0.0;   // body frame
  double r_max_m = 0.0;    // NaN when a solve failed
  double margin_m = 0.0;   // r_max - r (NaN when failed)
  bool violation = false;  // r > r_max, or the solve failed
  int leg = 0;             // the limiting leg
  std::string status;      // the limiting solve's status
};

struct StepCheckResult {
  std::vector<StepCheck> steps;
  int violations = 0;
  int failures = 0;    // steps whose r_max could not be computed (counted as violations)
  std::optional<int> worst;  // the step with the smallest margin (a failure first); none without steps
  int iterations = 0;  // Ipopt iterations
};

/// r_max at each step's own direction (exact, not interpolated) for every leg,
/// each in its hip frame. Throws ParamError for a negative or non-finite r or a
/// non-finite beta ("steps[i].r", "steps[i].beta").
StepCheckResult checkSteps(const RobotParams& robot, const ReachParams& params,
                           const std::vector<Eigen::Vector2d>& r_beta);

}  // namespace quadtrack::verify
