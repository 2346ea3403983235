#pragma once
// Walk plans the walk tests share.

#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::test {

/// A straight walk of n crab steps of r in direction beta from the origin.
inline WalkPlan straightPlan(int n, double r, double beta) {
  WalkPlan plan;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d q = p + stepDisplacement(r, beta);
    plan.steps.push_back(CrabStep{r, beta, p, q});
    p = q;
  }
  plan.goal_W = p;
  return plan;
}

}  // namespace quadtrack::test
