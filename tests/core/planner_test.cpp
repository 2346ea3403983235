#include "quadtrack/plan/planner.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "support/printers.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;
using Eigen::Vector2d;

namespace {
constexpr double kDescentSlack = 1e-12;  // relative round-off allowed in U(p_{i+1}) <= U(p_i)
}

TEST_CASE("the paper plan reaches the goal without entering an obstacle") {
  const Scenario s = paper::scenario();
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.status == PlanStatus::kReached);
  CHECK(r.final_distance_m <= s.planner.goal_tolerance_m);
  CHECK(r.min_clearance_m > 0.1);
  CHECK(r.iterations == static_cast<int>(r.path_W.size()) - 1);
  CHECK(r.path_W.front() == s.start_W);
  CHECK(r.path_W.back() == r.final_position_W);
  double length = 0.0;
  for (std::size_t i = 1; i < r.path_W.size(); ++i) {
    const double step = (r.path_W[i] - r.path_W[i - 1]).norm();
    CHECK(step <= s.planner.max_step_m * (1 + 1e-12));
    length += step;
  }
  CHECK(r.path_length_m == doctest::Approx(length).epsilon(1e-12));
  // The third obstacle lies next to the straight line: the path must detour.
  CHECK(r.path_length_m > (s.goal_W - s.start_W).norm() + 0.1);
}

TEST_CASE("iterates follow the exact rule of eq (8) with the step shortened to max_step") {
  const Scenario s = paper::scenario();
  const PotentialField field = makeField(s);
  const PlanResult r = plan(field, s.planner, s.start_W);
  for (std::size_t i = 0; i + 1 < r.path_W.size(); ++i) {
    Vector2d g;
    REQUIRE(field.gradient(r.path_W[i], &g));
    Vector2d step = s.planner.alpha * g;
    if (step.norm() > s.planner.max_step_m) step *= s.planner.max_step_m / step.norm();
    CHECK((r.path_W[i + 1] - (r.path_W[i] - step)).norm() <= 1e-15 * (1 + r.path_W[i].norm()));
  }
}

TEST_CASE("a start within goal tolerance is reached after zero iterations") {
  Scenario s = paper::scenario();
  s.start_W = s.goal_W + Vector2d(0.005, 0);
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.status == PlanStatus::kReached);
  CHECK(r.iterations == 0);
  CHECK(r.path_W.size() == 1);
}

TEST_CASE("a point obstacle straight ahead on the symmetry axis stops the descent at a saddle") {
  Scenario s;
  s.start_W = Vector2d(0, 0);
  s.goal_W = Vector2d(5, 0);
  s.obstacles = {CircleObstacle{Vector2d(2.5, 0), 0.3}};
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.status == PlanStatus::kSaddle);
  REQUIRE(r.critical_eigenvalues);
  CHECK((*r.critical_eigenvalues)(0) < 0.0);
  CHECK((*r.critical_eigenvalues)(1) > 0.0);
  CHECK(r.final_gradient_norm <= s.planner.epsilon);
  CHECK(r.final_position_W.x() < 2.2);
  CHECK(std::abs(r.final_position_W.y()) < 1e-12);
}

TEST_CASE("a cup of obstacles around the goal direction traps the descent in a local minimum") {
  Scenario s;
  s.start_W = Vector2d(0, 0);
  s.goal_W = Vector2d(6, 0);
  // A wall of overlapping discs across the way, its arms bent towards the start.
  for (double y = -1.6; y <= 1.6 + 1e-9; y += 0.4)
    s.obstacles.push_back(CircleObstacle{Vector2d(3.0 - 0.25 * y * y, y), 0.25});
  s.field.eta = 0.5;
  s.planner.alpha = 0.002;
  const PlanResult r = plan(makeField(s), s.planner, s.start_W + Vector2d(0, 0.05));
  CHECK(r.status == PlanStatus::kLocalMinimum);
  REQUIRE(r.critical_eigenvalues);
  CHECK((*r.critical_eigenvalues)(0) > 0.0);
  CHECK(r.final_position_W.x() < 2.75);  // in front of the wall's middle disc
  CHECK(r.final_gradient_norm <= s.planner.epsilon);
}

TEST_CASE("an oversized step that jumps into an obstacle is reported as a collision") {
  Scenario s;
  s.start_W = Vector2d(0, 0);
  s.goal_W = Vector2d(10, 0);
  s.obstacles = {CircleObstacle{Vector2d(2.0, 0.0), 0.5}};
  s.planner.alpha = 0.2;
  s.planner.max_step_m = 1.6;  // lands at x = 1.6, inside [1.5, 2.5]
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.status == PlanStatus::kCollision);
  CHECK(r.collided_obstacle == 0);
  CHECK(r.iterations == 1);
  CHECK(r.path_W.size() == 2);
  CHECK(r.min_clearance_m <= 0.0);
}

TEST_CASE("running out of iterations is reported, not hidden") {
  Scenario s = paper::scenario();
  s.planner.max_iterations = 10;
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.status == PlanStatus::kMaxIterations);
  CHECK(r.iterations == 10);
  CHECK(r.path_W.size() == 11);
}

TEST_CASE("a start inside an obstacle is a collision after zero iterations") {
  Scenario s = paper::scenario();
  const PlanResult r = plan(makeField(s), s.planner, Vector2d(1.0, 3.1));
  CHECK(r.status == PlanStatus::kCollision);
  CHECK(r.iterations == 0);
  CHECK(r.collided_obstacle == 0);
}

TEST_CASE("critical points are classified by the Hessian's eigenvalues") {
  Eigen::Vector2d ev;
  CHECK(classifyCriticalPoint(Eigen::Vector2d(1, 2).asDiagonal(), &ev) == PlanStatus::kLocalMinimum);
  CHECK(ev == Eigen::Vector2d(1, 2));
  CHECK(classifyCriticalPoint(Eigen::Vector2d(-1, -2).asDiagonal(), &ev) == PlanStatus::kMaximum);
  CHECK(classifyCriticalPoint(Eigen::Vector2d(-1, 2).asDiagonal(), &ev) == PlanStatus::kSaddle);
  Eigen::Matrix2d rotated;
  rotated << 0.0, 1.0, 1.0, 0.0;  // eigenvalues -1, 1
  CHECK(classifyCriticalPoint(rotated, &ev) == PlanStatus::kSaddle);
  // Degenerate: second order cannot tell, reported as a saddle.
  CHECK(classifyCriticalPoint(Eigen::Vector2d(0, 1).asDiagonal(), &ev) == PlanStatus::kSaddle);
  // A zero eigenvalue carrying rounding noise of either sign is still zero.
  CHECK(classifyCriticalPoint(Eigen::Vector2d(1e-17, 1).asDiagonal(), &ev) == PlanStatus::kSaddle);
  CHECK(classifyCriticalPoint(Eigen::Vector2d(-1, -1e-17).asDiagonal(), &ev) == PlanStatus::kSaddle);
}

TEST_CASE("U decreases along the planner iterates for small alpha") {
  quadtrack::test::checkProperty("U(p_{i+1}) <= U(p_i)", [] {
    Scenario s;
    s.start_W = Vector2d(0, 0);
    s.goal_W = Vector2d(*rc::gen::inRange(3000, 9000) / 1000.0, *rc::gen::inRange(3000, 9000) / 1000.0);
    const int n = *rc::gen::inRange(0, 6);
    for (int k = 0; k < n; ++k) {
      s.obstacles.push_back(CircleObstacle{
          Vector2d(*rc::gen::inRange(500, 9500) / 1000.0, *rc::gen::inRange(500, 9500) / 1000.0),
          *rc::gen::inRange(0, 500) / 1000.0});
    }
    const PotentialField field = makeField(s);
    RC_PRE(!field.obstacleContaining(s.start_W) && !field.obstacleContaining(s.goal_W));
    // Small steps: alpha small against the curvature met along the way.
    s.planner.alpha = 1e-3;
    s.planner.max_step_m = 0.01;
    s.planner.max_iterations = 5000;
    const PlanResult r = plan(field, s.planner, s.start_W);
    for (std::size_t i = 0; i + 1 < r.path_W.size(); ++i) {
      const FieldSample a = field.evaluate(r.path_W[i]);
      const FieldSample b = field.evaluate(r.path_W[i + 1]);
      RC_ASSERT(a.valid);
      RC_ASSERT(b.valid);
      RC_ASSERT(b.value <= a.value + kDescentSlack * std::abs(a.value));
    }
  });
}

TEST_CASE("invalid planner params are rejected with their key") {
  const Scenario s = paper::scenario();
  PlannerParams p = s.planner;
  p.alpha = -1.0;
  CHECK_THROWS_WITH_AS(plan(makeField(s), p, s.start_W), doctest::Contains("planner.alpha"),
                       ParamError);
  p = s.planner;
  p.max_iterations = 0;
  CHECK_THROWS_WITH_AS(plan(makeField(s), p, s.start_W),
                       doctest::Contains("planner.max_iterations"), ParamError);
}

TEST_CASE("a goal tolerance below epsilon/zeta is rejected: the descent would stop short of the goal") {
  Scenario s = paper::scenario();
  s.field.zeta = 0.05;  // epsilon / zeta = 0.02 m > 0.01 m
  // What the rule does with it: the goal's own bowl passes for a local minimum.
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.status == PlanStatus::kLocalMinimum);
  CHECK(r.final_distance_m == doctest::Approx(0.02).epsilon(0.05));
  CHECK_THROWS_WITH_AS(validate(s), doctest::Contains("planner.goal_tolerance"), ParamError);
  CHECK(goalToleranceFloor(s.field, s.planner) == doctest::Approx(0.02));
  s.planner.goal_tolerance_m = 0.03;
  CHECK_NOTHROW(validate(s));
  CHECK(plan(makeField(s), s.planner, s.start_W).status == PlanStatus::kReached);
}

TEST_CASE("the iteration budget is bounded so that the path reservation stays sane") {
  Scenario s = paper::scenario();
  s.planner.max_iterations = static_cast<int>(kMaxPlannerIterations) + 1;
  CHECK_THROWS_WITH_AS(plan(makeField(s), s.planner, s.start_W),
                       doctest::Contains("planner.max_iterations"), ParamError);
}

TEST_CASE("a scenario with start or goal inside an obstacle is invalid") {
  Scenario s = paper::scenario();
  s.goal_W = Vector2d(5.1, 7.0);
  CHECK_THROWS_WITH_AS(validate(s), doctest::Contains("goal"), ParamError);
  s = paper::scenario();
  s.start_W = Vector2d(1.0, 2.8);
  CHECK_THROWS_WITH_AS(validate(s), doctest::Contains("inside obstacles[0]"), ParamError);
}
