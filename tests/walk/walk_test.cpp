#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "quadtrack/walk/stability.hpp"
#include "support/walk_plans.hpp"

using namespace quadtrack;

namespace {

constexpr double kGoalWithin_m = 0.02;         // reached: within 2 cm of the goal
constexpr double kStanceFixed_m = 1e-4;        // stance feet fixed in W within 0.1 mm
constexpr double kTrackingBound_m = 1e-6;      // with pdot_d at 1 kHz, RK4

// Planned once: the walk and the checks below read the same plan.
const WalkPlan& paperPlan() {
  static const WalkPlan walk_plan = [] {
    const Scenario s = paper::scenario();
    const PlanResult p = plan(makeField(s), s.planner, s.start_W);
    return WalkPlan{discretizePath(p.path_W, s.step_r_m), s.goal_W, s.planner.goal_tolerance_m};
  }();
  return walk_plan;
}


const WalkResult& paperWalk() {
  static const WalkResult walk = simulateWalk(defaultRobot(), paperPlan());
  return walk;
}

// Largest distance of an actual stance foot from the foothold it stands on.
double stanceDrift(const WalkResult& w) {
  double drift = 0.0;
  for (const WalkSample& s : w.samples) {
    const GaitState g = evaluate(w.schedule, s.t_s);
    for (int i = 0; i < kWalkLegs; ++i) {
      if (!s.legs[i].stance) continue;
      const Foothold& f = w.schedule.footholds[i][g.feet[i].foothold];
      drift = std::max(drift, (s.legs[i].p_W - f.p_W).norm());
    }
  }
  return drift;
}

// The smallest planned margin over a time window, sampled finely.
double plannedMarginOver(const GaitSchedule& s, double t0_s, double t1_s) {
  constexpr int kSamples = 4000;
  double m = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= kSamples; ++k)
    m = std::min(m, plannedMargin(evaluate(s, t0_s + (t1_s - t0_s) * k / kSamples)));
  return m;
}

using test::turnPlan;

}  // namespace

// The paper walk is long (576 s of walk at 1 kHz): one test case walks it once
// and checks it in subcases (a ctest test is a process of its own).
TEST_CASE("the paper walk, walked once") {
  SUBCASE("the paper walk reaches (8, 8) with a margin above the minimum at every sample") {
    const WalkResult& w = paperWalk();
    REQUIRE(w.status == WalkStatus::kCompleted);
    CHECK(w.reached);
    CHECK(w.stable);
    CHECK(w.final_distance_m <= kGoalWithin_m);
    CHECK((w.samples.back().com_W.head<2>() - Eigen::Vector2d(8, 8)).norm() <= kGoalWithin_m);
    CHECK(w.min_stability_margin_m >= defaultRobot().gait.min_margin_m);
    CHECK(w.min_stability_margin_m > 0.0);
    for (const WalkSample& s : w.samples) REQUIRE(s.margin_m > 0.0);
    CHECK(w.max_tracking_error_m <= kTrackingBound_m);
    CHECK(w.joint_limit_hits == 0);
    CHECK(w.steps == static_cast<int>(paperPlan().steps.size()));
    CHECK(w.cycles >= w.steps);
    CHECK(w.control_samples == std::lround(w.duration_s / 1e-3) + 1);
  }
  SUBCASE("stance feet stay where they landed in the world within 0.1 mm") {
    CHECK(stanceDrift(paperWalk()) <= kStanceFixed_m);
  }
  SUBCASE("footholds follow eq. (11): each is the last plus the body's crab step") {
    const WalkResult& w = paperWalk();
    for (const std::vector<Foothold>& fs : w.schedule.footholds) {
      REQUIRE(fs.size() >= 2);
      for (std::size_t k = 1; k < fs.size(); ++k) {
        const Eigen::Vector3d target_W =
            crabStepTarget(fs[k - 1].p_W, fs[k].r_m, fs[k].beta_rad);
        CHECK((fs[k].p_W - target_W).norm() < 1e-15);
        CHECK(fs[k].p_W.z() == 0.0);
        // One crab step (the body's travel in a cycle), except the first from the
        // standing start: up to (1 + duty / 2) steps ahead.
        const double steps_ahead = k == 1 ? 1.0 + defaultRobot().gait.duty_factor / 2 : 1.0;
        CHECK(fs[k].r_m <= steps_ahead * 0.02 + 1e-9);
      }
    }
    // The walk ends with every foot home under the goal.
    const RobotDescription d = defaultRobot();
    for (int i = 0; i < kWalkLegs; ++i) {
      const Eigen::Vector3d home_W = w.samples.back().p_WB + homeFootInBody(d.robot.legs[i]);
      CHECK((w.schedule.footholds[i].back().p_W - home_W).norm() < 1e-9);
    }
  }
  SUBCASE("the paper path's turn near (3.5, 4) is found, the first order stays (no better one for the new directions), and the margin stays above the minimum through it") {
    const WalkResult& w = paperWalk();
    const std::vector<std::pair<int, double>> segments = turnSegments(paperPlan());
    REQUIRE(segments.size() >= 2);
    const CrabStep& turn = paperPlan().steps[static_cast<std::size_t>(segments[1].first)];
    MESSAGE("first turn at step " << segments[1].first << ", (" << turn.start_W.x() << ", "
                                  << turn.start_W.y() << "), new direction " << segments[1].second);
    CHECK((turn.start_W - Eigen::Vector2d(3.5, 3.6)).norm() < 0.2);
    // With sway every order keeps the margin; the one chosen for 45 degrees is
    // within 0.5 % of the best CoM travel in each later stretch's direction.
    CHECK(w.schedule.order_changes.empty());
    const double T = defaultRobot().gait.cycle_time_s;
    const double t = w.schedule.lead_s + segments[1].first * T;
    CHECK(plannedMarginOver(w.schedule, t - 4 * T, t + 8 * T) >= defaultRobot().gait.min_margin_m);
  }
}

TEST_CASE("with the feed-forward pdot_d the tracking error is smaller than without") {
  // Sixteen crab steps with a right-angle turn: every phase of the paper walk's
  // cycles, and a turn, without walking its whole path twice more.
  const WalkPlan plan = test::turnPlan(8, 0.0, 8, M_PI / 2);
  WalkOptions without;
  without.feed_forward = false;
  const WalkResult with_ff = simulateWalk(defaultRobot(), plan);
  const WalkResult no_ff = simulateWalk(defaultRobot(), plan, without);
  REQUIRE(with_ff.status == WalkStatus::kCompleted);
  CHECK(with_ff.max_tracking_error_m <= kTrackingBound_m);
  MESSAGE("max tracking error: with pdot_d " << with_ff.max_tracking_error_m << " m, without "
                                             << no_ff.max_tracking_error_m << " m");
  CHECK(with_ff.max_tracking_error_m * 1000.0 < no_ff.max_tracking_error_m);
  // Without pdot_d the lag is about |pdot_d| / K: millimetres to centimetres.
  CHECK(no_ff.max_tracking_error_m > 1e-3);
  // Stance feet slip when the error is large.
  CHECK(stanceDrift(no_ff) > kStanceFixed_m);
}

TEST_CASE("sway raises the minimum margin") {
  RobotDescription d = defaultRobot();
  d.gait.order = {"front_left", "rear_right", "front_right", "rear_left"};
  d.gait.cycle_time_s = 3.0;  // this order's sway is faster than the default's: within the servos
  const WalkPlan plan = straightWalkPlan(8, 0.02, M_PI / 4);
  const WalkResult sway = simulateWalk(d, plan);
  d.gait.sway = false;
  const WalkResult no_sway = simulateWalk(d, plan);
  MESSAGE("min margin: sway " << sway.min_stability_margin_m << " m, no sway "
                              << no_sway.min_stability_margin_m << " m");
  CHECK(sway.min_stability_margin_m >= d.gait.min_margin_m);
  CHECK(sway.min_stability_margin_m > no_sway.min_stability_margin_m + 0.01);
  CHECK(sway.stable);
  CHECK_FALSE(no_sway.stable);  // below gait.min_margin
  REQUIRE(no_sway.first_unstable);
  CHECK(no_sway.first_unstable->margin_m < d.gait.min_margin_m);
}

TEST_CASE("a duty factor of 0.5 walks only when allowed, and reports a negative margin") {
  RobotDescription d = defaultRobot();
  d.gait.duty_factor = 0.5;
  d.gait.sway = false;
  const WalkPlan plan = straightWalkPlan(4, 0.02, 0.0);
  CHECK_THROWS_WITH_AS(simulateWalk(d, plan),
                       doctest::Contains("key 'gait.duty_factor': expected a duty factor >= 0.75"),
                       ParamError);
  WalkOptions allow;
  allow.allow_unstable = true;
  const WalkResult w = simulateWalk(d, plan, allow);
  CHECK_FALSE(w.stable);
  CHECK(w.min_stability_margin_m < 0.0);
  REQUIRE(w.first_unstable);
  CHECK(w.first_unstable->margin_m < d.gait.min_margin_m);
}

TEST_CASE("a crab step beyond a leg's reach is a result naming leg, direction, r and r_max") {
  // 20 cm crab steps: the stance feet sweep beyond the leg's envelope (r_max
  // is 6.2 cm towards the hip).
  const WalkResult w = simulateWalk(defaultRobot(), straightWalkPlan(3, 0.20, 0.3));
  REQUIRE(w.status == WalkStatus::kBeyondReach);
  REQUIRE(w.beyond_reach);
  const ReachViolation& v = *w.beyond_reach;
  CHECK_FALSE(v.leg_name.empty());
  CHECK(v.r_m > v.r_max_m);
  CHECK(v.r_max_m > 0.0);
  CHECK_FALSE(w.stable);
  CHECK(w.samples.empty());
}

TEST_CASE("the Walker steps one sample at a time to the same walk, and command() is eq. (18)") {
  const RobotDescription d = defaultRobot();
  const WalkPlan plan = straightWalkPlan(3, 0.02, 1.0);
  WalkOptions options;
  options.record_interval_s = 1e-3;
  const WalkResult w = simulateWalk(d, plan, options);
  Walker walker(d, w.schedule, options);
  std::size_t k = 0;
  while (!walker.finished()) {
    walker.step();
    ++k;
    REQUIRE(k < w.samples.size());
    for (int i = 0; i < kWalkLegs; ++i) {
      const LegSample& a = walker.sample().legs[i];
      REQUIRE((a.q_rad - w.samples[k].legs[i].q_rad).norm() == 0.0);
      const ControlCommand c = walker.command(i, walker.time(), a.q_rad);
      REQUIRE((c.qdot_rad_s - a.qdot_rad_s).norm() < 1e-12);
    }
  }
  CHECK(k + 1 == w.samples.size());
  // A stance foot's target moves in its hip frame opposite to the body.
  const Walker::Targets t = walker.targets(0.5);
  for (int i = 0; i < kWalkLegs; ++i) {
    if (!t.gait.feet[i].stance) continue;
    const Eigen::Vector3d v_B = hipRotation(d.robot.legs[i]) * t.feet_H[i].pdot_d_H;
    CHECK((v_B + t.gait.v_WB).norm() < 1e-12);
  }
}

TEST_CASE("auto order picks, for the walking direction, the order with the largest margin") {
  RobotDescription d = defaultRobot();
  d.gait.sway = false;
  const std::array<int, kWalkLegs> order = chooseLegOrder(d, 0.0, 0.02);
  double best = -1.0;
  std::array<int, 3> rest{1, 2, 3};
  const WalkPlan plan = straightWalkPlan(kOrderTrialCycles, 0.02, 0.0);
  double chosen = 0.0;
  do {
    d.gait.order.clear();
    for (int i : {0, rest[0], rest[1], rest[2]}) d.gait.order.push_back(d.robot.legs[i].name);
    const GaitSchedule s = planGait(d, plan);
    double m = 1.0;
    for (int k = 0; k <= 4000; ++k) m = std::min(m, plannedMargin(evaluate(s, s.duration_s * k / 4000)));
    best = std::max(best, m);
    if (s.order == order) chosen = m;
  } while (std::next_permutation(rest.begin(), rest.end()));
  CHECK(chosen >= best - 1e-4);  // the trial samples 400 per cycle, this 1000
}


TEST_CASE("a path without turns walks one order, the one chosen for its whole direction") {
  const WalkPlan plan = straightWalkPlan(12, 0.02, 0.3);
  const GaitSchedule s = planGait(defaultRobot(), plan);
  CHECK(s.order_changes.empty());
  CHECK(s.order == chooseLegOrder(defaultRobot(), 0.3, 0.02));
  REQUIRE(turnSegments(plan).size() == 1);
  CHECK(turnSegments(plan).front().second == doctest::Approx(0.3).epsilon(1e-12));
}

TEST_CASE("at a sharp turn the leg order is re-chosen for the new direction, and the walk stays statically stable through it") {
  const RobotDescription d = defaultRobot();
  // 90 degrees, north then east and east then north: with sway the default
  // robot's best order for one is 1 % longer in CoM travel for the other.
  for (const std::pair<double, double>& betas : {std::pair{0.0, M_PI / 2}, std::pair{M_PI / 2, 0.0}}) {
    // Not a structured binding: C++17 lambdas (CAPTURE's) cannot capture one, and clang says so.
    const double beta1 = betas.first;
    const double beta2 = betas.second;
    CAPTURE(beta1);
    const WalkPlan plan = turnPlan(10, beta1, 10, beta2);
    const std::vector<std::pair<int, double>> segments = turnSegments(plan);
    REQUIRE(segments.size() == 2);
    CHECK(segments[0].second == doctest::Approx(beta1));
    const WalkResult w = simulateWalk(d, plan);
    REQUIRE(w.status == WalkStatus::kCompleted);
    REQUIRE(w.schedule.order_changes.size() == 1);
    const OrderChange& c = w.schedule.order_changes.front();
    // The new order is the best for the new direction (as a cyclic order).
    std::array<int, kWalkLegs> best = chooseLegOrder(d, segments[1].second, 0.02);
    std::array<int, kWalkLegs> walked = c.order;
    std::rotate(walked.begin(), std::find(walked.begin(), walked.end(), 0), walked.end());
    CHECK(walked == best);
    CHECK(best != w.schedule.order);
    CHECK(orderAt(w.schedule, c.cycle) == c.order);
    CHECK(orderAt(w.schedule, c.cycle - 1) == w.schedule.order);
    // Statically stable at every control sample, through the transition too.
    CHECK(w.stable);
    CHECK(w.reached);
    CHECK(w.min_stability_margin_m >= d.gait.min_margin_m);
    const double T = d.gait.cycle_time_s;
    const double t_change = w.schedule.lead_s + c.cycle * T;
    CHECK(plannedMarginOver(w.schedule, t_change - T, t_change + 2 * T) >= d.gait.min_margin_m);
    // Every leg still swings once per cycle, the transition's legs a slot
    // earlier or later: stance feet stay put, and each lands once per swing.
    for (int i = 0; i < kWalkLegs; ++i) CHECK(w.schedule.footholds[i].size() >= 10);
    // The body waits while a leg's swing moves to a later slot: no stance
    // carries it further than a crab step (but the first, from the standing
    // start), so no swing is longer than one.
    for (const std::vector<Foothold>& fs : w.schedule.footholds)
      for (std::size_t k = 2; k < fs.size(); ++k) CHECK(fs[k].r_m <= 0.02 + 1e-9);
    CHECK(stanceDrift(w) <= kStanceFixed_m);
    CHECK(w.joint_limit_hits == 0);
    CHECK(!w.beyond_servos);
  }
}

TEST_CASE("with sway_spread the CoM moves on while a leg swings, and the margin holds at every sample, through a turn too") {
  RobotDescription d = defaultRobot();
  // A short four-foot phase (0.07 T) and a slow cycle: the shift sets the
  // peak joint speed, and stays within the servos.
  d.gait.duty_factor = 0.82;
  d.gait.cycle_time_s = 4.0;
  const WalkPlan plan = test::turnPlan(8, 0.0, 8, M_PI / 2);
  const WalkResult still = simulateWalk(d, plan);
  REQUIRE(still.status == WalkStatus::kCompleted);
  for (const double spread : {0.5, 1.0}) {
    CAPTURE(spread);
    d.gait.sway_spread = spread;
    const WalkResult w = simulateWalk(d, plan);
    REQUIRE(w.status == WalkStatus::kCompleted);
    CHECK(w.stable);
    CHECK(w.reached);
    CHECK(w.min_stability_margin_m >= d.gait.min_margin_m);
    CHECK(plannedMarginOver(w.schedule, 0.0, w.schedule.duration_s) >= d.gait.min_margin_m);
    // The legs' timing is the same, w T_sw later, and the walk w T_sw longer at its end.
    CHECK(w.duration_s == doctest::Approx(still.duration_s + 2 * spread * still.schedule.swing_s));
    CHECK(w.schedule.lead_s == doctest::Approx(spread * still.schedule.swing_s));
    CHECK(stanceDrift(w) <= kStanceFixed_m);
    // The body moves while a leg is in the air (with sway_spread 0 it stands).
    double swing_speed = 0.0;
    for (const WalkSample& s : w.samples)
      if (s.swing_leg) swing_speed = std::max(swing_speed, s.v_WB.head<2>().norm());
    CHECK(swing_speed > 0.01);
    // On a straight walk the shift has a quarter cycle instead of the
    // four-foot phase: the planned peak joint speed falls (by more than a
    // third here). At the turn a change of order can put two diagonal legs'
    // swings one after the other, whose triangles do not meet: that phase
    // shifts as with sway_spread 0.
    const WalkPlan straight = straightWalkPlan(8, 0.02, 0.3);
    RobotDescription d0 = d;
    d0.gait.sway_spread = 0.0;
    const double ratio0 = simulateWalk(d0, straight).servo_demand.speed.ratio;
    const double ratio = simulateWalk(d, straight).servo_demand.speed.ratio;
    MESSAGE("planned joint speed / servo: " << ratio << " (spread 0: " << ratio0 << ")");
    CHECK(ratio < 0.67 * ratio0);
  }
  double still_swing_speed = 0.0;
  for (const WalkSample& s : still.samples)
    if (s.swing_leg) still_swing_speed = std::max(still_swing_speed, s.v_WB.head<2>().norm());
  CHECK(still_swing_speed == 0.0);
}

TEST_CASE("a larger sway_slack aims the CoM deeper into the triangle: a larger minimum margin") {
  RobotDescription d = defaultRobot();
  const WalkPlan plan = straightWalkPlan(6, 0.02, M_PI / 4);
  const WalkResult base = simulateWalk(d, plan);
  d.gait.sway_slack_m = 0.006;
  const WalkResult deep = simulateWalk(d, plan);
  CHECK(base.min_stability_margin_m == doctest::Approx(d.gait.min_margin_m + kSwaySlack_m).epsilon(1e-3));
  CHECK(deep.min_stability_margin_m == doctest::Approx(d.gait.min_margin_m + 0.006).epsilon(1e-3));
  CHECK(deep.body_path_length_m > base.body_path_length_m);
}

TEST_CASE("a body height walks the body there, the stance feet on the floor, from the legs' IK there") {
  RobotDescription d = defaultRobot();
  const double home_m = standingBodyHeight(d.robot);
  d.gait.swing_height_m = 0.012;  // a crouched leg lifts its foot less far
  for (const double h : {home_m - 0.008, home_m + 0.006}) {
    CAPTURE(h);
    d.gait.body_height_m = h;
    const WalkResult w = simulateWalk(d, straightWalkPlan(4, 0.02, 0.3));
    REQUIRE(w.status == WalkStatus::kCompleted);
    CHECK(w.schedule.body_height_m == h);
    CHECK(w.reached);
    CHECK(w.stable);
    CHECK(stanceDrift(w) <= kStanceFixed_m);
    const WalkSample& first = w.samples.front();
    CHECK(first.p_WB.z() == doctest::Approx(h));
    for (int i = 0; i < kWalkLegs; ++i) {
      CHECK(std::abs(first.legs[i].p_W.z()) < 1e-9);  // standing on the floor
      CHECK(first.legs[i].q_rad == standingJoints(d, i));
      CHECK((first.legs[i].q_rad - d.robot.legs[i].leg.home_rad).norm() > 1e-3);
    }
  }
  d.gait.body_height_m.reset();
  CHECK(standingJoints(d, 0) == d.robot.legs[0].leg.home_rad);
}

TEST_CASE("a body height the legs cannot stand at is refused naming gait.body_height") {
  RobotDescription d = defaultRobot();
  d.gait.body_height_m = 0.3;  // above the stretched leg (a = 2, 6, 10 cm)
  try {
    validate(d);
    FAIL("accepted");
  } catch (const ParamError& e) {
    CHECK(e.key() == "gait.body_height");
    MESSAGE(std::string(e.what()));
  }
}
