#pragma once
// A world to plan in: start, goal, obstacles and the planner's settings
// (the scenario YAML's content, without the file).

#include <Eigen/Core>
#include <vector>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/fields.hpp"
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

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using S = Scenario;
    a(field(kStartKey, &S::start_W).unit("m").expect(kCoordinateText)
          .in(-kMaxCoordinate_m, kMaxCoordinate_m).doc("the robot's start on the floor"));
    a(field(kGoalKey, &S::goal_W).unit("m").expect(kCoordinateText)
          .in(-kMaxCoordinate_m, kMaxCoordinate_m).doc("the goal on the floor"));
    a(field(kObstaclesKey, &S::obstacles).expect(kObstacleCountText)
          .in(0.0, static_cast<double>(kMaxObstacles)).doc("circular obstacles"));
    a(fields::group<S>(kPlannerSection, "the potential's gains and the planner's settings",
                       fields::flatten(&S::field), fields::flatten(&S::planner)));
    a(fields::group<S>("steps", "crab steps (IV.A)",
                       field("r", &S::step_r_m).unit("m")
                           .in(kMinStepLength_m, kMaxLength_m).noun("a step length")
                           .doc("crab step length r")));
  }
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
