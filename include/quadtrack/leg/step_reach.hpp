#pragma once
// Where a leg can put its foot without leaving the IK branch of its home: the
// reach predicate (docs/commands/verify.md; verify's Ipopt envelope is checked against it)
// and of the walk's feet (docs/commands/walk.md). The leg moves its joints continuously and
// cannot jump to another branch, which would need theta1 turned by pi or the
// elbow flipped through a singular pose.

#include <Eigen/Core>
#include <optional>

#include "quadtrack/leg/leg.hpp"

namespace quadtrack {

/// The analytic IK branch a configuration is on (IkSolution's labels): the sign
/// of the reach R = a1 + a2 c2 + a3 c23 (the foot in front of the first joint's
/// axis, or behind it with theta1 turned by pi) and of sin(theta3) (the
/// elbow). Each is +1, -1, or 0 on the boundary between branches, where the
/// leg is singular.
struct IkBranch {
  double reach_sign = 1.0;
  double elbow_sign = -1.0;
};

IkBranch branchOf(const LegParams& leg, const Eigen::Vector3d& q_rad);

/// Whether an IK solution lies on `branch` (a 0 sign accepts either side).
bool onBranch(const IkSolution& solution, const IkBranch& branch);

/// The joint readings of p_HF on home's IK branch within the joint limits, or none.
std::optional<Eigen::Vector3d> homeBranchIk(const LegParams& leg, const Eigen::Vector3d& p_HF);

/// Whether the analytic IK solution of p_HF on home's branch is within the
/// joint limits and has sigma_min(J) >= sigma_min_m.
bool reachableOnHomeBranch(const LegParams& leg, const Eigen::Vector3d& p_HF,
                           double sigma_min_m = 0.0);

/// The straight crab step's reach r_max(beta) in the hip frame: march from
/// home's foot p_0 along eq. (11)'s p_0 + r [sin beta, cos beta, 0] in steps of
/// step_m, checking each point with reachableOnHomeBranch, and bisect the first
/// failing step down to tolerance_m. Misses a gap narrower than step_m.
/// Throws ParamError for an invalid leg or a non-positive step or tolerance.
double marchReach(const LegParams& leg, double beta_rad, double sigma_min_m, double step_m = 1e-4,
                  double tolerance_m = 1e-8);

}  // namespace quadtrack
