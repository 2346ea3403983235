#pragma once
// The Ipopt problems of reach.hpp, behind a small interface that does not
// include Ipopt (only ipopt_problems.cpp does).

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "quadtrack/leg/leg.hpp"
#include "quadtrack/verify/leg_derivatives.hpp"
#include "quadtrack/verify/reach.hpp"

namespace quadtrack::verify {

/// Primal-dual point of a problem, for warm starts.
struct IpoptIterate {
  std::vector<double> x, z_L, z_U, lambda;
  bool empty() const { return x.empty(); }
};

/// max r s.t. FK(q_j) = p_0 + s_j r d, q_j within the limits and on the
/// home's IK branch, sigma constraints (leg_derivatives.hpp) when
/// sigma_min_m > 0, 0 <= r <= r_upper. Variables x = [r, q_0, ..., q_{P-1}]
/// for the P sample fractions s_j.
struct SegmentProblem {
  LegParams leg;
  IkBranch branch;
  Eigen::Vector3d p0_H = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction_H = Eigen::Vector3d::UnitY();  // unit
  std::vector<double> fractions;                           // s_j, ascending, from 0 to 1
  double sigma_min_m = 0.0;
  double r_upper_m = 1.0;

  int points() const { return static_cast<int>(fractions.size()); }
};

/// s_j = j/M, j = 0 .. M.
std::vector<double> uniformFractions(int segment_samples);

/// min 1/2 |FK(q) - p|^2 over q within the limits (and the sigma constraints).
struct NearestProblem {
  LegParams leg;
  Eigen::Vector3d p_H = Eigen::Vector3d::Zero();
  double sigma_min_m = 0.0;
};

/// One IpoptApplication reused for many solves (not thread-safe: Debian's
/// Ipopt uses the sequential MUMPS, which keeps global state).
class IpoptSession {
 public:
  explicit IpoptSession(int max_iterations);
  ~IpoptSession();
  IpoptSession(const IpoptSession&) = delete;
  IpoptSession& operator=(const IpoptSession&) = delete;

  /// Starts from `start` (primal and, when present, dual: Ipopt's warm start)
  /// or, when it is empty, from a feasible point: a short r and each q_j the
  /// IK solution on home's branch. The solution passes a check of every
  /// constraint (to 1e-7) before it is called usable. `solution`
  /// receives the final iterate whatever the status.
  SolveSummary solve(const SegmentProblem& problem, const IpoptIterate& start,
                     IpoptIterate* solution);
  /// From joint angles q0 (primal only).
  SolveSummary solve(const NearestProblem& problem, const Eigen::Vector3d& q0,
                     Eigen::Vector3d* q_solution);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A primal start for `to` from a solution of `from` (same r, q interpolated
/// linearly in s between from's samples).
IpoptIterate resampled(const SegmentProblem& from, const IpoptIterate& solution,
                       const SegmentProblem& to);

}  // namespace quadtrack::verify
