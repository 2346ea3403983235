#pragma once
// A world to plan in: start, goal, obstacles and the planner's settings
// (the scenario YAML's content, without the file).

#include <Eigen/Core>
#include <vector>

#include "quadtrack/field/potential_field.hpp"
#include "quadtrack/plan/planner.hpp"

namespace quadtrack {

struct Scenario {
  Eigen::Vector2d start_W = Eigen::Vector2d::Zero();  // [m]
  Eigen::Vector2d goal_W = Eigen::Vector2d(8.0, 8.0); // [m]
  std::vector<CircleObstacle> obstacles;
  FieldParams field;
  PlannerParams planner;
  double step_r_m = 0.02;  // crab step length r of IV.A [m]
};

/// Throws ParamError (YAML key spelling) for invalid values, for a start or
/// goal inside (or on) an obstacle, and for goal_tolerance <= epsilon / zeta
/// (see goalToleranceFloor).
void validate(const Scenario& scenario);

/// Near the goal |grad U| = zeta |p - goal| (eq. 7), so the descent meets its
/// critical-point test at |p - goal| = epsilon / zeta: a goal tolerance at or
/// below that is never reached, and the run ends as a "local_minimum" at the
/// goal's own bowl. Returns epsilon / zeta [m].
double goalToleranceFloor(const FieldParams& field, const PlannerParams& planner);

/// Throws ParamError ("planner.goal_tolerance") unless goal_tolerance >
/// goalToleranceFloor, and ("planner.d_goal_star") unless zeta d*_goal >
/// epsilon: beyond d*_goal |grad U_att| = zeta d*_goal (eq. 7), so at or below
/// epsilon every start away from obstacles would stop at once as a "critical point".
void validateGoalTolerance(const FieldParams& field, const PlannerParams& planner);

/// The scenario's potential field.
PotentialField makeField(const Scenario& scenario);

}  // namespace quadtrack
