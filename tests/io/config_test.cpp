#include "quadtrack/io/config.hpp"

#include <doctest/doctest.h>

#include <string>

#include "quadtrack/io/input_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "support/printers.hpp"
#include "support/test_data.hpp"

using namespace quadtrack;
using quadtrack::io::InputError;

using quadtrack::test::kData;

namespace {

const char* kScenario = R"(start: [0, 0]
goal: [8, 8]
obstacles:
  - {center: [1, 3], radius: 0.25}
planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}
steps: {r: 0.02}
)";

const char* kLeg = R"(leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-1.5708, 1.5708], [-1.5708, 1.5708], [-3.1416, 3.1416]], home: [0.0, 0.7854, -2.3562]}
controller: {K: [5, 5, 5], dt: 0.001, duration: 3.0}
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  REQUIRE_MESSAGE(pos != std::string::npos, from);
  return text.replace(pos, from.size(), to);
}

// The error message for a scenario edited by one replacement.
std::string scenarioError(const std::string& from, const std::string& to) {
  try {
    io::parseScenario(replaced(kScenario, from, to), "S.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string legError(const std::string& from, const std::string& to) {
  try {
    io::parseLegConfig(replaced(kLeg, from, to), "L.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("the contract's scenario and leg files load with their values in SI units") {
  const Scenario s = io::loadScenario(kData + "/scenario_ok.yaml");
  CHECK(s.goal_W == Eigen::Vector2d(8, 8));
  CHECK(s.obstacles.size() == 3);
  CHECK(s.obstacles[2].center_W == Eigen::Vector2d(4, 3.8));
  CHECK(s.field.q_star_m == 1.5);
  CHECK(s.planner.max_iterations == 200000);
  CHECK(s.step_r_m == 0.02);
  const io::LegConfig l = io::loadLegConfig(kData + "/leg_ok.yaml");
  CHECK(l.leg.a_m == Eigen::Vector3d(0.02, 0.06, 0.10));
  CHECK(l.controller.K == 5.0 * Eigen::Matrix3d::Identity());
  CHECK(l.controller.integrator == Integrator::kRk4);
  CHECK(l.leg.q_max_rad(2) == 3.1416);
}

TEST_CASE("written YAML reads back to the same values") {
  Scenario s = paper::scenario();
  s.planner.alpha = 0.1 + 1e-17;  // not exactly representable in short decimal
  const Scenario back = io::parseScenario(io::toYaml(s), "roundtrip");
  CHECK(back.planner.alpha == s.planner.alpha);
  CHECK(back.obstacles.size() == s.obstacles.size());
  CHECK(back.obstacles[2].center_W == s.obstacles[2].center_W);
  io::LegConfig l{paper::leg(), paper::controller()};
  l.controller.K << 6, 1, 0, 1, 5, 0, 0, 0, 4;
  l.controller.max_joint_speed_rad_s = 3.0;
  l.leg.theta_offset_rad = Eigen::Vector3d(0.01, 0.0, -0.02);
  const io::LegConfig lb = io::parseLegConfig(io::toYaml(l), "roundtrip");
  CHECK(lb.controller.K == l.controller.K);
  CHECK(lb.controller.max_joint_speed_rad_s == 3.0);
  CHECK(lb.leg.theta_offset_rad == l.leg.theta_offset_rad);
  CHECK(lb.leg.home_rad == l.leg.home_rad);
}

TEST_CASE("a missing file names the file") {
  CHECK_THROWS_WITH_AS(io::loadScenario("/nonexistent/S.yaml"),
                       doctest::Contains("/nonexistent/S.yaml: cannot read file"), InputError);
}

TEST_CASE("malformed YAML names the file and line") {
  CHECK_THROWS_WITH_AS(io::parseScenario("start: [0, 0\ngoal: [1, 1]\n", "S.yaml"),
                       doctest::Contains("S.yaml:"), InputError);
  CHECK_THROWS_WITH_AS(io::parseScenario("", "S.yaml"), doctest::Contains("empty document"),
                       InputError);
}

TEST_CASE("a key with control characters is quoted with escapes: the message stays one line") {
  // Found by fuzz_scenario_yaml (fuzz/seeds/regressions/): an unknown key
  // holding a newline printed its message over two lines.
  CHECK(scenarioError("goal: [8, 8]", "goal: [8, 8]\n\"plan\\ner\": 1") ==
        "S.yaml:3: key 'plan\\ner': expected one of the keys {start, goal, obstacles, planner, "
        "steps}, found unknown key 'plan\\ner'");
  CHECK(scenarioError("goal: [8, 8]", "goal: [8, 8]\n\"a\\x07b\": 1").find("'a\\x07b'") !=
        std::string::npos);
}

TEST_CASE("bad scenario values name file, key, expectation and what was found") {
  CHECK(scenarioError("goal: [8, 8]", "goal: [8, 8]\ngoal: [7, 7]") ==
        "S.yaml:3: key 'goal': expected each key given once, found 'goal' again");
  CHECK(scenarioError("goal: [8, 8]", "goal: [8, 8]\ngaol: [1, 1]") ==
        "S.yaml:3: key 'gaol': expected one of the keys {start, goal, obstacles, planner, steps}, "
        "found unknown key 'gaol'");
  CHECK(scenarioError("goal: [8, 8]\n", "") ==
        "S.yaml:1: key 'goal': expected a value (the key is required), found nothing (the key is "
        "missing)");
  CHECK(scenarioError("goal: [8, 8]", "goal: [8, 8, 1]") ==
        "S.yaml:2: key 'goal': expected a list of 2 items, found a list of 3 items [8, 8, 1]");
  CHECK(scenarioError("eta: 0.1", "eta: .nan") ==
        "S.yaml:5: key 'planner.eta': expected a finite number, found '.nan'");
  CHECK(scenarioError("eta: 0.1", "eta: -0.1") ==
        "S.yaml:5: key 'planner.eta': expected a number > 0, found '-0.1'");
  CHECK(scenarioError("alpha: 0.01", "alpha: fast") ==
        "S.yaml:5: key 'planner.alpha': expected a number, found 'fast'");
  CHECK(scenarioError("max_iterations: 200000", "max_iterations: 2.5") ==
        "S.yaml:5: key 'planner.max_iterations': expected an integer, found '2.5'");
  CHECK(scenarioError("radius: 0.25", "radius: -1") ==
        "S.yaml:4: key 'obstacles[0].radius': expected a length in [0, 1000] m (docs/formats.md, "
        "Limits), found '-1'");
  CHECK(scenarioError("goal_tolerance: 0.01", "goal_tolerance: 0") ==
        "S.yaml:5: key 'planner.goal_tolerance': expected a number > 0, found '0'");
  CHECK(scenarioError("start: [0, 0]", "start: [0, .inf]") ==
        "S.yaml:1: key 'start[1]': expected a finite number, found '.inf'");
  CHECK(scenarioError("obstacles:\n  - {center: [1, 3], radius: 0.25}", "obstacles: {center: [1, 3]}") ==
        "S.yaml:3: key 'obstacles': expected a list, found {center: [1, 3]}");
  CHECK(scenarioError("r: 0.02", "r: 0") ==
        "S.yaml:6: key 'steps.r': expected a step length in [0.0001, 1000] m, found '0'");
  CHECK(scenarioError("r: 0.02", "r: 1e-300") ==
        "S.yaml:6: key 'steps.r': expected a step length in [0.0001, 1000] m, found '1e-300'");
  CHECK(scenarioError("max_step: 0.05}", "max_step: 0.05, beta: 1}") ==
        "S.yaml:5: key 'planner.beta': expected one of the keys {eta, zeta, q_star, "
        "d_goal_star, repulsion, ge_cui_n, alpha, epsilon, max_iterations, goal_tolerance, "
        "max_step, method, escape, navigation}, found unknown key 'beta'");
}

TEST_CASE("a goal tolerance the descent cannot reach is bad input") {
  CHECK(scenarioError("zeta: 1.0", "zeta: 0.05") ==
        "S.yaml:5: key 'planner.goal_tolerance': expected a tolerance > planner.epsilon / "
        "planner.zeta = 0.02 m (nearer the goal |grad U| = zeta d is below epsilon and the "
        "descent stops short of it), found 0.01");
  CHECK(scenarioError("d_goal_star: 10.0", "d_goal_star: 0.0005") ==
        "S.yaml:5: key 'planner.d_goal_star': expected a distance > planner.epsilon / "
        "planner.zeta = 0.001 m (beyond it |grad U| = zeta d_goal_star, which must exceed "
        "epsilon), found 0.0005");
  CHECK(scenarioError("max_iterations: 200000", "max_iterations: 20000000") ==
        "S.yaml:5: key 'planner.max_iterations': expected an integer in [1, 10000000], found "
        "'20000000'");
}

TEST_CASE("a start or goal inside an obstacle is bad input") {
  CHECK(scenarioError("goal: [8, 8]", "goal: [1.1, 3]") ==
        "S.yaml:2: key 'goal': expected a point outside every obstacle (by more than 1 nm), found "
        "[1.1, 3], inside "
        "obstacles[0]");
  // Outside, but closer than the contact distance of the field.
  CHECK(scenarioError("goal: [8, 8]", "goal: [1.2500000001, 3]") ==
        "S.yaml:2: key 'goal': expected a point outside every obstacle (by more than 1 nm), found "
        "[1.2500000001, 3], within 1 nm of obstacles[0]");
}

TEST_CASE("bad leg values name file, key, expectation and what was found") {
  CHECK(legError("a: [0.02, 0.06, 0.10]", "a: [0.02, 0, 0.10]") ==
        "L.yaml:1: key 'leg.a[1]': expected a length in (0, 1000] m, found '0'");
  CHECK(legError("[-3.1416, 3.1416]]", "[3.1416, -3.1416]]") ==
        "L.yaml:1: key 'leg.joint_limits[2]': expected [min, max] with min < max, found "
        "[3.1416, -3.1416]");
  CHECK(legError("home: [0.0, 0.7854, -2.3562]", "home: [0.0, 2.0, -2.3562]")
            .find("key 'leg.home[1]': expected a joint angle within leg.joint_limits[1]") !=
        std::string::npos);
  CHECK(legError("K: [5, 5, 5]", "K: [5, -5, 5]") ==
        "L.yaml:2: key 'controller.K': expected a symmetric positive definite gain (3 positive "
        "numbers or a 3x3 matrix), found a matrix with smallest eigenvalue -5");
  CHECK(legError("K: [5, 5, 5]", "K: [[5, 1, 0], [0, 5, 0], [0, 0, 5]]")
            .find("found a non-symmetric matrix") != std::string::npos);
  CHECK(legError("K: [5, 5, 5]", "K: [5, 5]") ==
        "L.yaml:2: key 'controller.K': expected 3 numbers (a diagonal gain) or a 3x3 matrix, "
        "found [5, 5]");
  CHECK(legError("dt: 0.001", "dt: 0.001, integrator: midpoint") ==
        "L.yaml:2: key 'controller.integrator': expected one of rk4, euler, found 'midpoint'");
  CHECK(legError("duration: 3.0", "duration: 0.0001") ==
        "L.yaml:2: key 'controller.duration': expected a duration >= controller.dt = 0.001, "
        "found 0.0001");
  CHECK(legError("dt: 0.001", "dt: 0.001, damping: {sigma: 1}")
            .find("key 'controller.damping.sigma'") != std::string::npos);
}

TEST_CASE("a full 3x3 SPD K and the optional controller keys are read") {
  const std::string text = replaced(kLeg, "K: [5, 5, 5]",
                                    "K: [[5, 1, 0], [1, 5, 0], [0, 0, 5]], integrator: euler, "
                                    "max_joint_speed: 2.5, damping: {lambda_max: 0.01}");
  const io::LegConfig c = io::parseLegConfig(text, "L.yaml");
  CHECK(c.controller.K(0, 1) == 1.0);
  CHECK(c.controller.integrator == Integrator::kEuler);
  CHECK(c.controller.max_joint_speed_rad_s == 2.5);
  CHECK(c.controller.damping.lambda_max_m == 0.01);
  CHECK(c.controller.damping.sigma_threshold_m == DampingParams{}.sigma_threshold_m);
}

TEST_CASE("a planner file is the scenario's planner section alone: read as in a scenario, written back exactly") {
  const io::PlannerConfig c = io::parsePlannerConfig(
      "planner: {eta: 0.02, zeta: 3.5, q_star: 0.7, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, "
      "max_iterations: 20000, goal_tolerance: 0.01, max_step: 0.05}\n",
      "P.yaml");
  CHECK(c.field.eta == 0.02);
  CHECK(c.field.q_star_m == 0.7);
  CHECK(c.planner.max_iterations == 20000);
  const io::PlannerConfig back = io::parsePlannerConfig(io::toYaml(c), "back.yaml");
  CHECK(back.field.zeta == c.field.zeta);
  CHECK(back.planner.max_step_m == c.planner.max_step_m);
  // The same section in a scenario file reads to the same values.
  const Scenario s = io::parseScenario(replaced(kScenario, "planner: {eta: 0.1, zeta: 1.0, q_star: 1.5",
                                                "planner: {eta: 0.02, zeta: 3.5, q_star: 0.7"),
                                       "S.yaml");
  CHECK(s.field.eta == c.field.eta);
  const std::string section = io::toYaml(io::PlannerConfig{s.field, s.planner});
  CHECK(io::toYaml(s).find(section) != std::string::npos);  // one writer for both

  CHECK_THROWS_WITH_AS(io::parsePlannerConfig(kScenario, "S.yaml"), doctest::Contains("unknown key 'start'"),
                       InputError);
  CHECK_THROWS_WITH_AS(io::parsePlannerConfig("planner: {eta: -1}\n", "P.yaml"),
                       doctest::Contains("P.yaml:1: key 'planner.eta'"), InputError);
}
