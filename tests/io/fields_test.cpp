// The field descriptions (quadtrack/common/fields.hpp) and what io generates
// from them: one list per struct gives validation, equality, the reader, the
// writer, the schema and the key table.

#include <doctest/doctest.h>

#include <yaml-cpp/yaml.h>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/fields_yaml.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/input_formats.hpp"

using namespace quadtrack;

namespace {

std::string validationError(const PlannerParams& p) {
  try {
    validate(p);
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("validation messages come from the description and name the YAML path") {
  PlannerParams p;
  p.escape.max_escapes = 10001;
  CHECK(validationError(p) ==
        "key 'planner.escape.max_escapes': expected an integer in [0, 10000], found 10001");
  p = PlannerParams{};
  p.escape.stall_progress = 1.0;
  CHECK(validationError(p) ==
        "key 'planner.escape.stall_progress': expected a fraction in (0, 1), found 1");
  p = PlannerParams{};
  p.navigation.kappa = 0.5;
  CHECK(validationError(p) ==
        "key 'planner.navigation.kappa': expected 0 (automatic) or a value in [1, 1000], found 0.5");
  p = PlannerParams{};
  p.navigation.grid_cell_m = 2.0;
  CHECK(validationError(p) ==
        "key 'planner.navigation.grid_cell': expected a cell in [0.005, 1] m, found 2");
  p = PlannerParams{};
  p.alpha = -1.0;
  CHECK(validationError(p) == "key 'planner.alpha': expected a finite number > 0, found -1");
  p = PlannerParams{};
  p.escape.walk_clearance_m = std::nan("");
  CHECK(validationError(p) ==
        "key 'planner.escape.walk_clearance': expected a finite number >= 0, found NaN");
  CHECK(validationError(PlannerParams{}).empty());
}

TEST_CASE("equality reports the first differing field by its YAML path") {
  Scenario a, b;
  CHECK(fields::equal(a, b));
  b.planner.navigation.margin_m = 2.0;
  const auto d = fields::firstDifference(a, b, "");
  REQUIRE(d.has_value());
  CHECK(d->key == "planner.navigation.margin");
  CHECK(d->mine == "1");
  CHECK(d->theirs == "2");
  b = a;
  b.obstacles.push_back(CircleObstacle{});
  CHECK(fields::firstDifference(a, b, "")->key == "obstacles");
  a.obstacles.push_back(CircleObstacle{});
  b.obstacles[0].radius_m = 0.5;
  CHECK(fields::firstDifference(a, b, "")->key == "obstacles[0].radius");
  b = a;
  b.field.repulsion = Repulsion::kGeCui;
  CHECK(fields::firstDifference(a, b, "")->mine == "firas");
  CHECK(fields::firstDifference(a, b, "")->theirs == "ge_cui");
}

TEST_CASE("a member's key and an enum's names come from their one table") {
  CHECK(std::string(fields::keyOf(&PlannerParams::goal_tolerance_m)) == "goal_tolerance");
  CHECK(std::string(fields::keyOf(&EscapeParams::walk_clearance_m)) == "walk_clearance");
  CHECK(fields::parseName<PlannerMethod>("navigation") == PlannerMethod::kNavigation);
  CHECK_FALSE(fields::parseName<PlannerMethod>("rrt").has_value());
  CHECK(fields::joinNames<Repulsion>() == "firas, ge_cui");
  CHECK(std::string(statusName(PlanStatus::kMaxIterations)) == "max_iterations");
}

TEST_CASE("every field written is read back to the same struct") {
  Scenario s;
  s.obstacles = {CircleObstacle{Eigen::Vector2d(1.0, 3.0), 0.25, Eigen::Vector2d(0.1, 0.0)},
                 CircleObstacle{Eigen::Vector2d(4.0, 4.0), 0.0, Eigen::Vector2d::Zero()}};
  s.field.eta = 0.1 / 3.0;
  s.field.repulsion = Repulsion::kGeCui;
  s.planner.method = PlannerMethod::kEscape;
  s.planner.escape.seed = 12345678901234ull;
  s.planner.navigation.grid_cell_m = 0.05;
  const Scenario back = io::parseScenario(io::toYaml(s), "back.yaml");
  const auto d = fields::firstDifference(back, s, "");
  CHECK_MESSAGE(!d.has_value(), (d ? d->key : std::string()));
  // Defaults of optional fields are not written: the gradient planner's file
  // reads as it always did.
  const std::string plain = io::toYaml(Scenario{});
  CHECK(plain.find("method") == std::string::npos);
  CHECK(plain.find("escape") == std::string::npos);
  CHECK(plain.find("velocity") == std::string::npos);
}

TEST_CASE("the reader checks each value's domain with the file's text quoted") {
  const auto error = [](const std::string& escape) {
    try {
      io::parsePlannerConfig(
          "planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, "
          "epsilon: 1.0e-3, max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05, "
          "escape: {" + escape + "}}\n",
          "P.yaml");
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error("max_escapes: 20000") ==
        "P.yaml:1: key 'planner.escape.max_escapes': expected an integer in [0, 10000], found "
        "'20000'");
  CHECK(error("seed: -3") ==
        "P.yaml:1: key 'planner.escape.seed': expected an integer >= 0, found '-3'");
  CHECK(error("walk_clearance: -1") ==
        "P.yaml:1: key 'planner.escape.walk_clearance': expected a number >= 0, found '-1'");
  CHECK(error("jump: 1") ==
        "P.yaml:1: key 'planner.escape.jump': expected one of the keys {max_escapes, "
        "stall_window, stall_progress, walk_steps, walk_clearance, seed, max_doublings}, found "
        "unknown key "
        "'jump'");
}

TEST_CASE("the generated schema holds each field's type, bounds, unit and doc") {
  const nlohmann::ordered_json s = io::schemaOf(fields::describeTree<io::PlannerConfig>());
  const nlohmann::ordered_json& planner = s["properties"]["planner"];
  CHECK(planner["additionalProperties"] == false);
  CHECK(planner["properties"]["eta"]["exclusiveMinimum"] == 0);
  CHECK(planner["properties"]["max_iterations"]["type"] == "integer");
  CHECK(planner["properties"]["max_iterations"]["maximum"] == 10000000);
  CHECK(planner["properties"]["method"]["enum"] ==
        nlohmann::ordered_json::array({"gradient", "escape", "navigation"}));
  CHECK(planner["properties"]["escape"]["properties"]["stall_progress"]["exclusiveMaximum"] == 1);
  CHECK(planner["properties"]["q_star"]["description"].get<std::string>().find("[m]") !=
        std::string::npos);
  const auto& required = planner["required"];
  CHECK(std::find(required.begin(), required.end(), "eta") != required.end());
  CHECK(std::find(required.begin(), required.end(), "method") == required.end());
}

TEST_CASE("a field added in one line is read, written, validated and in the schema") {
  // EscapeParams::max_doublings: its description line is all that names it.
  PlannerParams p;
  p.escape.max_doublings = 21;
  CHECK(validationError(p) ==
        "key 'planner.escape.max_doublings': expected an integer in [0, 20], found 21");
  Scenario s;
  s.planner.escape.max_doublings = 3;
  CHECK(io::parseScenario(io::toYaml(s), "back.yaml").planner.escape.max_doublings == 3);
  const nlohmann::ordered_json schema = io::schemaOf(fields::describeTree<Scenario>());
  CHECK(schema["properties"]["planner"]["properties"]["escape"]["properties"]["max_doublings"]
              ["maximum"] == 20);
}

TEST_CASE("leg limits are pairs of two vectors: read, validated by pair, written back") {
  io::LegConfig c;
  c.leg.q_min_rad(2) = -3.0;
  c.controller.K(0, 1) = c.controller.K(1, 0) = 1.0;
  c.controller.max_joint_speed_rad_s = 2.5;
  const io::LegConfig back = io::parseLegConfig(io::toYaml(c), "back.yaml");
  const auto d = fields::firstDifference(back, c, "");
  CHECK_MESSAGE(!d.has_value(), (d ? d->key : std::string()));
  LegParams leg;
  leg.q_min_rad(1) = -1.5;
  leg.q_max_rad(1) = -1.5;
  CHECK_THROWS_WITH_AS(validate(leg), "key 'leg.joint_limits[1]': expected [min, max] with min < max, found [-1.5, -1.5]", ParamError);
  // A robot file's controller has no duration: unknown there.
  CHECK(std::string(fields::keyOf(&ControllerParams::duration_s)) == "duration");
}

TEST_CASE("the key table lists every leaf by its YAML path") {
  const std::string table = fields::keyTable(fields::describeTree<Scenario>(), "");
  CHECK(table.find("| `planner.escape.max_escapes` | integer |  | 30 | an integer in [0, 10000] |") !=
        std::string::npos);
  CHECK(table.find("| `obstacles[i].radius` |") != std::string::npos);
  CHECK(table.find("| `steps.r` | number | m | required |") != std::string::npos);
}
