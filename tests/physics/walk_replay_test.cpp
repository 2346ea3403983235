// The support margin with the feet in contact, and a walk replayed under MuJoCo.
#include <doctest/doctest.h>

#include <cmath>

#include "physics/physics_fixtures.hpp"
#include "support/walk_plans.hpp"
#include "quadtrack/physics/walk_replay.hpp"
#include "quadtrack/physics/walking_robot.hpp"
#include "quadtrack/walk/default_robot.hpp"

using namespace quadtrack;
using namespace quadtrack::physics;

namespace {
constexpr double kWalkDistance_m = 0.06;
constexpr double kMaxSlip_m = 0.005;
// The 3 mm foot spheres roll by radius x the link's turn in each stance: 5.8 mm over 6 cm.
constexpr double kMaxDeviation_m = 0.007;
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
  CHECK(r.min_stance_normal_force_leg == std::optional<int>(0));
  CHECK(r.min_stance_normal_force_time_s == doctest::Approx(0.101));
  CHECK(r.stance_contact_loss_lead_s == doctest::Approx(0.35 - 0.101));
}

TEST_CASE("the wave gait under MuJoCo keeps every stance foot on the floor") {
  const PhysicsRobot robot = test::paperPhysicsRobot();
  const PhysicsReport r = simulateWalk(robot, test::straightWaveGait(robot, kWalkDistance_m)).report;
  CHECK(r.stance_contact_losses == 0);
  CHECK(r.stance_contact_loss_time_s == 0.0);
  CHECK(r.stance_contact_loss_lead_s == 0.0);
  CHECK(r.min_stance_normal_force_leg.has_value());
}

namespace {

// Crab steps of r from the origin, turning by `turn_rad` per step from beta0.
WalkPlan arcPlan(int n, double r, double beta0, double turn_rad) {
  WalkPlan plan;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int k = 0; k < n; ++k) {
    const double beta = beta0 + k * turn_rad;
    const Eigen::Vector2d q = p + stepDisplacement(r, beta);
    plan.steps.push_back(CrabStep{r, beta, p, q});
    p = q;
  }
  plan.goal_W = p;
  return plan;
}

// The criteria for a walk under physics (docs/commands/physics.md).
constexpr double kMinContactMargin_m = 0.015;
constexpr double kMaxMeanSlip_m = 0.002;
constexpr double kUnloadingWindow_s = 0.06;

// The schedule walked under MuJoCo by robot d: no fall, no stance foot off the
// floor, the contact margin and mean slip within the criteria, the servos'
// torque within its limit. Returns the report for the caller's own checks.
PhysicsReport walksUnderMujoco(const RobotDescription& d, const GaitSchedule& schedule) {
  const PhysicsReport r = simulateWalkPhysics(d, schedule, PhysicsParams{}).report;
  CHECK(!r.fell);
  CHECK(r.stance_contact_losses == 0);
  CHECK(r.min_contact_margin_m >= kMinContactMargin_m);
  CHECK(r.mean_foot_slip_m <= kMaxMeanSlip_m);
  CHECK(r.max_joint_torque_N_m <= d.robot.servos.max_torque_N_m.maxCoeff() + 1e-9);
  return r;
}

}  // namespace

TEST_CASE("the default robot walks under MuJoCo, straight and through a turn: no fall, no stance foot off the floor, margin >= 1.5 cm, mean slip <= 2 mm") {
  const RobotDescription d = defaultRobot();
  for (const WalkPlan& plan : {arcPlan(12, 0.02, M_PI / 4, 0.0), arcPlan(12, 0.02, 0.0, M_PI / 24)}) {
    const WalkResult kinematic = quadtrack::simulateWalk(d, plan);
    REQUIRE(kinematic.status == WalkStatus::kCompleted);
    const PhysicsReport r = walksUnderMujoco(d, kinematic.schedule);
    // MuJoCo's servos within their speed limit too, a little above: tracking.
    CHECK(r.max_joint_speed_rad_s <= 1.2 * d.robot.servos.max_speed_rad_s.maxCoeff());
  }
}

TEST_CASE("through a sharp turn, with the leg order re-chosen, the default robot walks under MuJoCo: no fall, no stance foot off the floor, margin >= 1.5 cm, mean slip <= 2 mm") {
  const RobotDescription d = defaultRobot();
  // 90 degrees, north then east and east then north.
  for (const WalkPlan& plan : {test::turnPlan(8, 0.0, 8, M_PI / 2), test::turnPlan(8, M_PI / 2, 8, 0.0)}) {
    const WalkResult kinematic = quadtrack::simulateWalk(d, plan);
    REQUIRE(kinematic.status == WalkStatus::kCompleted);
    REQUIRE(kinematic.schedule.order_changes.size() == 1);  // the order is re-chosen
    CHECK(kinematic.stable);
    const PhysicsReport r = walksUnderMujoco(d, kinematic.schedule);
    MESSAGE("turn under MuJoCo: contact margin min " << r.min_contact_margin_m << " m, slip mean "
                                                     << r.mean_foot_slip_m << " m, max "
                                                     << r.max_foot_slip_m << " m");
  }
}

TEST_CASE("the kinematic check and MuJoCo agree on which gaits the servos can walk: just within them MuJoCo follows, just beyond both refuse") {
  RobotDescription d = defaultRobot();
  const WalkPlan plan = straightWalkPlan(6, 0.02, M_PI / 4);
  const double t_min = quadtrack::simulateWalk(d, plan).servo_demand.min_cycle_time_s;
  // 2 % slower than the shortest cycle the servos allow: walked, and MuJoCo's
  // servos (limited by the same numbers) follow it.
  d.gait.cycle_time_s = 1.02 * t_min;
  const WalkResult within = quadtrack::simulateWalk(d, plan);
  REQUIRE(within.status == WalkStatus::kCompleted);
  const PhysicsReport r = simulateWalkPhysics(d, within.schedule, PhysicsParams{}).report;
  CHECK(!r.fell);
  // A stance foot may leave the floor only in the unloading window before
  // its lift-off (docs/commands/physics.md).
  CHECK(r.stance_contact_loss_lead_s <= kUnloadingWindow_s);
  CHECK(r.min_contact_margin_m >= kMinContactMargin_m);
  CHECK(r.max_joint_torque_N_m <= d.robot.servos.max_torque_N_m.maxCoeff() + 1e-9);
  MESSAGE("at " << d.gait.cycle_time_s << " s (servos allow " << t_min << " s): stance losses "
                << r.stance_contact_losses << " (lead " << r.stance_contact_loss_lead_s
                << " s), slip mean " << r.mean_foot_slip_m << " m, joint speed "
                << r.max_joint_speed_rad_s << " rad/s");
  // 2 % faster: refused before anything is walked, kinematically or under MuJoCo.
  d.gait.cycle_time_s = 0.98 * t_min;
  const WalkResult beyond = quadtrack::simulateWalk(d, plan);
  CHECK(beyond.status == WalkStatus::kBeyondServos);
  REQUIRE(beyond.beyond_servos);
  CHECK(beyond.beyond_servos->key == "gait.cycle_time");
}

namespace {

// The mean slip per stance of a schedule walked under MuJoCo with the body
// turned by yaw_rad in the world (the same joint commands: the same walk in
// the body's frame, only the floor's axes turned under it).
double meanSlipTurned(const RobotDescription& d, const GaitSchedule& schedule,
                      const PhysicsParams& physics, double yaw_rad) {
  const PhysicsRobot robot = physicsRobot(d, physics);
  Walker walker(d, schedule, WalkOptions{});
  const Eigen::Vector2d start = walker.sample().p_WB.head<2>();
  const PhysicsReport r =
      simulateWalk(robot, walkerSource(walker), d.controller.dt_s, start, yaw_rad).report;
  REQUIRE(!r.fell);
  return r.mean_foot_slip_m;
}

}  // namespace

TEST_CASE("with the elliptic friction cone a walk slips the same whichever way the body faces, with MuJoCo's pyramid it does not") {
  // A gait whose stances ask much of the friction: the stride-tuned one of
  // docs/commands/tune.md ("The stride"), 4 crab steps straight ahead.
  RobotDescription d = defaultRobot();
  d.gait.cycle_time_s = 2.513;
  d.gait.duty_factor = 0.841;
  d.gait.swing_height_m = 0.0127;
  d.gait.body_height_m = 0.0693;
  d.gait.sway_slack_m = 0.00858;
  d.gait.sway_spread = 0.526;
  const WalkResult kinematic = quadtrack::simulateWalk(d, arcPlan(4, 0.0438, 0.0, 0.0));
  REQUIRE(kinematic.status == WalkStatus::kCompleted);
  PhysicsParams pyramid, ellipse;
  ellipse.friction_cone = FrictionCone::kElliptic;
  // Turned by 45 degrees, the square pyramid's diagonals lie where its axes were.
  const double axes_pyr = meanSlipTurned(d, kinematic.schedule, pyramid, 0.0);
  const double diag_pyr = meanSlipTurned(d, kinematic.schedule, pyramid, M_PI / 4);
  const double axes_ell = meanSlipTurned(d, kinematic.schedule, ellipse, 0.0);
  const double diag_ell = meanSlipTurned(d, kinematic.schedule, ellipse, M_PI / 4);
  MESSAGE("mean slip per stance: pyramid " << axes_pyr << " m (axes) " << diag_pyr
                                           << " m (diagonals), ellipse " << axes_ell << " m, "
                                           << diag_ell << " m");
  CHECK(std::abs(diag_ell - axes_ell) < 0.01 * axes_ell);
  CHECK(diag_pyr > 1.2 * axes_pyr);
}
