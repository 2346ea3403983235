#include "quadtrack/plan/scenario.hpp"

#include <string>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack {

namespace {

std::string describePoint(const Eigen::Vector2d& p) {
  return "[" + formatNumber(p.x()) + ", " + formatNumber(p.y()) + "]";
}

void requireOutside(const PotentialField& field, const std::string& key,
                    const Eigen::Vector2d& p) {
  const int inside = field.obstacleContaining(p);
  if (inside >= 0) {
    throw ParamError(key, "a point outside every obstacle",
                     describePoint(p) + ", inside obstacles[" + std::to_string(inside) + "]");
  }
}

}  // namespace

PotentialField makeField(const Scenario& scenario) {
  return PotentialField(scenario.field, scenario.goal_W, scenario.obstacles);
}

void validate(const Scenario& scenario) {
  requireFinite("start[0]", scenario.start_W.x());
  requireFinite("start[1]", scenario.start_W.y());
  validate(scenario.planner);
  requirePositive("steps.r", scenario.step_r_m);
  const PotentialField field = makeField(scenario);  // validates gains, goal, obstacles
  requireOutside(field, "start", scenario.start_W);
  requireOutside(field, "goal", scenario.goal_W);
}

}  // namespace quadtrack
