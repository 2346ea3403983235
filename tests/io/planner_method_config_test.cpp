// The planner section's method keys (method, repulsion, ge_cui_n, escape, navigation).

#include <doctest/doctest.h>

#include <string>

#include "quadtrack/io/config.hpp"
#include "quadtrack/io/input_error.hpp"

using namespace quadtrack;
using quadtrack::io::InputError;

namespace {

std::string scenario(const std::string& extra) {
  return "start: [0, 0]\ngoal: [8, 8]\nobstacles:\n  - {center: [1, 3], radius: 0.25}\n"
         "planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, "
         "epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05" +
         extra + "}\nsteps: {r: 0.02}\n";
}

std::string error(const std::string& extra) {
  try {
    io::parseScenario(scenario(extra), "S.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("a scenario without method keys plans with gradient and FIRAS") {
  const Scenario s = io::parseScenario(scenario(""), "S.yaml");
  CHECK(s.planner.method == PlannerMethod::kGradient);
  CHECK(s.field.repulsion == Repulsion::kFiras);
  // ...and writes no method keys back.
  CHECK(io::toYaml(s).find("method") == std::string::npos);
}

TEST_CASE("the method keys are read and written back exactly") {
  const Scenario s = io::parseScenario(
      scenario(", method: escape, repulsion: ge_cui, ge_cui_n: 1.5, escape: {max_escapes: 7, "
               "stall_window: 100, stall_progress: 0.02, walk_steps: 10, walk_clearance: 0.2, "
               "seed: 42}, navigation: {kappa: 4, inflation: 0.1, margin: 2, grid_cell: 0.05}"),
      "S.yaml");
  CHECK(s.planner.method == PlannerMethod::kEscape);
  CHECK(s.field.repulsion == Repulsion::kGeCui);
  CHECK(s.field.ge_cui_n == 1.5);
  CHECK(s.planner.escape.max_escapes == 7);
  CHECK(s.planner.escape.stall_window == 100);
  CHECK(s.planner.escape.stall_progress == 0.02);
  CHECK(s.planner.escape.walk_steps == 10);
  CHECK(s.planner.escape.walk_clearance_m == 0.2);
  CHECK(s.planner.escape.seed == 42u);
  CHECK(s.planner.navigation.kappa == 4.0);
  CHECK(s.planner.navigation.inflation_m == 0.1);
  CHECK(s.planner.navigation.margin_m == 2.0);
  CHECK(s.planner.navigation.grid_cell_m == 0.05);
  const Scenario back = io::parseScenario(io::toYaml(s), "back");
  CHECK(back.planner.method == s.planner.method);
  CHECK(back.field.repulsion == s.field.repulsion);
  CHECK(back.field.ge_cui_n == s.field.ge_cui_n);
  CHECK(back.planner.escape.seed == s.planner.escape.seed);
  CHECK(back.planner.escape.walk_clearance_m == s.planner.escape.walk_clearance_m);
  CHECK(back.planner.navigation.kappa == s.planner.navigation.kappa);
  CHECK(back.planner.navigation.grid_cell_m == s.planner.navigation.grid_cell_m);
}

TEST_CASE("an unknown method names the key and lists the valid ones") {
  const std::string e = error(", method: rrt");
  CHECK(e.find("S.yaml") != std::string::npos);
  CHECK(e.find("planner.method") != std::string::npos);
  CHECK(e.find("gradient, escape, navigation") != std::string::npos);
  CHECK(e.find("'rrt'") != std::string::npos);
  CHECK(error(", repulsion: coulomb").find("firas, ge_cui") != std::string::npos);
}

TEST_CASE("method settings out of range name their key") {
  CHECK(error(", escape: {max_escapes: -1}").find("planner.escape.max_escapes") != std::string::npos);
  CHECK(error(", escape: {stall_progress: 1.5}").find("planner.escape.stall_progress") !=
        std::string::npos);
  CHECK(error(", escape: {walk_clearance: -1}").find("planner.escape.walk_clearance") !=
        std::string::npos);
  CHECK(error(", escape: {seed: -3}").find("planner.escape.seed") != std::string::npos);
  CHECK(error(", escape: {jump: 3}").find("jump") != std::string::npos);
  CHECK(error(", navigation: {kappa: 0.5}").find("planner.navigation.kappa") != std::string::npos);
  CHECK(error(", navigation: {grid_cell: 5}").find("planner.navigation.grid_cell") !=
        std::string::npos);
  CHECK(error(", ge_cui_n: 9").find("planner.ge_cui_n") != std::string::npos);
}
