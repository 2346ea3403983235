// The MJCF generator: the model MuJoCo loads from it has the robot file's
// masses, inertia, joint limits, friction and actuators, and its kinematics
// are the DH legs' (eq. 9).
#include <doctest/doctest.h>
#include <fcntl.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "physics/physics_fixtures.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/physics/model.hpp"
#include "quadtrack/physics/offscreen.hpp"
#include "quadtrack/physics/walk_replay.hpp"
#include "quadtrack/physics/simulation.hpp"

using namespace quadtrack;
using namespace quadtrack::physics;

namespace {
constexpr double kTight = 1e-9;
constexpr double kGravity_m_s2 = 9.81;
}  // namespace

TEST_CASE("the loaded model has the robot file's masses, inertia, limits, friction and actuators") {
  PhysicsRobot robot = test::paperPhysicsRobot();
  robot.body.mass_kg = 1.3;
  robot.physics.link_mass_kg = Eigen::Vector3d(0.011, 0.022, 0.033);
  robot.physics.friction = 0.7;
  robot.legs[2].leg.q_min_rad(1) = -1.2;
  robot.legs[2].leg.q_max_rad(1) = 1.4;
  const Simulation sim(robot);
  CHECK(sim.bodyMass("torso") == doctest::Approx(1.3).epsilon(kTight));
  const Eigen::Vector3d I = boxInertia(1.3, robot.body.size_m);
  // MuJoCo keeps principal moments, maybe reordered.
  CHECK(sim.bodyInertia("torso").sum() == doctest::Approx(I.sum()).epsilon(1e-6));
  for (const PhysicsLeg& leg : robot.legs) {
    for (int k = 0; k < 3; ++k) {
      const std::string n = std::to_string(k + 1);
      // link k's own geom plus, on the last link, the foot sphere
      const double foot = k == 2 ? robot.physics.foot_mass_kg : 0.0;
      CHECK(sim.bodyMass(leg.name + "_link" + n) ==
            doctest::Approx(robot.physics.link_mass_kg(k) + foot).epsilon(1e-9));
      CHECK(sim.jointLimited(leg.name + "_q" + n));
      const Eigen::Vector2d range = sim.jointRange(leg.name + "_q" + n);
      CHECK(range(0) == doctest::Approx(leg.leg.q_min_rad(k)).epsilon(kTight));
      CHECK(range(1) == doctest::Approx(leg.leg.q_max_rad(k)).epsilon(kTight));
    }
    CHECK(sim.geomFriction(leg.name + "_foot") == doctest::Approx(0.7));
  }
  CHECK(sim.jointRange("rear_left_q2")(0) == doctest::Approx(-1.2));
  CHECK(sim.actuatorCount() == 12);  // one servo per joint
}

TEST_CASE("each joint's servo gives at most its max_torque and follows at most its max_speed") {
  PhysicsRobot robot = test::paperPhysicsRobot();
  robot.servos.max_torque_N_m = Eigen::Vector3d(0.3, 0.4, 0.5);
  Simulation sim(robot);
  const std::vector<Eigen::Vector3d> home(4, robot.legs[0].leg.home_rad);
  // A set point 1 rad away asks kp = 20 N m: each joint gives its limit.
  std::vector<Eigen::Vector3d> far = home;
  for (Eigen::Vector3d& q : far) q += Eigen::Vector3d::Constant(1.0);
  sim.command(far, std::vector<Eigen::Vector3d>(4, Eigen::Vector3d::Zero()));
  sim.advanceTo(sim.time() + sim.timestep());
  for (const Eigen::Vector3d& tau : sim.state().tau_N_m)
    for (int k = 0; k < 3; ++k) CHECK(std::abs(tau(k)) == doctest::Approx(robot.servos.max_torque_N_m(k)));
  // A speed set point of 100 rad/s is held at max_speed: tau = kv max_speed at rest.
  robot.physics.kv_N_m_s_rad = 0.01;
  Simulation slow(robot);
  slow.command(home, std::vector<Eigen::Vector3d>(4, Eigen::Vector3d::Constant(100.0)));
  slow.advanceTo(slow.time() + slow.timestep());
  const double expected = 0.01 * robot.servos.max_speed_rad_s(0);
  CHECK(std::abs(slow.state().tau_N_m[0](0)) == doctest::Approx(expected).epsilon(0.05));
}

TEST_CASE("the simulated feet are where eq. (9) puts them, for any joint readings") {
  PhysicsRobot robot = test::paperPhysicsRobot();
  robot.legs[1].leg.theta_offset_rad = Eigen::Vector3d(0.05, -0.1, 0.2);
  Simulation sim(robot);
  const std::vector<Eigen::Vector3d> qs = {Eigen::Vector3d(0.3, 0.5, -2.0), Eigen::Vector3d(-0.4, 1.0, -1.0),
                                           Eigen::Vector3d(0.0, 0.7854, -2.3562),
                                           Eigen::Vector3d(1.2, -0.3, 0.4)};
  const double yaw = 0.6;
  sim.reset(Eigen::Vector2d(1.0, -2.0), yaw, qs);
  const SimState s = sim.state();
  const Eigen::Matrix3d R_WB = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(s.q_rad[i].isApprox(qs[i], 1e-12));
    const Eigen::Vector3d expected = s.p_WB_m + R_WB * footInBody(robot.legs[i], qs[i]);
    CHECK((s.foot_W_m[i] - expected).norm() < 1e-9);
  }
  // placed so that the lowest foot just touches the floor
  double lowest = 1.0;
  for (const auto& f : s.foot_W_m) lowest = std::min(lowest, f.z());
  CHECK(lowest == doctest::Approx(robot.physics.foot_radius_m).epsilon(1e-9));
}

TEST_CASE("the robot stands at home on its four feet, the floor carrying its weight") {
  const PhysicsRobot robot = test::paperPhysicsRobot();
  Simulation sim(robot);
  sim.advanceTo(1.0);
  const SimState s = sim.state();
  double total = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(s.in_contact[i]);
    total += s.normal_force_N[i];
  }
  CHECK(total == doctest::Approx(totalMass(robot) * kGravity_m_s2).epsilon(0.01));
  CHECK(std::abs(s.roll_rad()) < 1e-3);
  CHECK(std::abs(s.pitch_rad()) < 1e-3);
  CHECK(!hasFallen(robot, s.p_WB_m.z(), s.roll_rad(), s.pitch_rad()));
  // servo compliance: the body sags a little under its weight, not more than 5 mm
  CHECK(s.p_WB_m.z() > robot.body.standing_height_m - 0.005);
}

TEST_CASE("servos too weak for the weight let the body drop: the fall test sees it") {
  PhysicsRobot robot = test::paperPhysicsRobot();
  robot.physics.kp_N_m_rad = 0.02;
  robot.physics.kv_N_m_s_rad = 0.002;
  Simulation sim(robot);
  sim.advanceTo(2.0);
  const SimState s = sim.state();
  // The feet hold the floor (noslip), so the legs fold under the body, which
  // comes to rest on them at about 0.56 of its standing height.
  const double h = robot.body.standing_height_m;
  CHECK(s.p_WB_m.z() < 0.6 * h);
  // The fall test: below half the standing height, or tilted beyond 30 degrees.
  CHECK(hasFallen(robot, 0.49 * h, 0.0, 0.0));
  CHECK_FALSE(hasFallen(robot, 0.51 * h, 0.0, 0.0));
  CHECK(hasFallen(robot, h, 0.0, 0.6));
}

TEST_CASE("the MJCF generator refuses non-positive gains, masses and friction naming the key") {
  PhysicsRobot robot = test::paperPhysicsRobot();
  robot.physics.kp_N_m_rad = 0.0;
  CHECK_THROWS_WITH_AS(mjcfModel(robot), doctest::Contains("physics.kp"), ParamError);
  robot = test::paperPhysicsRobot();
  robot.physics.kv_N_m_s_rad = -1.0;
  CHECK_THROWS_WITH_AS(mjcfModel(robot), doctest::Contains("physics.kv"), ParamError);
  robot = test::paperPhysicsRobot();
  robot.physics.link_mass_kg(1) = 0.0;
  CHECK_THROWS_WITH_AS(mjcfModel(robot), doctest::Contains("physics.link_masses[1]"), ParamError);
  robot = test::paperPhysicsRobot();
  robot.physics.friction = NAN;
  CHECK_THROWS_WITH_AS(mjcfModel(robot), doctest::Contains("physics.friction"), ParamError);
  robot = test::paperPhysicsRobot();
  robot.body.mass_kg = -1.0;
  CHECK_THROWS_WITH_AS(mjcfModel(robot), doctest::Contains("body.mass"), ParamError);
}

TEST_CASE("MuJoCo renders the robot offscreen without a display: the body's blue is in the picture") {
  const PhysicsRobot robot = test::paperPhysicsRobot();
  Simulation sim(robot);
  OffscreenRenderer renderer(robot);
  const RgbImage image = renderer.render(sim.positions());
  REQUIRE(image.rgb.size() == static_cast<std::size_t>(3 * image.width * image.height));
  // the torso (rgba .2 .4 .8) in the middle of the frame, the floor's grey at the top
  const std::size_t centre = 3 * (static_cast<std::size_t>(image.height / 2) * image.width + image.width / 2);
  CHECK(image.rgb[centre + 2] > image.rgb[centre] + 60);
  const std::size_t top = 3 * static_cast<std::size_t>(image.width / 2);
  CHECK(std::abs(int(image.rgb[top]) - int(image.rgb[top + 2])) < 30);
  MESSAGE(renderer.description());
}

TEST_CASE("hip names are data in the MJCF: markup is escaped, a control character is refused naming the key") {
  PhysicsRobot robot = test::paperPhysicsRobot();
  robot.legs[0].name = "fl\"/><body name=\"evil";
  robot.legs[1].name = "a&b<c>'d";
  // MuJoCo loads it (its parser would refuse the unescaped XML) and the
  // bodies carry the names as given.
  const Simulation sim(robot);
  CHECK(sim.mjcf().find("name=\"fl&quot;/&gt;&lt;body name=&quot;evil_link1\"") != std::string::npos);
  CHECK(sim.mjcf().find("<body name=\"evil") == std::string::npos);
  robot = test::paperPhysicsRobot();
  robot.legs[2].name = std::string("rl\nx");
  CHECK_THROWS_WITH_AS(mjcfModel(robot),
                       doctest::Contains("key 'hips[2].name': expected a name without control characters, "
                                         "found byte 0x0A at offset 2"),
                       ParamError);
}

TEST_CASE("a mass MuJoCo would diverge on is refused before the model is built, and nothing reaches stdout") {
  PhysicsRobot robot = test::paperPhysicsRobot();
  // Once MuJoCo's "Nan, Inf or huge value in QACC" flood (docs/formats.md,
  // Limits); the body's range (its field description) now refuses it first.
  robot.body.mass_kg = 1e308;
  // stdout to a file for the while (MuJoCo printed its warnings there).
  std::fflush(stdout);
  const std::string captured =
      (std::filesystem::temp_directory_path() / ("quadtrack_" + std::to_string(::getpid()) + "_stdout.txt")).string();
  const int saved = ::dup(STDOUT_FILENO);
  const int file = ::open(captured.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  REQUIRE(file >= 0);
  ::dup2(file, STDOUT_FILENO);
  bool threw = false;
  std::string what;
  try {
    Simulation sim(robot);
    sim.advanceTo(0.05);
  } catch (const std::exception& e) {
    threw = true;
    what = e.what();
  }
  std::fflush(stdout);
  ::dup2(saved, STDOUT_FILENO);
  ::close(saved);
  ::close(file);
  std::ifstream in(captured);
  const std::string printed((std::istreambuf_iterator<char>(in)), {});
  std::remove(captured.c_str());
  CHECK(threw);
  CHECK_MESSAGE(what.find("mass") != std::string::npos, what);
  CHECK_MESSAGE(printed.empty(), printed);
}
