// The support margin with the feet in contact, and a walk replayed under MuJoCo.
#include <doctest/doctest.h>

#include <cmath>

#include "physics/physics_fixtures.hpp"
#include "quadtrack/physics/physics_walk.hpp"

using namespace quadtrack;
using namespace quadtrack::physics;

namespace {
constexpr double kWalkDistance_m = 0.06;
constexpr double kMaxSlip_m = 0.005;
constexpr double kMaxDeviation_m = 0.005;
}  // namespace

TEST_CASE("a wave gait under MuJoCo: no fall, positive margin, each swing lands once, little slip") {
  const PhysicsRobot robot = test::paperPhysicsRobot();
  const JointPlan plan = test::straightWaveGait(robot, kWalkDistance_m);
  const PhysicsWalkResult walk = simulateWalk(robot, plan);
  const PhysicsReport& r = walk.report;
  CHECK(!r.fell);
  CHECK(r.min_contact_margin_m > 0.0);
  CHECK(r.min_stance_normal_force_N > 0.0);
  CHECK(r.max_foot_slip_m < kMaxSlip_m);
  CHECK(r.mean_foot_slip_m <= r.max_foot_slip_m);
  CHECK(r.path_deviation_m < kMaxDeviation_m);
  // four feet at the start, then every leg swings once in each of the 3 cycles
  CHECK(r.contacts == 4 + 4 * 3);
  CHECK(r.max_roll_rad < 0.05);
  CHECK(r.final_com_W_m.x() == doctest::Approx(kWalkDistance_m + robot.body.com_B_m.x()).epsilon(0.1));
  // the samples: every 10 ms and the last
  CHECK(walk.samples.back().t_s == doctest::Approx(r.simulated_time_s));
}

TEST_CASE("on a slippery floor the feet slip more, and the slip reported says so") {
  PhysicsRobot robot = test::paperPhysicsRobot();
  const JointPlan plan = test::straightWaveGait(robot, kWalkDistance_m);
  const double grip = simulateWalk(robot, plan).report.mean_foot_slip_m;
  robot.physics.friction = 0.05;
  const double slippery = simulateWalk(robot, plan).report.mean_foot_slip_m;
  CHECK(slippery > 2 * grip);
}

TEST_CASE("a stance foot off the floor is a contact loss (counted, timed, at 0 N), a swing foot off it is not") {
  const PhysicsRobot robot = test::paperPhysicsRobot();
  WalkMonitor monitor(robot);
  SimState s;
  s.p_WB_m = Eigen::Vector3d(0, 0, robot.body.standing_height_m);
  s.foot_W_m = {{0.15, 0.15, 0}, {0.15, -0.15, 0}, {-0.15, 0.15, 0}, {-0.15, -0.15, 0}};
  JointCommand cmd;
  cmd.com_W_m = Eigen::Vector3d(0, 0, robot.body.standing_height_m);
  cmd.stance = {true, true, true, false};  // leg 3 swings all along
  const double dt = 1e-3;
  for (int k = 0; k <= 400; ++k) {
    const double t = k * dt;
    cmd.stance[0] = t < 0.35;  // leg 0 lifts off at 0.35 s
    // leg 0 off the floor over (0.100, 0.105] s and (0.300, 0.312] s; leg 1 lightly loaded at 0.2 s
    const bool off0 = (t > 0.1005 && t < 0.1055) || (t > 0.3005 && t < 0.3125);
    s.in_contact = {!off0, true, true, false};
    s.normal_force_N = {off0 ? 0.0 : 5.0, std::abs(t - 0.2) < 1e-9 ? 1.5 : 5.0, 5.0, 0.0};
    monitor.observe(t, s, cmd, {});
  }
  const PhysicsReport r = monitor.finish().report;
  CHECK(r.stance_contact_losses == 2);
  CHECK(r.longest_stance_contact_loss_s == doctest::Approx(0.012));
  CHECK(r.stance_contact_loss_time_s == doctest::Approx(0.017));
  CHECK(r.min_stance_normal_force_N == 0.0);
  CHECK(r.min_stance_normal_force_leg == 0);
  CHECK(r.min_stance_normal_force_time_s == doctest::Approx(0.101));
  CHECK(r.stance_contact_loss_lead_s == doctest::Approx(0.35 - 0.101));
}

TEST_CASE("the wave gait under MuJoCo keeps every stance foot on the floor") {
  const PhysicsRobot robot = test::paperPhysicsRobot();
  const PhysicsReport r = simulateWalk(robot, test::straightWaveGait(robot, kWalkDistance_m)).report;
  CHECK(r.stance_contact_losses == 0);
  CHECK(r.stance_contact_loss_time_s == 0.0);
  CHECK(r.stance_contact_loss_lead_s == 0.0);
  CHECK(r.min_stance_normal_force_leg >= 0);
}
