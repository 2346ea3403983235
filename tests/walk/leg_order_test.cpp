// The auto leg order (docs/commands/walk.md#the-gait, "Order"): chooseLegOrder
// scores the trials without evaluate() and stops a trial that can no longer
// win; the order it chooses, and the gait planned in it, are those of every
// order's trial scored in full (bench/leg_order_reference.hpp), here on many
// robots and directions.

#include <doctest/doctest.h>

#include <cmath>

#include "bench/leg_order_reference.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;

namespace {

constexpr int kRandomWorlds = 120;
constexpr int kDirections = 16;

// The default robot with a random gait and CoM (drawn inside a property).
RobotDescription randomRobot() {
  RobotDescription d = defaultRobot();
  d.gait.sway = *rc::gen::inRange(0, 2) == 1;
  // Sway needs a four-foot phase; without it a duty below 3/4 is scored too (--allow-unstable).
  d.gait.duty_factor = *rc::gen::inRange(d.gait.sway ? 760 : 600, 960) / 1000.0;
  d.gait.cycle_time_s = *rc::gen::inRange(5, 40) / 10.0;
  d.gait.min_margin_m = *rc::gen::inRange(0, 400) / 1e4;
  d.gait.sway_slack_m = *rc::gen::inRange(0, 60) / 1e4;
  d.gait.sway_spread = *rc::gen::inRange(0, 101) / 100.0;
  d.gait.gentle_start = *rc::gen::inRange(0, 2) == 1;
  d.robot.body.com_B_m.x() += *rc::gen::inRange(-150, 150) / 1e4;
  d.robot.body.com_B_m.y() += *rc::gen::inRange(-150, 150) / 1e4;
  return d;
}

bool sameSegments(const std::vector<BodySegment>& a, const std::vector<BodySegment>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const BodySegment& x, const BodySegment& y) {
    return x.t0_s == y.t0_s && x.t1_s == y.t1_s && x.c0_W == y.c0_W && x.c1_W == y.c1_W &&
           x.smooth == y.smooth;
  });
}

bool sameFootholds(const std::vector<Foothold>& a, const std::vector<Foothold>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const Foothold& x, const Foothold& y) {
    return x.leg == y.leg && x.p_W == y.p_W && x.t_land_s == y.t_land_s && x.t_lift_s == y.t_lift_s &&
           x.r_m == y.r_m && x.beta_rad == y.beta_rad;
  });
}

}  // namespace

TEST_CASE("the auto order is the full trials' choice for the default robot in sixteen directions") {
  for (const bool sway : {true, false}) {
    RobotDescription d = defaultRobot();
    d.gait.sway = sway;
    for (int k = 0; k < kDirections; ++k) {
      const double beta = -M_PI + 2.0 * M_PI * k / kDirections;
      CAPTURE(sway);
      CAPTURE(beta);
      CHECK(chooseLegOrder(d, beta, 0.02) == reference::chooseLegOrder(d, beta, 0.02));
    }
  }
}

TEST_CASE("the auto order is the full trials' choice on random robots and directions") {
  test::checkPropertyCases("same order as every trial scored in full", kRandomWorlds, [] {
    const RobotDescription d = randomRobot();
    const double beta = *rc::gen::inRange(-3142, 3142) / 1000.0;
    const double r = *rc::gen::inRange(5, 45) / 1000.0;
    RC_ASSERT(chooseLegOrder(d, beta, r) == reference::chooseLegOrder(d, beta, r));
  });
}

TEST_CASE("a stretch's gait is the one planned in the full trials' order to the bit") {
  test::checkPropertyCases("same schedule as in the order of every trial scored in full", kRandomWorlds / 4, [] {
    const RobotDescription d = randomRobot();
    const int steps = *rc::gen::inRange(1, 13);
    const double r = *rc::gen::inRange(5, 45) / 1000.0;
    const double beta = *rc::gen::inRange(-3142, 3142) / 1000.0;
    const WalkPlan plan = straightWalkPlan(steps, r, beta);
    const GaitSchedule a = planGait(d, plan, /*allow_unstable=*/true);
    const GaitSchedule b = reference::planGaitOneStretch(d, plan);
    RC_ASSERT(a.order == b.order);
    RC_ASSERT(a.order_chosen == b.order_chosen);
    RC_ASSERT(a.order_changes.empty() == b.order_changes.empty());
    RC_ASSERT(a.gait.order == b.gait.order);
    RC_ASSERT(a.duration_s == b.duration_s);
    RC_ASSERT(a.cycles == b.cycles);
    RC_ASSERT(a.lead_s == b.lead_s);
    RC_ASSERT(sameSegments(a.body, b.body));
    RC_ASSERT(sameSegments(a.body_spread, b.body_spread));
    for (int i = 0; i < kWalkLegs; ++i) RC_ASSERT(sameFootholds(a.footholds[i], b.footholds[i]));
  });
}
