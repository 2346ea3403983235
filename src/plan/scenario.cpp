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
  const std::optional<int> inside = field.obstacleContaining(p);
  if (inside) {
    const CircleObstacle& o = field.obstacles()[static_cast<std::size_t>(*inside)];
    const bool touching = (p - o.center_W).norm() - o.radius_m > 0.0;
    throw ParamError(key, "a point outside every obstacle (by more than 1 nm)",
                     describePoint(p) +
                         (touching ? ", within 1 nm of obstacles[" : ", inside obstacles[") +
                         std::to_string(*inside) + "]");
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
  const auto key = [](const char* name) { return fields::join(kPlannerSection, name); };
  const std::string tolerance = key(fields::keyOf(&PlannerParams::goal_tolerance_m));
  const std::string ratio = key(fields::keyOf(&PlannerParams::epsilon)) + " / " +
                            key(fields::keyOf(&FieldParams::zeta));
  const double floor_m = goalToleranceFloor(field, planner);
  if (!(planner.goal_tolerance_m > floor_m)) {
    throw ParamError(tolerance,
                     "a tolerance > " + ratio + " = " + formatNumber(floor_m) +
                         " m (nearer the goal |grad U| = zeta d is below epsilon and the descent "
                         "stops short of it)",
                     formatNumber(planner.goal_tolerance_m));
  }
  if (!(field.zeta * field.d_goal_star_m > planner.epsilon)) {
    throw ParamError(key(fields::keyOf(&FieldParams::d_goal_star_m)),
                     "a distance > " + ratio + " = " + formatNumber(floor_m) +
                         " m (beyond it |grad U| = zeta d_goal_star, which must exceed epsilon)",
                     formatNumber(field.d_goal_star_m));
  }
}

void validate(const Scenario& scenario) {
  // The domains of every field (start, planner.*, steps.r, obstacles[i].*),
  // then what involves more than one.
  fields::validate(scenario, "");
  const PotentialField field = makeField(scenario);
  validateGoalTolerance(scenario.field, scenario.planner);
  requireOutside(field, kStartKey, scenario.start_W);
  requireOutside(field, kGoalKey, scenario.goal_W);
}

}  // namespace quadtrack
