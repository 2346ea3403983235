#include "quadtrack/plan/scenario.hpp"

#include <string>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/bounds.hpp"

namespace quadtrack {

namespace {

std::string describePoint(const Eigen::Vector2d& p) {
  return "[" + formatNumber(p.x()) + ", " + formatNumber(p.y()) + "]";
}

void requireOutside(const PotentialField& field, const std::string& key,
                    const Eigen::Vector2d& p) {
  const int inside = field.obstacleContaining(p);
  if (inside >= 0) {
    const CircleObstacle& o = field.obstacles()[static_cast<std::size_t>(inside)];
    const bool touching = (p - o.center_W).norm() - o.radius_m > 0.0;
    throw ParamError(key, "a point outside every obstacle (by more than 1 nm)",
                     describePoint(p) +
                         (touching ? ", within 1 nm of obstacles[" : ", inside obstacles[") +
                         std::to_string(inside) + "]");
  }
}

}  // namespace

PotentialField makeField(const Scenario& scenario) {
  return PotentialField(scenario.field, scenario.goal_W, scenario.obstacles);
}

double goalToleranceFloor(const FieldParams& field, const PlannerParams& planner) {
  return planner.epsilon / field.zeta;
}

void validateGoalTolerance(const FieldParams& field, const PlannerParams& planner) {
  const double floor_m = goalToleranceFloor(field, planner);
  if (!(planner.goal_tolerance_m > floor_m)) {
    throw ParamError("planner.goal_tolerance",
                     "a tolerance > planner.epsilon / planner.zeta = " + formatNumber(floor_m) +
                         " m (nearer the goal |grad U| = zeta d is below epsilon and the descent "
                         "stops short of it)",
                     formatNumber(planner.goal_tolerance_m));
  }
  if (!(field.zeta * field.d_goal_star_m > planner.epsilon)) {
    throw ParamError("planner.d_goal_star",
                     "a distance > planner.epsilon / planner.zeta = " + formatNumber(floor_m) +
                         " m (beyond it |grad U| = zeta d_goal_star, which must exceed epsilon)",
                     formatNumber(field.d_goal_star_m));
  }
}

void validate(const Scenario& scenario) {
  requireCoordinate("start[0]", scenario.start_W.x());
  requireCoordinate("start[1]", scenario.start_W.y());
  validate(scenario.planner);
  requirePositive("steps.r", scenario.step_r_m);
  requireLength("steps.r", scenario.step_r_m);
  if (scenario.step_r_m < kMinStepLength_m)
    throw ParamError("steps.r", "a step length >= 0.0001 m", formatNumber(scenario.step_r_m));
  const PotentialField field = makeField(scenario);  // validates gains, goal, obstacles
  validateGoalTolerance(scenario.field, scenario.planner);
  requireOutside(field, "start", scenario.start_W);
  requireOutside(field, "goal", scenario.goal_W);
}

}  // namespace quadtrack
