#include "quadtrack/leg/step_reach.hpp"

#include <algorithm>
#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/gait/crab_steps.hpp"

namespace quadtrack {

IkBranch branchOf(const LegParams& leg, const Eigen::Vector3d& q_rad) {
  const Eigen::Vector3d theta = q_rad + leg.theta_offset_rad;
  const auto sign = [](double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); };
  const double reach = leg.a_m(0) + leg.a_m(1) * std::cos(theta(1)) +
                       leg.a_m(2) * std::cos(theta(1) + theta(2));
  return IkBranch{sign(reach), sign(std::sin(theta(2)))};
}

bool onBranch(const IkSolution& solution, const IkBranch& branch) {
  const bool reach_ok =
      branch.reach_sign == 0.0 || solution.reach_flipped == (branch.reach_sign < 0.0);
  const bool elbow_ok =
      branch.elbow_sign == 0.0 || solution.theta3_negative == (branch.elbow_sign < 0.0);
  return reach_ok && elbow_ok;
}

std::optional<Eigen::Vector3d> homeBranchIk(const LegParams& leg, const Eigen::Vector3d& p_HF) {
  const IkBranch branch = branchOf(leg, leg.home_rad);
  for (const IkSolution& s : inverseKinematics(leg, p_HF))
    if (s.within_limits && onBranch(s, branch)) return s.q_rad;
  return std::nullopt;
}

bool reachableOnHomeBranch(const LegParams& leg, const Eigen::Vector3d& p_HF, double sigma_min_m) {
  const IkBranch branch = branchOf(leg, leg.home_rad);
  for (const IkSolution& s : inverseKinematics(leg, p_HF)) {
    if (!s.within_limits || !onBranch(s, branch)) continue;
    if (sigma_min_m <= 0.0 || legKinematics(leg, s.q_rad).sigmaMin() >= sigma_min_m) return true;
  }
  return false;
}

double marchReach(const LegParams& leg, double beta_rad, double sigma_min_m, double step_m,
                  double tolerance_m) {
  validate(leg);
  requirePositive("step", step_m);
  requirePositive("tolerance", tolerance_m);
  const Eigen::Vector3d p0 = footPosition(leg, leg.home_rad);
  // Any point of the segment lies within |p_0| + (a1 + a2 + a3) of p_0: beyond
  // that it is outside the ball that the foot can reach around the hip.
  const double upper = p0.norm() + leg.a_m.sum();
  const auto reachable = [&](double r) {
    return reachableOnHomeBranch(leg, crabStepTarget(p0, r, beta_rad), sigma_min_m);
  };
  if (!reachable(0.0)) return 0.0;
  double ok = 0.0;
  while (ok < upper) {
    const double next = std::min(ok + step_m, upper);
    if (!reachable(next)) {
      double bad = next;
      while (bad - ok > tolerance_m) {
        const double mid = 0.5 * (ok + bad);
        (reachable(mid) ? ok : bad) = mid;
      }
      return ok;
    }
    ok = next;
  }
  return ok;
}

}  // namespace quadtrack
