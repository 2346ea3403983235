#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "quadtrack/io/config.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/leg/robot.hpp"
#include "support/test_data.hpp"

using namespace quadtrack;

using quadtrack::test::kData;

namespace {

const char* kRobot = R"(leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-1.5708, 1.5708], [-1.5708, 1.5708], [-3.1416, 3.1416]], home: [0.0, 0.7854, -2.3562]}
hips:
  - {name: left, position: [0.1, 0.1, 0.0], yaw: 1.5708}
  - {name: right, position: [0.1, -0.1, 0.0], yaw: -1.5708}
)";

std::string robotError(const std::string& from, const std::string& to) {
  std::string text = kRobot;
  const auto pos = text.find(from);
  REQUIRE_MESSAGE(pos != std::string::npos, from);
  text.replace(pos, from.size(), to);
  try {
    io::parseRobotConfig(text, "R.yaml");
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("the example robot file has four hips sharing the paper's leg") {
  const RobotParams robot = io::loadRobotConfig(kData + "/verify/robot.yaml");
  REQUIRE(robot.legs.size() == 4);
  CHECK(robot.legs[0].name == "front_left");
  CHECK(robot.legs[1].p_BH_m.y() == doctest::Approx(-0.10));
  CHECK(robot.legs[3].yaw_rad == doctest::Approx(-2.3562));
  CHECK(robot.legs[2].leg.a_m(2) == doctest::Approx(0.10));
}

TEST_CASE("a body direction seen from a hip frame turned by yaw is beta + yaw") {
  RobotLeg leg;
  leg.yaw_rad = M_PI / 2;  // hip x along body y
  // Body +y (beta = 0) is the hip's +x (beta = pi/2).
  CHECK(hipDirection(leg, 0.0) == doctest::Approx(M_PI / 2));
  leg.p_BH_m = Eigen::Vector3d(0.1, 0.2, 0.0);
  const Eigen::Vector3d p_B = hipToBody(leg, Eigen::Vector3d(1.0, 0.0, 0.5));
  CHECK((p_B - Eigen::Vector3d(0.1, 1.2, 0.5)).norm() < 1e-15);
}

TEST_CASE("bad robot files name file, line, key, expectation and what was found") {
  CHECK(robotError("name: right", "name: left") ==
        "R.yaml:4: key 'hips[1].name': expected a name used by no other hip, found 'left' again");
  CHECK(robotError("yaw: -1.5708", "yaw: .nan").find("key 'hips[1].yaw': expected a finite number") !=
        std::string::npos);
  CHECK(robotError("position: [0.1, 0.1, 0.0]", "position: [0.1, 0.1]")
            .find("key 'hips[0].position'") != std::string::npos);
  CHECK(robotError("home: [0.0, 0.7854, -2.3562]", "home: [0.0, 2.0, -2.3562]")
            .find("key 'leg.home[1]'") != std::string::npos);
  CHECK(robotError("yaw: 1.5708}", "yaw: 1.5708, tilt: 0}").find("unknown key") != std::string::npos);
  CHECK(robotError("hips:\n  - {name: left, position: [0.1, 0.1, 0.0], yaw: 1.5708}\n  - {name: right, position: [0.1, -0.1, 0.0], yaw: -1.5708}\n", "hips: []\n")
            .find("key 'hips': expected a hip count in [1, 64], found 0") != std::string::npos);
}
