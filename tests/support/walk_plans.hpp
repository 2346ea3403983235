#pragma once
// A walk plan with a sharp turn, shared by the walk and physics tests (a
// straight one is the library's straightWalkPlan).

#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::test {

/// n1 crab steps of r in direction beta1 from the origin, then n2 in beta2: a
/// sharp turn of beta2 - beta1 at the n1-th step's end.
inline WalkPlan turnPlan(int n1, double beta1, int n2, double beta2, double r = 0.02) {
  WalkPlan plan = straightWalkPlan(n1, r, beta1);
  const Eigen::Vector2d corner = plan.goal_W;
  for (CrabStep step : straightWalkPlan(n2, r, beta2).steps) {
    step.start_W += corner;
    step.end_W += corner;
    plan.steps.push_back(step);
  }
  plan.goal_W = plan.steps.back().end_W;
  return plan;
}

}  // namespace quadtrack::test
