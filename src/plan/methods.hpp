#pragma once
// The planner methods behind plan() (include/quadtrack/plan/planner.hpp); each
// takes validated params and a finite start.

#include <optional>

#include "quadtrack/plan/planner.hpp"

namespace quadtrack::detail {

PlanResult planGradient(const PotentialField& field, const PlannerParams& params,
                        const Eigen::Vector2d& start_W);
PlanResult planEscape(const PotentialField& field, const PlannerParams& params,
                      const Eigen::Vector2d& start_W);
PlanResult planNavigation(const PotentialField& field, const PlannerParams& params,
                          const Eigen::Vector2d& start_W);

/// Fills the end of a plan from its last iterate: final position, distance,
/// |grad U| there (0 inside an obstacle), the obstacle entered, the status.
void finishPlan(const PotentialField& field, PlanStatus status, PlanResult* result);

/// The obstacle containing p (a collision's), none when p is outside every one.
inline std::optional<int> obstacleEntered(const PotentialField& field, const Eigen::Vector2d& p) {
  return field.obstacleContaining(p);
}

/// One descent step of eq. (8), p <- p - alpha grad U, shortened to
/// params.max_step_m; appends the new iterate to the path and its length.
void takeDescentStep(const PlannerParams& params, const Eigen::Vector2d& grad, double grad_norm,
                     Eigen::Vector2d* p, PlanResult* result);

}  // namespace quadtrack::detail
