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

/// Throws ParamError (YAML key spelling) for invalid values, and for a start or
/// goal inside (or on) an obstacle.
void validate(const Scenario& scenario);

/// The scenario's potential field.
PotentialField makeField(const Scenario& scenario);

}  // namespace quadtrack
