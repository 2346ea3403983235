#include "quadtrack/verify/reach.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "quadtrack/common/geometry.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/stop.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "verify/ipopt_problems.hpp"

namespace quadtrack::verify {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Joint-box grid of the nearest-point starts: fractions of each joint's range.
constexpr double kGridFractions[3] = {1.0 / 6.0, 0.5, 5.0 / 6.0};
constexpr int kNearestMaxIterations = 200;  // Ipopt iterations per nearest-point start
// Directions closer than this share one solve in checkSteps [rad].
constexpr double kSameDirection_rad = 1e-12;

Eigen::Vector3d stepDirection(double beta_rad) { return crabStepOffset(1.0, beta_rad); }

// Any point of the segment lies within |p_0| + (a1 + a2 + a3) of p_0: beyond
// that it is outside the ball that the foot can reach around the hip.
double segmentUpperBound(const LegParams& leg, const Eigen::Vector3d& p0) {
  return p0.norm() + leg.a_m.sum();
}

void summarize(ReachEnvelope* env) {
  env->min_r_max_m = kNaN;
  env->argmin_beta_rad = kNaN;
  env->failures = 0;
  for (const DirectionReach& d : env->directions) {
    if (!d.solve.usable) {
      ++env->failures;
    } else if (std::isnan(env->min_r_max_m) || d.r_max_m < env->min_r_max_m) {
      env->min_r_max_m = d.r_max_m;
      env->argmin_beta_rad = d.beta_rad;
    }
  }
}

}  // namespace

void validate(const ReachParams& params) { fields::validate(params, ""); }

namespace {

// "Every point of the segment" is a semi-infinite constraint; Ipopt sees it at
// the samples only. Between them it is checked with the analytic IK every
// kCheckSpacing_m; a failing point becomes a new sample and Ipopt solves again
// (an exchange method), at most kMaxRefinements times per direction.
constexpr double kCheckSpacing_m = 1e-4;
constexpr double kCheckEndSkip_m = 1e-7;  // the end point is Ipopt's boundary
constexpr int kMaxRefinements = 8;
constexpr int kMaxExtraSamples = 32;
constexpr double kMinSampleGap = 1e-9;  // fractions closer than this are one sample

// The first point of the segment (distance from p_0) that is not reachable on
// home's branch, or NaN.
double firstFailure(const SegmentProblem& problem, double r) {
  for (double t = kCheckSpacing_m; t < r - kCheckEndSkip_m; t += kCheckSpacing_m) {
    if (!reachableOnHomeBranch(problem.leg, problem.p0_H + t * problem.direction_H,
                               problem.sigma_min_m))
      return t;
  }
  return kNaN;
}

// Solves one direction from `start`, refining the samples while the segment
// check fails. `problem.fractions` keeps the added samples (the next direction
// starts with them).
SolveSummary solveDirection(IpoptSession& session, SegmentProblem& problem,
                            const IpoptIterate& start, IpoptIterate* solution) {
  SolveSummary summary = session.solve(problem, start, solution);
  int iterations = summary.iterations;
  for (int round = 0; summary.usable; ++round) {
    const double r = solution->x[0];
    const double t = firstFailure(problem, r);
    if (std::isnan(t)) break;
    const double s_new = t / r;
    const auto at = std::lower_bound(problem.fractions.begin(), problem.fractions.end(), s_new);
    const bool too_close = (at != problem.fractions.end() && *at - s_new < kMinSampleGap) ||
                           (at != problem.fractions.begin() && s_new - *(at - 1) < kMinSampleGap);
    if (round == kMaxRefinements || too_close) {
      summary.usable = false;
      summary.status = "Segment_Check_Failed (a point " + formatNumber(t) +
                       " m along the segment is not reachable)";
      break;
    }
    const SegmentProblem before = problem;
    problem.fractions.insert(at, s_new);
    const IpoptIterate refined = resampled(before, *solution, problem);
    summary = session.solve(problem, refined, solution);
    iterations += summary.iterations;
  }
  summary.iterations = iterations;
  return summary;
}

// The fallback for a cold start that failed (near the first joint's axis the
// feasible set is thin): raise the bound on r in stages, each solve starting
// from the previous one, until the bound no longer binds.
SolveSummary solveByContinuation(IpoptSession& session, SegmentProblem& problem,
                                 IpoptIterate* solution) {
  constexpr double kFirstBoundFraction = 0.05;
  const double r_upper = problem.r_upper_m;
  SolveSummary summary;
  int iterations = 0;
  IpoptIterate start;
  for (double bound = kFirstBoundFraction * r_upper;; bound = std::min(2.0 * bound, r_upper)) {
    problem.r_upper_m = bound;
    IpoptIterate primal;
    primal.x = start.x;  // the bound's multiplier changes with it: primal start only
    if (!primal.empty()) primal.x[0] = std::min(primal.x[0], bound);
    summary = solveDirection(session, problem, primal, solution);
    iterations += summary.iterations;
    if (!summary.usable) break;
    start = *solution;
    const bool bound_binds = solution->x[0] > bound * (1.0 - 1e-9);
    if (!bound_binds || bound == r_upper) break;
  }
  problem.r_upper_m = r_upper;
  summary.iterations = iterations;
  return summary;
}

}  // namespace

std::vector<DirectionReach> reachInDirections(const LegParams& leg, const ReachParams& params,
                                              const std::vector<double>& betas_H_rad) {
  validate(leg);
  validate(params);
  SegmentProblem problem;
  problem.leg = leg;
  problem.p0_H = footPosition(leg, leg.home_rad);
  problem.fractions = uniformFractions(params.segment_samples);
  problem.sigma_min_m = params.sigma_min_m;
  problem.r_upper_m = segmentUpperBound(leg, problem.p0_H);
  problem.branch = branchOf(leg, leg.home_rad);
  const double sigma_home = legKinematics(leg, leg.home_rad).sigmaMin();
  if (sigma_home < params.sigma_min_m)
    throw ParamError(fields::keyOf(&ReachParams::sigma_min_m),
                     "a value <= sigma_min(J) at home, " + formatNumber(sigma_home) + " m/rad",
                     formatNumber(params.sigma_min_m));

  IpoptSession session(params.max_iterations);
  std::vector<DirectionReach> out;
  out.reserve(betas_H_rad.size());
  IpoptIterate previous, solution;
  for (double beta : betas_H_rad) {
    throwIfStopRequested();  // docs/python.md: Ctrl-C within one direction's solve
    requireFinite("beta", beta);
    problem.direction_H = stepDirection(beta);
    if (problem.points() > params.segment_samples + 1 + kMaxExtraSamples) {
      problem.fractions = uniformFractions(params.segment_samples);
      previous = IpoptIterate{};
    }
    DirectionReach d;
    d.beta_rad = beta;
    d.warm_started = params.warm_start && !previous.empty();
    d.solve =
        solveDirection(session, problem, d.warm_started ? previous : IpoptIterate{}, &solution);
    if (!d.solve.usable && d.warm_started) {
      // A warm start can lead Ipopt astray where the envelope jumps; try cold.
      const int warm_iterations = d.solve.iterations;
      d.solve = solveDirection(session, problem, IpoptIterate{}, &solution);
      d.solve.iterations += warm_iterations;
      d.warm_started = false;
    }
    if (!d.solve.usable) {
      const int failed_iterations = d.solve.iterations;
      d.solve = solveByContinuation(session, problem, &solution);
      d.solve.iterations += failed_iterations;
    }
    d.r_max_m = d.solve.usable ? solution.x[0] : kNaN;
    previous = d.solve.usable ? solution : IpoptIterate{};
    out.push_back(d);
  }
  return out;
}

ReachEnvelope reachEnvelope(const RobotParams& robot, const ReachParams& params,
                            std::vector<ReachEnvelope>* per_leg) {
  validate(robot);
  validate(params);
  const int n = params.directions;
  std::vector<double> betas_B(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) betas_B[static_cast<std::size_t>(k)] = 2.0 * M_PI * k / n;

  std::vector<ReachEnvelope> legs(robot.legs.size());
  ReachEnvelope combined;
  for (std::size_t i = 0; i < robot.legs.size(); ++i) {
    std::vector<double> betas_H;
    for (double b : betas_B) betas_H.push_back(hipDirection(robot.legs[i], b));
    legs[i].directions = reachInDirections(robot.legs[i].leg, params, betas_H);
    for (std::size_t k = 0; k < betas_B.size(); ++k) {
      legs[i].directions[k].beta_rad = betas_B[k];
      legs[i].directions[k].leg = static_cast<int>(i);
      legs[i].iterations += legs[i].directions[k].solve.iterations;
    }
    summarize(&legs[i]);
    combined.iterations += legs[i].iterations;
  }
  for (std::size_t k = 0; k < betas_B.size(); ++k) {
    DirectionReach best = legs[0].directions[k];
    for (std::size_t i = 1; i < legs.size(); ++i) {
      const DirectionReach& d = legs[i].directions[k];
      const bool failed_first = !d.solve.usable && best.solve.usable;
      if (failed_first || (d.solve.usable == best.solve.usable && d.r_max_m < best.r_max_m))
        best = d;
    }
    if (!best.solve.usable) best.r_max_m = kNaN;
    combined.directions.push_back(best);
  }
  summarize(&combined);
  if (per_leg != nullptr) *per_leg = std::move(legs);
  return combined;
}

ReachEnvelope reachEnvelope(const LegParams& leg, const ReachParams& params) {
  return reachEnvelope(singleLegRobot(leg), params);
}

NearestPoint nearestReachable(const LegParams& leg, const Eigen::Vector3d& p_H,
                              double sigma_min_m) {
  validate(leg);
  for (int k = 0; k < 3; ++k) requireFinite("p_H[" + std::to_string(k) + "]", p_H(k));
  requireNonNegative(fields::keyOf(&ReachParams::sigma_min_m), sigma_min_m);

  std::vector<Eigen::Vector3d> starts;
  for (const IkSolution& s : inverseKinematics(leg, p_H))
    starts.push_back(s.q_rad.cwiseMax(leg.q_min_rad).cwiseMin(leg.q_max_rad));
  starts.push_back(leg.home_rad);
  for (double f0 : kGridFractions)
    for (double f1 : kGridFractions)
      for (double f2 : kGridFractions) {
        const Eigen::Vector3d f(f0, f1, f2);
        starts.push_back(leg.q_min_rad + f.cwiseProduct(leg.q_max_rad - leg.q_min_rad));
      }

  NearestProblem problem{leg, p_H, sigma_min_m};
  IpoptSession session(kNearestMaxIterations);
  NearestPoint best;
  best.distance_m = std::numeric_limits<double>::infinity();
  std::string last_status;
  for (const Eigen::Vector3d& q0 : starts) {
    Eigen::Vector3d q;
    const SolveSummary s = session.solve(problem, q0, &q);
    ++best.starts;
    best.iterations += s.iterations;
    last_status = s.status;
    if (!s.usable) {
      ++best.failures;
      continue;
    }
    // The session solves with bound_relax_factor = 0; the clamp only guards
    // against round-off, so that the joints reported lie within the limits.
    q = q.cwiseMax(leg.q_min_rad).cwiseMin(leg.q_max_rad);
    const LegKinematics kin = legKinematics(leg, q);
    if (sigma_min_m > 0.0 && kin.sigmaMin() < sigma_min_m * (1.0 - 1e-9)) {
      ++best.failures;
      continue;
    }
    const double distance = (kin.p_HF - p_H).norm();
    if (distance < best.distance_m) {
      best.distance_m = distance;
      best.q_rad = q;
      best.nearest_H = kin.p_HF;
      best.sigma_min_m = kin.sigmaMin();
    }
    if (best.distance_m <= NearestPoint::kReachableTolerance_m) break;
  }
  if (!std::isfinite(best.distance_m))
    throw std::runtime_error("Ipopt found no nearest reachable point from " +
                             std::to_string(best.starts) + " starts (last status " + last_status +
                             ")");
  best.reachable = best.distance_m <= NearestPoint::kReachableTolerance_m;
  return best;
}

StepCheckResult checkSteps(const RobotParams& robot, const ReachParams& params,
                           const std::vector<Eigen::Vector2d>& r_beta) {
  validate(robot);
  validate(params);
  for (std::size_t i = 0; i < r_beta.size(); ++i) {
    requireNonNegative("steps[" + std::to_string(i) + "].r", r_beta[i](0));
    requireFinite("steps[" + std::to_string(i) + "].beta", r_beta[i](1));
  }
  StepCheckResult result;
  result.steps.resize(r_beta.size());
  for (std::size_t i = 0; i < r_beta.size(); ++i) {
    result.steps[i].r_m = r_beta[i](0);
    result.steps[i].beta_rad = r_beta[i](1);
    result.steps[i].r_max_m = std::numeric_limits<double>::infinity();
  }
  for (std::size_t leg = 0; leg < robot.legs.size(); ++leg) {
    // Each leg solves its distinct hip directions in ascending order, so that
    // every solve is warm-started from a close neighbour.
    std::vector<double> hip(r_beta.size());
    for (std::size_t i = 0; i < r_beta.size(); ++i)
      hip[i] = wrapAngle(hipDirection(robot.legs[leg], r_beta[i](1)));
    std::vector<std::size_t> order(hip.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&hip](std::size_t a, std::size_t b) { return hip[a] < hip[b]; });
    std::vector<double> unique;
    std::vector<std::size_t> slot(hip.size());
    for (std::size_t i : order) {
      if (unique.empty() || hip[i] - unique.back() > kSameDirection_rad) unique.push_back(hip[i]);
      slot[i] = unique.size() - 1;
    }
    const std::vector<DirectionReach> reach =
        reachInDirections(robot.legs[leg].leg, params, unique);
    for (const DirectionReach& d : reach) result.iterations += d.solve.iterations;
    for (std::size_t i = 0; i < r_beta.size(); ++i) {
      const DirectionReach& d = reach[slot[i]];
      StepCheck& s = result.steps[i];
      const bool failed_before = std::isnan(s.r_max_m);
      if (failed_before) continue;  // a failed leg decides the step
      if (!d.solve.usable || d.r_max_m < s.r_max_m) {
        s.r_max_m = d.r_max_m;
        s.leg = static_cast<int>(leg);
        s.status = d.solve.status;
      }
    }
  }
  double worst_margin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < result.steps.size(); ++i) {
    StepCheck& s = result.steps[i];
    const bool failed = std::isnan(s.r_max_m);
    s.margin_m = failed ? kNaN : s.r_max_m - s.r_m;
    s.violation = failed || s.margin_m < 0.0;
    result.violations += s.violation ? 1 : 0;
    result.failures += failed ? 1 : 0;
    const double rank = failed ? -std::numeric_limits<double>::infinity() : s.margin_m;
    if (!result.worst || rank < worst_margin) {
      worst_margin = rank;
      result.worst = static_cast<int>(i);
    }
  }
  return result;
}

}  // namespace quadtrack::verify
