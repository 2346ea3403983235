#pragma once
// The auto leg order as chooseLegOrder chose it before it was made cheaper
// (docs/commands/walk.md#the-gait, "Order"): every one of the six cyclic
// orders planned in full as a fixed order on the straight trial walk and
// sampled 400 times a cycle through evaluate() and plannedMargin(). Kept only
// as the peer of BM_ChooseLegOrder and BM_PlanGait_stretch and as the oracle
// of the tests that the library's choice is the same order, and its gait the
// same schedule, on many robots and directions.

#include <algorithm>
#include <array>
#include <limits>

#include "quadtrack/walk/walk.hpp"

namespace quadtrack::reference {

struct OrderScore {
  double margin_m = -std::numeric_limits<double>::infinity();
  double travel_m = std::numeric_limits<double>::infinity();
};

inline OrderScore orderScore(const RobotDescription& d, const std::array<int, kWalkLegs>& order,
                             double beta_rad, double r_m) {
  constexpr int kSamplesPerCycle = 400;
  RobotDescription fixed = d;
  fixed.gait.sway_spread = 0.0;
  fixed.gait.order.clear();
  for (int i : order) fixed.gait.order.push_back(d.robot.legs[i].name);
  const GaitSchedule s =
      planGait(fixed, straightWalkPlan(kOrderTrialCycles, r_m, beta_rad), /*allow_unstable=*/true);
  OrderScore score;
  score.margin_m = std::numeric_limits<double>::infinity();
  score.travel_m = 0.0;
  const int samples = kSamplesPerCycle * std::max(1, s.cycles);
  Eigen::Vector2d last = evaluate(s, 0.0).com_W.head<2>();
  for (int k = 0; k <= samples; ++k) {
    const GaitState g = evaluate(s, s.duration_s * k / samples);
    score.margin_m = std::min(score.margin_m, plannedMargin(g));
    score.travel_m += (g.com_W.head<2>() - last).norm();
    last = g.com_W.head<2>();
  }
  return score;
}

inline std::array<int, kWalkLegs> chooseLegOrder(const RobotDescription& d, double beta_rad,
                                                 double r_m) {
  constexpr double kTie_m = 1e-9;
  std::array<int, kWalkLegs> best{0, 1, 2, 3};
  OrderScore best_score;
  std::array<int, 3> rest{1, 2, 3};
  do {
    const std::array<int, kWalkLegs> order{0, rest[0], rest[1], rest[2]};
    const OrderScore score = orderScore(d, order, beta_rad, r_m);
    const bool better = score.margin_m > best_score.margin_m + kTie_m ||
                        (score.margin_m > best_score.margin_m - kTie_m &&
                         score.travel_m < best_score.travel_m - kTie_m);
    if (better) {
      best = order;
      best_score = score;
    }
  } while (std::next_permutation(rest.begin(), rest.end()));
  return best;
}

/// planGait of a plan without turns (one stretch: turnSegments) as it was:
/// the gait walked in the order chosen for its chord.
inline GaitSchedule planGaitOneStretch(const RobotDescription& d, const WalkPlan& plan) {
  const double r = plan.steps.empty() || !(plan.steps.front().r_m > 0.0) ? 0.02 : plan.steps.front().r_m;
  const std::array<int, kWalkLegs> order =
      reference::chooseLegOrder(d, turnSegments(plan).front().second, r);
  RobotDescription fixed = d;
  fixed.gait.order.clear();
  for (int i : order) fixed.gait.order.push_back(d.robot.legs[i].name);
  GaitSchedule s = planGait(fixed, plan, /*allow_unstable=*/true);
  s.order_chosen = true;
  return s;
}

}  // namespace quadtrack::reference
