#include <doctest/doctest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/walk/default_robot.hpp"

using namespace quadtrack;

namespace {

std::string exampleText() {
  std::ifstream in(std::string(QUADTRACK_SOURCE_DIR) + "/examples/config/robot.yaml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The example file with `from` replaced by `to`, parsed for walking: the error line, or "no error".
std::string walkError(const std::string& from, const std::string& to, bool allow_unstable = false) {
  std::string text = exampleText();
  const auto pos = text.find(from);
  REQUIRE_MESSAGE(pos != std::string::npos, from);
  text.replace(pos, from.size(), to);
  try {
    io::parseWalkingRobot(text, "R.yaml", allow_unstable);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("the example robot file is the built-in default robot") {
  const RobotDescription file = io::parseWalkingRobot(exampleText(), "robot.yaml");
  const RobotDescription d = defaultRobot();
  REQUIRE(file.robot.legs.size() == 4);
  for (int i = 0; i < 4; ++i) {
    CHECK(file.robot.legs[i].name == d.robot.legs[i].name);
    CHECK((file.robot.legs[i].p_BH_m - d.robot.legs[i].p_BH_m).norm() < 1e-15);
    CHECK(file.robot.legs[i].yaw_rad == doctest::Approx(d.robot.legs[i].yaw_rad).epsilon(1e-15));
    CHECK(file.robot.legs[i].mounting == HipMounting::kZDown);
    CHECK((homeFootInBody(file.robot.legs[i]) - homeFootInBody(d.robot.legs[i])).norm() < 1e-12);
  }
  CHECK(file.robot.body.mass_kg == d.robot.body.mass_kg);
  CHECK(file.gait.order.empty());  // auto
  CHECK(file.gait.duty_factor == d.gait.duty_factor);
  CHECK(file.gait.sway == d.gait.sway);
  CHECK(file.gait.min_margin_m == d.gait.min_margin_m);
  CHECK(file.controller.K == d.controller.K);
  CHECK(file.controller.dt_s == d.controller.dt_s);
  CHECK(file.gait.cycle_time_s == d.gait.cycle_time_s);
  CHECK((file.robot.servos.max_speed_rad_s - d.robot.servos.max_speed_rad_s).norm() < 1e-3);
  CHECK((file.robot.servos.max_torque_N_m - d.robot.servos.max_torque_N_m).norm() < 1e-3);
  // reach --robot reads the same file.
  CHECK(io::parseRobotConfig(exampleText(), "robot.yaml").legs.size() == 4);
}

TEST_CASE("the default robot stands with its feet on one floor 5.76 cm below the hips") {
  const RobotDescription d = defaultRobot();
  const double h = 0.1 - 0.06 * std::sin(M_PI / 4);  // eq. (9) at home, mounted z_down
  CHECK(standingBodyHeight(d.robot) == doctest::Approx(h).epsilon(1e-12));
  for (const RobotLeg& leg : d.robot.legs) {
    const Eigen::Vector3d foot = homeFootInBody(leg);
    CHECK(foot.z() == doctest::Approx(-h).epsilon(1e-12));
    // Diagonally outward: 6.24 cm from the hip along the hip's yaw.
    const Eigen::Vector2d out = (foot - leg.p_BH_m).head<2>();
    CHECK(out.norm() == doctest::Approx(0.02 + 0.06 * std::cos(M_PI / 4)));
    CHECK(std::atan2(out.y(), out.x()) == doctest::Approx(leg.yaw_rad));
  }
  // z_up (eq. 9 as printed) puts the feet above the hips.
  RobotDescription up = d;
  for (RobotLeg& leg : up.robot.legs) leg.mounting = HipMounting::kZUp;
  CHECK_THROWS_WITH_AS(validate(up), doctest::Contains("above the hip (try mounting: z_down)"),
                       ParamError);
}

TEST_CASE("bad walking robot files are one line naming file, line, key, expectation and finding") {
  CHECK(walkError("duty_factor: 0.86", "duty_factor: 0.5") ==
        "R.yaml:24: key 'gait.duty_factor': expected a duty factor >= 0.75 (below it two feet are "
        "in the air at once: a statically unstable crab gait; --allow-unstable walks it for "
        "analysis), found 0.5");
  CHECK(walkError("duty_factor: 0.86", "duty_factor: 0.5", true).find("key 'gait.sway'") !=
        std::string::npos);
  CHECK(walkError("swing_height: 0.02", "swing_height: 0").find(
            "key 'gait.swing_height': expected a height in (0, 1] m, found '0'") != std::string::npos);
  CHECK(walkError("swing_height: 0.02", "swing_height: 0.5")
            .find("key 'gait.swing_height': expected a swing apex every leg reaches") !=
        std::string::npos);
  CHECK(walkError("mass: 1.5", "mass: -1").find("key 'body.mass': expected a mass in [0.001, 10000] kg") !=
        std::string::npos);
  CHECK(walkError("cycle_time: 2.2", "cycle_time: 0").find("key 'gait.cycle_time'") !=
        std::string::npos);
  CHECK(walkError("order: auto", "order: [front_left, rear_left, front_right, nose]")
            .find("key 'gait.order': expected hip names") != std::string::npos);
  CHECK(walkError("order: auto", "order: sometimes").find("key 'gait.order'") != std::string::npos);
  CHECK(walkError("sway: true", "sway: 1").find("expected true or false") != std::string::npos);
  // Overlapping hips, a foot off the floor plane, a hip mounted the wrong way up.
  CHECK(walkError("position: [0.10, -0.10, 0.0]", "position: [0.10, 0.10, 0.0]")
            .find("expected hips at least 0.001 m apart") != std::string::npos);
  CHECK(walkError("position: [-0.10, 0.10, 0.0]", "position: [-0.10, 0.10, 0.01]")
            .find("expected home feet on one floor plane") != std::string::npos);
  CHECK(walkError("yaw: 2.356194490192345,   mounting: z_down", "yaw: 2.356194490192345")
            .find("key 'hips[2].mounting': expected a mounting and leg.home that put the foot "
                  "below the hip") != std::string::npos);
  CHECK(walkError("standing_height: 0.05757359312880714", "standing_height: 0.07")
            .find("key 'body.standing_height'") != std::string::npos);
  CHECK(walkError("mounting: z_down}", "mounting: sideways}").find("one of z_up, z_down") !=
        std::string::npos);
  // A gait that needs four legs on a robot of three.
  const std::string line = "  - {name: rear_right,  position: [-0.10, -0.10, 0.0], yaw: -2.356194490192345,  mounting: z_down}\n";
  CHECK(walkError(line, "").find("key 'hips': expected four hips") != std::string::npos);
  // Every walk section is required; reach --robot needs none of them.
  CHECK(walkError("controller: {K: [5.0, 5.0, 5.0], dt: 0.001, integrator: rk4}", "")
            .find("controller") != std::string::npos);
}

TEST_CASE("the servos section: one number for the three joints or three, each > 0, the controller has no rate limit of its own") {
  std::string text = exampleText();
  text.replace(text.find("max_speed: 6.16"), 15, "max_speed: [7, 6, 5]");
  const RobotDescription d = io::parseWalkingRobot(text, "R.yaml");
  CHECK(d.robot.servos.max_speed_rad_s == Eigen::Vector3d(7, 6, 5));
  CHECK(d.robot.servos.max_torque_N_m == Eigen::Vector3d::Constant(0.922));
  CHECK(walkError("max_torque: 0.922", "max_torque: 0").find("key 'servos.max_torque'") !=
        std::string::npos);
  CHECK(walkError("max_speed: 6.16", "max_speed: [6, 6]").find("servos.max_speed") !=
        std::string::npos);
  CHECK(walkError("max_speed: 6.16", "max_speed: [6, -1, 6]").find("servos.max_speed[1]") !=
        std::string::npos);
  CHECK(walkError("dt: 0.001,", "dt: 0.001, max_joint_speed: 3,")
            .find("key 'controller.max_joint_speed': expected no rate limit of its own") !=
        std::string::npos);
}

TEST_CASE("hostile robot-file values are refused before any work, naming the key and never a NaN") {
  // Each: the example's text, its replacement, the key the one-line error names.
  struct Case {
    const char* from;
    const char* to;
    const char* key;
  };
  const Case cases[] = {
      {"mass: 1.5", "mass: 1e308", "body.mass"},       // MuJoCo's accelerations overflow
      {"mass: 1.5", "mass: 1e-300", "body.mass"},      // below MuJoCo's mjMINVAL
      {"size: [0.26, 0.26, 0.04]", "size: [0.26, 1e-300, 0.04]", "body.size[1]"},
      {"cycle_time: 2.2", "cycle_time: 1e9", "gait.cycle_time"},
      {"dt: 0.001", "dt: 1e-9", "controller.dt"},
      {"position: [0.10, 0.10, 0.0]", "position: [1e300, 0.10, 0.0]", "hips[0].position[0]"},
      {"com: [0.0, 0.0, 0.0]", "com: [0.0, -1e300, 0.0]", "body.com[1]"},
      {"swing_height: 0.02", "swing_height: 1e300", "gait.swing_height"},
      {"min_margin: 0.02", "min_margin: 1e300", "gait.min_margin"},
      {"max_speed: 6.16", "max_speed: 1e300", "servos.max_speed"},
      {"max_torque: 0.922", "max_torque: [1, 1e300, 1]", "servos.max_torque[1]"},
  };
  for (const Case& c : cases) {
    const std::string error = walkError(c.from, c.to);
    CAPTURE(error);
    CHECK(error.find("key '" + std::string(c.key) + "': expected") != std::string::npos);
    CHECK(error.find("nan") == std::string::npos);
  }
  // 20 000 hips: refused by their count, before any is read.
  std::string text = exampleText();
  std::string hips;
  for (int i = 0; i < 20000; ++i)
    hips += "  - {name: h" + std::to_string(i) + ", position: [0, 0, 0], yaw: 0}\n";
  text.insert(text.find("body:"), hips);
  try {
    io::parseRobotConfig(text, "R.yaml");
    FAIL("20 000 hips were read");
  } catch (const io::InputError& e) {
    CHECK(std::string(e.what()).find("key 'hips': expected a hip count in [1, 64], found 20004") !=
          std::string::npos);
  }
}

TEST_CASE("a walking robot written by its field descriptions reads back to the same robot") {
  const RobotDescription d = io::parseWalkingRobot(exampleText(), "robot.yaml");
  const std::string text = io::toYaml(d);
  const RobotDescription back = io::parseWalkingRobot(text, "written.yaml");
  const auto difference = fields::firstDifference(d, back, "");
  CHECK_MESSAGE(!difference, (difference ? difference->key : std::string()));
  CHECK(text.find("order: auto") != std::string::npos);
  CHECK(text.find("duration") == std::string::npos);  // the robot file's controller has none
}

TEST_CASE("the gait's body height and sway keys read back as written") {
  RobotDescription d = io::parseWalkingRobot(exampleText(), "robot.yaml");
  CHECK_FALSE(d.gait.body_height_m);  // standing at home
  d.gait.body_height_m = 0.0512345678901234;
  d.gait.sway_slack_m = 0.0031;
  d.gait.sway_spread = 0.625;
  const std::string text = io::toYaml(d);
  const RobotDescription back = io::parseWalkingRobot(text, "written.yaml");
  const auto difference = fields::firstDifference(d, back, "");
  CHECK_MESSAGE(!difference, (difference ? difference->key : std::string()));
  CHECK(back.gait.body_height_m == d.gait.body_height_m);
  d.gait.sway_spread = 1.5;
  try {
    validate(d);
    FAIL("accepted");
  } catch (const ParamError& e) {
    CHECK(e.key() == "gait.sway_spread");
  }
}
