// The planner methods escape and navigation against the traps of gradient
// descent, and what every method promises about its path.

#include <doctest/doctest.h>

#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;
using Eigen::Vector2d;

namespace {

constexpr double kRequiredClearance_m = 0.10;  // docs/commands/planners.md's bar for escape and navigation

// A disc exactly on the start-goal line: gradient descent ends at a saddle.
Scenario onTheLine() {
  Scenario s;
  s.start_W = Vector2d(0, 0);
  s.goal_W = Vector2d(5, 0);
  s.obstacles = {CircleObstacle{Vector2d(2.5, 0), 0.3}};
  return s;
}

// A U of overlapping discs open towards the start: a local minimum inside it.
Scenario cup() {
  Scenario s;
  s.start_W = Vector2d(0, 0.05);
  s.goal_W = Vector2d(6, 0);
  for (double y = -1.6; y <= 1.6 + 1e-9; y += 0.4)
    s.obstacles.push_back(CircleObstacle{Vector2d(3.0 - 0.25 * y * y, y), 0.25});
  s.field.eta = 0.5;
  s.planner.alpha = 0.002;
  return s;
}

// The goal 0.2 m from a disc ("goals non-reachable with obstacles nearby").
Scenario goalNearObstacle() {
  Scenario s;
  s.start_W = Vector2d(0, 0);
  s.goal_W = Vector2d(5, 0);
  s.obstacles = {CircleObstacle{Vector2d(5.5, 0.0), 0.3}};
  return s;
}

PlanResult planWith(Scenario s, PlannerMethod method, Repulsion repulsion = Repulsion::kFiras) {
  s.planner.method = method;
  s.field.repulsion = repulsion;
  return plan(makeField(s), s.planner, s.start_W);
}

// What every reached plan promises: starts at the start, steps <= max_step,
// ends within the goal tolerance, length = sum of steps, clearance over the iterates.
void checkPath(const Scenario& s, const PlanResult& r) {
  REQUIRE(!r.path_W.empty());
  CHECK(r.path_W.front() == s.start_W);
  CHECK(r.iterations == static_cast<int>(r.path_W.size()) - 1);
  CHECK(r.final_position_W == r.path_W.back());
  double length = 0.0;
  double clearance = std::numeric_limits<double>::infinity();
  const PotentialField field = makeField(s);
  for (std::size_t i = 0; i < r.path_W.size(); ++i) {
    clearance = std::min(clearance, field.clearance(r.path_W[i]));
    if (i == 0) continue;
    const double step = (r.path_W[i] - r.path_W[i - 1]).norm();
    CHECK(step <= s.planner.max_step_m * (1 + 1e-12));
    length += step;
  }
  CHECK(r.path_length_m == doctest::Approx(length).epsilon(1e-9));
  CHECK(r.min_clearance_m == doctest::Approx(clearance).epsilon(1e-12));
  if (r.reached()) CHECK(r.final_distance_m <= s.planner.goal_tolerance_m);
}

}  // namespace

TEST_CASE("gradient is the default method and plans exactly as before") {
  const Scenario s = paper::scenario();
  CHECK(s.planner.method == PlannerMethod::kGradient);
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.method == PlannerMethod::kGradient);
  CHECK(r.escapes == 0);
  CHECK(r.potential == NavigationPotential::kNone);
  CHECK(r.reached());
}

TEST_CASE("an obstacle exactly on the start-goal line: gradient stops at a saddle, escape and "
          "navigation go round it") {
  const Scenario s = onTheLine();
  const PlanResult g = planWith(s, PlannerMethod::kGradient);
  CHECK(g.status == PlanStatus::kSaddle);
  CHECK(g.final_distance_m > 2.0);
  for (PlannerMethod m : {PlannerMethod::kEscape, PlannerMethod::kNavigation}) {
    CAPTURE(methodName(m));
    const PlanResult r = planWith(s, m);
    CHECK(r.method == m);
    CHECK(r.status == PlanStatus::kReached);
    CHECK(r.min_clearance_m >= kRequiredClearance_m);
    checkPath(s, r);
    if (m == PlannerMethod::kEscape) CHECK(r.escapes >= 1);
  }
  const PlanResult nav = planWith(s, PlannerMethod::kNavigation);
  CHECK(nav.potential == NavigationPotential::kSphereWorld);
  CHECK(nav.kappa >= 2.0);
}

TEST_CASE("a U of obstacles: gradient is trapped in a local minimum, escape and navigation get "
          "out") {
  const Scenario s = cup();
  const PlanResult g = planWith(s, PlannerMethod::kGradient);
  CHECK(g.status == PlanStatus::kLocalMinimum);
  CHECK(!g.reached());
  for (PlannerMethod m : {PlannerMethod::kEscape, PlannerMethod::kNavigation}) {
    CAPTURE(methodName(m));
    const PlanResult r = planWith(s, m);
    CHECK(r.status == PlanStatus::kReached);
    CHECK(r.min_clearance_m >= kRequiredClearance_m);
    checkPath(s, r);
  }
  // Overlapping discs: not a sphere world, so the harmonic grid.
  const PlanResult nav = planWith(s, PlannerMethod::kNavigation);
  CHECK(nav.potential == NavigationPotential::kHarmonicGrid);
  CHECK(std::isnan(nav.kappa));
  CHECK(nav.grid_cell_m == s.planner.navigation.grid_cell_m);
}

TEST_CASE("a goal 0.2 m from an obstacle: FIRAS stops short and says so, Ge-Cui and navigation "
          "reach it") {
  const Scenario s = goalNearObstacle();
  const PlanResult firas = planWith(s, PlannerMethod::kGradient);
  CHECK(firas.status == PlanStatus::kLocalMinimum);
  CHECK(firas.final_distance_m > s.planner.goal_tolerance_m);
  const PlanResult escape_firas = planWith(s, PlannerMethod::kEscape);
  CHECK(!escape_firas.reached());  // U's minimum is not at the goal: no escape helps
  CHECK(escape_firas.final_distance_m > s.planner.goal_tolerance_m);
  for (PlannerMethod m : {PlannerMethod::kGradient, PlannerMethod::kEscape}) {
    const PlanResult r = planWith(s, m, Repulsion::kGeCui);
    CHECK(r.status == PlanStatus::kReached);
    CHECK(r.min_clearance_m >= kRequiredClearance_m);
    checkPath(s, r);
  }
  const PlanResult nav = planWith(s, PlannerMethod::kNavigation);
  CHECK(nav.status == PlanStatus::kReached);
  CHECK(nav.inflation_m == doctest::Approx(0.1));  // half the goal's clearance
  CHECK(nav.min_clearance_m >= kRequiredClearance_m - 1e-12);
  checkPath(s, nav);
}

TEST_CASE("escape is reproducible from its seed, and the seed matters") {
  Scenario s = onTheLine();
  s.planner.method = PlannerMethod::kEscape;
  const PlanResult a = plan(makeField(s), s.planner, s.start_W);
  const PlanResult b = plan(makeField(s), s.planner, s.start_W);
  REQUIRE(a.path_W.size() == b.path_W.size());
  for (std::size_t i = 0; i < a.path_W.size(); ++i) CHECK(a.path_W[i] == b.path_W[i]);
  s.planner.escape.seed = 2;
  const PlanResult c = plan(makeField(s), s.planner, s.start_W);
  bool differs = c.path_W.size() != a.path_W.size();
  for (std::size_t i = 0; !differs && i < a.path_W.size(); ++i) differs = c.path_W[i] != a.path_W[i];
  CHECK(differs);
}

TEST_CASE("escape is bounded: with no escapes allowed it stops where gradient stops") {
  Scenario s = onTheLine();
  s.planner.method = PlannerMethod::kEscape;
  s.planner.escape.max_escapes = 0;
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.status == PlanStatus::kSaddle);
  CHECK(r.escapes == 0);
  s.planner.method = PlannerMethod::kGradient;
  const PlanResult g = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.final_position_W == g.final_position_W);
  CHECK(r.iterations == g.iterations);
}

TEST_CASE("navigation with a kappa given uses it, and the paper scenario is a sphere world") {
  Scenario s = paper::scenario();
  s.planner.method = PlannerMethod::kNavigation;
  s.planner.navigation.kappa = 8.0;
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  CHECK(r.status == PlanStatus::kReached);
  CHECK(r.potential == NavigationPotential::kSphereWorld);
  CHECK(r.kappa == 8.0);
  checkPath(s, r);
}

TEST_CASE("a goal walled in by overlapping discs: navigation says stalled, never reached") {
  Scenario s;
  s.start_W = Vector2d(0, 0);
  s.goal_W = Vector2d(5, 0);
  for (int k = 0; k < 24; ++k) {
    const double a = 2.0 * M_PI * k / 24.0;
    s.obstacles.push_back(CircleObstacle{s.goal_W + 1.0 * Vector2d(std::cos(a), std::sin(a)), 0.2});
  }
  const PlanResult r = planWith(s, PlannerMethod::kNavigation);
  CHECK(r.status == PlanStatus::kStalled);
  CHECK(r.final_distance_m > 0.5);
  const PlanResult e = planWith(s, PlannerMethod::kEscape);
  CHECK(!e.reached());
}

TEST_CASE("every method's plan keeps its path promises on random worlds") {
  quadtrack::test::checkProperty("path promises", [] {
    Scenario s;
    s.start_W = Vector2d(0.5, 0.5);
    s.goal_W = Vector2d(*rc::gen::inRange(3000, 9000) / 1000.0, *rc::gen::inRange(3000, 9000) / 1000.0);
    const int n = *rc::gen::inRange(0, 6);
    for (int k = 0; k < n; ++k) {
      s.obstacles.push_back(CircleObstacle{
          Vector2d(*rc::gen::inRange(1500, 9500) / 1000.0, *rc::gen::inRange(1500, 9500) / 1000.0),
          *rc::gen::inRange(0, 500) / 1000.0});
    }
    const PotentialField field = makeField(s);
    RC_PRE(field.clearance(s.start_W) > 0.3 && field.clearance(s.goal_W) > 0.3);
    s.planner.max_iterations = 20000;
    for (PlannerMethod m : {PlannerMethod::kGradient, PlannerMethod::kEscape, PlannerMethod::kNavigation}) {
      s.planner.method = m;
      const PlanResult r = plan(field, s.planner, s.start_W);
      RC_ASSERT(r.path_W.front() == s.start_W);
      RC_ASSERT(r.iterations == static_cast<int>(r.path_W.size()) - 1);
      for (std::size_t i = 1; i < r.path_W.size(); ++i)
        RC_ASSERT((r.path_W[i] - r.path_W[i - 1]).norm() <= s.planner.max_step_m * (1 + 1e-12));
      // Never "reached" short of the goal.
      if (r.reached()) RC_ASSERT(r.final_distance_m <= s.planner.goal_tolerance_m);
      if (m != PlannerMethod::kGradient) RC_ASSERT(r.min_clearance_m > 0.0);
    }
  });
}

TEST_CASE("method settings out of range are ParamErrors with their keys") {
  const Scenario s = paper::scenario();
  const auto rejects = [&](PlannerParams p, const char* key) {
    CHECK_THROWS_WITH_AS(plan(makeField(s), p, s.start_W), doctest::Contains(key), ParamError);
  };
  PlannerParams p = s.planner;
  p.escape.max_escapes = -1;
  rejects(p, "planner.escape.max_escapes");
  p = s.planner;
  p.escape.stall_window = 1;
  rejects(p, "planner.escape.stall_window");
  p = s.planner;
  p.escape.stall_progress = 1.0;
  rejects(p, "planner.escape.stall_progress");
  p = s.planner;
  p.escape.walk_clearance_m = -0.1;
  rejects(p, "planner.escape.walk_clearance");
  p = s.planner;
  p.navigation.kappa = 0.5;
  rejects(p, "planner.navigation.kappa");
  p = s.planner;
  p.navigation.grid_cell_m = 0.0;
  rejects(p, "planner.navigation.grid_cell");
  p = s.planner;
  p.navigation.margin_m = 0.0;
  rejects(p, "planner.navigation.margin");
}

TEST_CASE("method names round-trip and unknown names are refused") {
  for (PlannerMethod m : {PlannerMethod::kGradient, PlannerMethod::kEscape, PlannerMethod::kNavigation})
    CHECK(parseMethod(methodName(m)) == m);
  CHECK(!parseMethod("rrt"));
  CHECK(methodNames() == "gradient, escape, navigation");
}
