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

/// n1 crab steps of r in direction beta1 from the origin, then n2 in beta2: a
/// sharp turn of beta2 - beta1 at the n1-th step's end.
inline WalkPlan turnPlan(int n1, double beta1, int n2, double beta2, double r = 0.02) {
  WalkPlan plan;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int k = 0; k < n1 + n2; ++k) {
    const double beta = k < n1 ? beta1 : beta2;
    const Eigen::Vector2d q = p + stepDisplacement(r, beta);
    plan.steps.push_back(CrabStep{r, beta, p, q});
    p = q;
  }
  plan.goal_W = p;
  return plan;
}

}  // namespace quadtrack::test
