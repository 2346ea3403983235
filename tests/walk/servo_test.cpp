// What a gait asks of the servos: planned joint speeds, the quasi-static
// torques, the refusal naming the key, and the controller's rate limit.
#include <doctest/doctest.h>

#include <cmath>
#include <numeric>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "quadtrack/walk/servo.hpp"

using namespace quadtrack;

namespace {

constexpr double kForceTol_N = 1e-9;
constexpr double kScaleTol = 1e-6;  // relative: the sampling grid moves with T


// The default robot at another cycle time.
RobotDescription robotAt(double cycle_time_s) {
  RobotDescription d = defaultRobot();
  d.gait.cycle_time_s = cycle_time_s;
  return d;
}

// The reach check's sampling interval at cycle time T: the same phases of the
// gait at every T, so that the demand scales exactly.
double interval(double cycle_time_s) { return 0.005 * cycle_time_s; }

}  // namespace

TEST_CASE("stance forces hold the weight with no moment about the CoM: W/4 on a square, W/3 at a centroid") {
  const std::vector<Eigen::Vector2d> square = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
  for (double f : stanceForces(square, {0, 0}, 20.0)) CHECK(f == doctest::Approx(5.0));
  const std::vector<Eigen::Vector2d> tri = {{0, 0}, {3, 0}, {0, 3}};
  for (double f : stanceForces(tri, {1, 1}, 9.0)) CHECK(f == doctest::Approx(3.0));
  // Off centre, four feet: the weight and both moments balance.
  const Eigen::Vector2d c(0.3, -0.2);
  const std::vector<double> f = stanceForces(square, c, 20.0);
  double sum = 0, mx = 0, my = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    sum += f[i];
    mx += f[i] * (square[i].x() - c.x());
    my += f[i] * (square[i].y() - c.y());
  }
  CHECK(sum == doctest::Approx(20.0));
  CHECK(std::abs(mx) < kForceTol_N);
  CHECK(std::abs(my) < kForceTol_N);
  CHECK_THROWS_AS(stanceForces({{0, 0}, {1, 0}}, c, 1.0), std::invalid_argument);
}

TEST_CASE("planned joint speeds scale as 1/T, torques not at all, and the shortest cycle time is T times the ratio") {
  const WalkPlan plan = straightWalkPlan(6, 0.02, 0.7);
  const RobotDescription a = robotAt(2.0), b = robotAt(4.0);
  const ServoDemand da = servoDemand(a, planGait(a, plan), interval(2.0));
  const ServoDemand db = servoDemand(b, planGait(b, plan), interval(4.0));
  CHECK(da.speed.value > 0.0);
  CHECK(db.speed.value == doctest::Approx(0.5 * da.speed.value).epsilon(kScaleTol));
  CHECK(db.speed.t_s == doctest::Approx(2.0 * da.speed.t_s).epsilon(kScaleTol));
  CHECK(db.torque.value == doctest::Approx(da.torque.value).epsilon(kScaleTol));
  CHECK(db.min_cycle_time_s == doctest::Approx(da.min_cycle_time_s).epsilon(kScaleTol));
  CHECK(da.speed.ratio == doctest::Approx(da.speed.value / a.robot.servos.max_speed_rad_s(da.speed.joint)));
  // The quasi-static torque of the default robot, 1.5 kg on three 0.1 m legs:
  // below the hobby servo's 0.92 N m, above what one quarter of the weight at
  // the horizontal reach of the leg's last link would need.
  CHECK(da.torque.value < kHobbyServoTorque_N_m);
  CHECK(da.torque.value > 0.25 * 1.5 * kGravity_m_s2 * 0.02);
}

TEST_CASE("a gait faster than the servos is refused naming gait.cycle_time and the shortest one that fits") {
  const WalkPlan plan = straightWalkPlan(6, 0.02, 0.7);
  const RobotDescription fast = robotAt(0.5);
  const WalkResult refused = simulateWalk(fast, plan);
  REQUIRE(refused.status == WalkStatus::kBeyondServos);
  REQUIRE(refused.beyond_servos);
  CHECK(refused.beyond_servos->key == "gait.cycle_time");
  CHECK(refused.samples.empty());
  const double t_min = refused.servo_demand.min_cycle_time_s;
  CHECK(refused.beyond_servos->expected.find("cycle time >= ") != std::string::npos);
  CHECK(t_min > 0.5);
  // Just above it the walk goes, and its controller's commands stay within the servos.
  const RobotDescription ok = robotAt(1.02 * t_min);
  const WalkResult walked = simulateWalk(ok, plan);
  CHECK(walked.status == WalkStatus::kCompleted);
  CHECK(walked.servo_demand.speed.ratio <= 1.0);
  CHECK(walked.max_joint_speed_rad_s <= ok.robot.servos.max_speed_rad_s.minCoeff() + 1e-12);
}

TEST_CASE("servos too weak for the body are refused naming servos.max_torque") {
  RobotDescription d = robotAt(4.0);
  d.robot.servos.max_torque_N_m = Eigen::Vector3d::Constant(0.05);
  const WalkResult w = simulateWalk(d, straightWalkPlan(3, 0.02, 0.0));
  REQUIRE(w.beyond_servos);
  CHECK(w.beyond_servos->key == "servos.max_torque");
}

TEST_CASE("the controller's rate limit is the servos' max_speed: one number") {
  RobotDescription d = defaultRobot();
  d.robot.servos.max_speed_rad_s = Eigen::Vector3d(7.0, 5.0, 6.0);
  CHECK(walkController(d).max_joint_speed_rad_s == 5.0);
  const GaitSchedule s = planGait(robotAt(4.0), straightWalkPlan(2, 0.02, 0.0));
  const Walker walker(d, s);
  CHECK(walker.description().controller.max_joint_speed_rad_s == 5.0);
  d.controller.max_joint_speed_rad_s = 3.0;
  CHECK_THROWS_WITH_AS(validate(d), doctest::Contains("controller.max_joint_speed"), ParamError);
  d.robot.servos.max_speed_rad_s(1) = 0.0;
  d.controller.max_joint_speed_rad_s = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(validate(d), doctest::Contains("servos.max_speed[1]"), ParamError);
}

TEST_CASE("with the gentle start no first swing from standing is longer than a crab step, and the peak joint speed falls to the steady walk's") {
  // A long stride, where the first cycle's last swing (1 + duty / 2 steps)
  // sets the peak (docs/commands/walk.md#the-gait, "Gentle start").
  const double r = 0.044;
  const WalkPlan plan = straightWalkPlan(8, r, 0.7);
  RobotDescription plain = defaultRobot();
  plain.gait.duty_factor = 0.84;
  plain.gait.swing_height_m = 0.015;
  plain.gait.sway_spread = 0.45;
  plain.gait.sway_slack_m = 0.0086;
  RobotDescription gentle = plain;
  gentle.gait.gentle_start = true;
  const GaitSchedule sp = planGait(plain, plan), sg = planGait(gentle, plan);
  double first_plain = 0.0, first_gentle = 0.0, later_gentle = 0.0;
  for (int i = 0; i < kWalkLegs; ++i) {
    // footholds[i][0] is the standing foot; [1] ends the leg's first swing.
    first_plain = std::max(first_plain, sp.footholds[i].at(1).r_m);
    first_gentle = std::max(first_gentle, sg.footholds[i].at(1).r_m);
    for (std::size_t k = 2; k + 1 < sg.footholds[i].size(); ++k)
      later_gentle = std::max(later_gentle, sg.footholds[i][k].r_m);
  }
  CHECK(first_plain == doctest::Approx((1.0 + 0.5 * plain.gait.duty_factor) * r).epsilon(1e-6));
  CHECK(first_gentle <= r + 1e-9);
  CHECK(later_gentle == doctest::Approx(r).epsilon(1e-6));  // straight on: a crab step each
  // The body waits duty / 2 of a cycle: the walk takes at most that much longer.
  const double wait_s = 0.5 * plain.gait.duty_factor * plain.gait.cycle_time_s;
  CHECK(sg.duration_s > sp.duration_s);
  CHECK(sg.duration_s <= sp.duration_s + wait_s + 1e-9);
  const double dt = interval(plain.gait.cycle_time_s);
  const ServoDemand dp = servoDemand(plain, sp, dt), dg = servoDemand(gentle, sg, dt);
  MESSAGE("peak joint speed " << dp.speed.value << " rad/s at t = " << dp.speed.t_s
                              << " s, with the gentle start " << dg.speed.value << " rad/s at t = "
                              << dg.speed.t_s << " s");
  CHECK(dp.speed.t_s < plain.gait.cycle_time_s + 0.1);  // the first cycle's
  CHECK(dg.speed.t_s > plain.gait.cycle_time_s);  // no longer the first cycle's
  CHECK(dg.speed.value < 0.9 * dp.speed.value);
}
