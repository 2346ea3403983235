#pragma once
// Descent of the potential along the planner's iterates (eq. 8): U(p_{i+1}) <
// U(p_i) for every step, and the step gain alpha above which some iterate of
// this path would no longer descend.

#include <limits>
#include <optional>

#include "quadtrack/plan/planner.hpp"
#include "quadtrack/plan/scenario.hpp"

namespace quadtrack::verify {

struct DescentReport {
  PlanResult plan;
  int violations = 0;        // steps with U(p_{i+1}) >= U(p_i) (a step into an obstacle counts)
  std::optional<int> first_violation;  // i of the first such step; none when U decreased at every step
  double first_U_before = 0.0, first_U_after = 0.0;  // U at it (after: +inf in an obstacle)
  double max_increase = 0.0;  // largest U(p_{i+1}) - U(p_i) (<= 0 when U decreased everywhere)

  /// alpha_i = sup{alpha : U(p_i - step(a) g_i) < U(p_i) for every a in (0, alpha]}
  /// at each iterate p_i, step(a) the planner's step (a g_i shortened to
  /// max_step). alpha_max = min_i alpha_i; +inf when the shortening to
  /// max_step keeps every iterate descending whatever alpha.
  double alpha_max = std::numeric_limits<double>::infinity();
  std::optional<int> alpha_max_iteration;  // the iterate of alpha_max; none when it is +inf
  /// The same without the shortening (eq. 8 as printed).
  double alpha_max_unshortened = std::numeric_limits<double>::infinity();
  std::optional<int> alpha_max_unshortened_iteration;

  /// Resolution of the line search behind alpha_i: step lengths are scanned in
  /// kScanSteps equal parts of the searched range, then bisected.
  static constexpr int kScanSteps = 2048;
};

/// Plans the scenario and checks its iterates. Throws ParamError for an invalid
/// scenario.
DescentReport verifyDescent(const Scenario& scenario);

}  // namespace quadtrack::verify
