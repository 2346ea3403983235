// The whole robot walks (docs/commands/walk.md): the paper walk, four legs at 1 kHz,
// against the same closed loops run leg by leg through the single-leg
// tracker's integrateStep (no stance bookkeeping, no margin, no recording); the
// auto leg order against the way it was chosen before.

#include <benchmark/benchmark.h>

#include <cmath>
#include <iterator>

#include "leg_order_reference.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/walk/default_robot.hpp"

namespace {

using namespace quadtrack;

WalkPlan paperPlan() {
  const Scenario s = paper::scenario();
  const PlanResult p = plan(makeField(s), s.planner, s.start_W);
  return WalkPlan{discretizePath(p.path_W, s.step_r_m), s.goal_W, s.planner.goal_tolerance_m};
}

// Counters: the walk's simulated seconds per wall second (x_real_time) and the
// wall time of one control sample of all four legs (s_per_sample).
void setCounters(benchmark::State& state, double duration_s, double samples) {
  const double n = static_cast<double>(state.iterations());
  state.counters["x_real_time"] = benchmark::Counter(duration_s * n, benchmark::Counter::kIsRate);
  state.counters["s_per_sample"] = benchmark::Counter(
      samples * n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Walk_paper(benchmark::State& state) {
  const RobotDescription robot = defaultRobot();
  const WalkPlan plan = paperPlan();
  WalkResult r;
  for (auto _ : state) {
    r = simulateWalk(robot, plan);
    benchmark::DoNotOptimize(r.samples.data());
  }
  if (!r.reached || !r.stable) state.SkipWithError("the paper walk did not reach the goal stably");
  setCounters(state, r.duration_s, static_cast<double>(r.control_samples));
  state.counters["max_tracking_error_m"] = r.max_tracking_error_m;
}
BENCHMARK(BM_Walk_paper)->Unit(benchmark::kMillisecond);

// Peer: planGait, then every leg through integrateStep with the schedule's
// hip-frame target, the loop the single-leg tracker (simulateStep) runs.
void BM_Walk_paper_legByLegTracker(benchmark::State& state) {
  const RobotDescription robot = defaultRobot();
  const WalkPlan plan = paperPlan();
  double duration = 0.0, samples = 0.0;
  for (auto _ : state) {
    const GaitSchedule s = planGait(robot, plan);
    duration = s.duration_s;
    const double dt = robot.controller.dt_s;
    const long n = static_cast<long>(std::ceil(s.duration_s / dt - 1e-9));
    for (int i = 0; i < kWalkLegs; ++i) {
      const RobotLeg& leg = robot.robot.legs[i];
      const Eigen::Matrix3d R_HB = hipRotation(leg).transpose();
      const FootTrajectory target = [&](double t) {
        const BodyState b = evaluateBody(s, t);
        const FootState f = evaluateFoot(s, i, t);
        return FootTarget{R_HB * (f.p_W - b.p_WB - leg.p_BH_m), R_HB * (f.v_W - b.v_WB)};
      };
      Eigen::Vector3d q = leg.leg.home_rad;
      ControllerParams params = robot.controller;
      for (long k = 0; k < n; ++k) {
        const double t = k * dt;
        params.dt_s = std::min((k + 1) * dt, s.duration_s) - t;
        q = integrateStep(leg.leg, params, q, t, target);
      }
      benchmark::DoNotOptimize(q.data());
    }
    samples = static_cast<double>(n + 1);
  }
  setCounters(state, duration, samples);
}
BENCHMARK(BM_Walk_paper_legByLegTracker)->Unit(benchmark::kMillisecond);

// The auto leg order (docs/commands/walk.md#the-gait, "Order") for the default
// robot in eight crab directions, 45 degrees apart, against its peer, the
// order as chosen before it was made cheaper (bench/leg_order_reference.hpp):
// the same order (checked before timing; the walk tests check it on many
// robots and directions).
const double kBenchBetas_rad[] = {0.0, M_PI / 4, M_PI / 2, 3 * M_PI / 4,
                                  M_PI, -3 * M_PI / 4, -M_PI / 2, -M_PI / 4};

template <typename Choose>
void chooseEveryDirection(benchmark::State& state, Choose choose) {
  RobotDescription robot = defaultRobot();
  robot.gait.sway = state.range(0) != 0;
  for (double beta : kBenchBetas_rad) {
    if (chooseLegOrder(robot, beta, 0.02) != reference::chooseLegOrder(robot, beta, 0.02)) {
      state.SkipWithError("chooseLegOrder and its peer choose different orders");
      return;
    }
  }
  int chosen = 0;
  for (auto _ : state) {
    for (double beta : kBenchBetas_rad) {
      const std::array<int, kWalkLegs> order = choose(robot, beta, 0.02);
      chosen += order[1];
      benchmark::DoNotOptimize(chosen);
    }
  }
  state.counters["s_per_choice"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * std::size(kBenchBetas_rad),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_ChooseLegOrder_new(benchmark::State& state) {
  chooseEveryDirection(state, [](const RobotDescription& d, double beta, double r) {
    return chooseLegOrder(d, beta, r);
  });
}
BENCHMARK(BM_ChooseLegOrder_new)->ArgName("sway")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_ChooseLegOrder_reference(benchmark::State& state) {
  chooseEveryDirection(state, [](const RobotDescription& d, double beta, double r) {
    return reference::chooseLegOrder(d, beta, r);
  });
}
BENCHMARK(BM_ChooseLegOrder_reference)->ArgName("sway")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// The gait of a ten-step stretch (a replan's segment, the first look's gait in
// serve: docs/commands/serve.md) east-north-east, as the short walk's
// first segment goes, against the same planned as before (the order chosen by
// the peer above): the same schedule (its order, duration and pieces checked
// before timing; the walk tests check all of it).
template <typename Plan>
void planStretch(benchmark::State& state, Plan plan_gait) {
  const RobotDescription robot = defaultRobot();
  const WalkPlan plan = straightWalkPlan(10, 0.02, std::atan2(0.2, 0.1));
  const GaitSchedule a = planGait(robot, plan), b = reference::planGaitOneStretch(robot, plan);
  if (a.order != b.order || a.duration_s != b.duration_s || a.body.size() != b.body.size()) {
    state.SkipWithError("planGait and its peer plan different gaits");
    return;
  }
  for (auto _ : state) {
    const GaitSchedule s = plan_gait(robot, plan);
    benchmark::DoNotOptimize(s.duration_s);
  }
}

void BM_PlanGait_stretch_new(benchmark::State& state) {
  planStretch(state, [](const RobotDescription& d, const WalkPlan& p) { return planGait(d, p); });
}
BENCHMARK(BM_PlanGait_stretch_new)->Unit(benchmark::kMicrosecond);

void BM_PlanGait_stretch_reference(benchmark::State& state) {
  planStretch(state, [](const RobotDescription& d, const WalkPlan& p) {
    return reference::planGaitOneStretch(d, p);
  });
}
BENCHMARK(BM_PlanGait_stretch_reference)->Unit(benchmark::kMicrosecond);

}  // namespace
