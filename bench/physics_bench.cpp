// The walk under MuJoCo (issue 10) on a short diagonal walk (0.42 m, 21 crab
// steps, cycle 2 s): the whole physics walk against its two parts run alone,
// MuJoCo stepping with held servo set points and the kinematic Walker; and
// the closed loop with the camera rendered and detected at every 30 Hz frame
// against the same loop open (one plan, camera still estimating). Counters:
// simulated seconds per second (x_real_time, on the benchmark's own CPU
// time: the machine may be shared) and the per-frame times.

#include <benchmark/benchmark.h>

#include "quadtrack/loop/closed_loop.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/physics/walk_physics.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "quadtrack/walk/default_robot.hpp"

namespace {

using namespace quadtrack;

Scenario shortScenario() {
  Scenario s;
  s.start_W = Eigen::Vector2d(2.0, 2.0);
  s.goal_W = Eigen::Vector2d(2.3, 2.3);
  return s;
}

RobotDescription physicsRobotDescription() {
  RobotDescription d = defaultRobot();
  d.gait.cycle_time_s = 2.0;  // examples/config/robot_physics.yaml
  return d;
}

WalkPlan shortPlan() {
  const Scenario s = shortScenario();
  const PlanResult p = plan(makeField(s), s.planner, s.start_W);
  return WalkPlan{discretizePath(p.path_W, s.step_r_m), s.goal_W, s.planner.goal_tolerance_m};
}

void rate(benchmark::State& state, double simulated_s) {
  state.counters["x_real_time"] =
      benchmark::Counter(simulated_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Physics_walk(benchmark::State& state) {
  const RobotDescription d = physicsRobotDescription();
  const GaitSchedule schedule = planGait(d, shortPlan());
  physics::PhysicsWalkResult r;
  for (auto _ : state) {
    r = physics::simulateWalkPhysics(d, schedule, physics::PhysicsParams{});
    benchmark::DoNotOptimize(r.samples.data());
  }
  if (r.report.fell) state.SkipWithError("the robot fell");
  rate(state, r.report.simulated_time_s);
  state.counters["s_per_sample"] = benchmark::Counter(
      r.report.simulated_time_s / d.controller.dt_s * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Physics_walk)->Unit(benchmark::kMillisecond)->Iterations(2)->MeasureProcessCPUTime();

// Peer: MuJoCo alone, the same number of steps with the servos held at home.
void BM_Physics_mujocoStepsOnly(benchmark::State& state) {
  const RobotDescription d = physicsRobotDescription();
  const double duration = planGait(d, shortPlan()).duration_s;
  const physics::PhysicsRobot robot = physics::physicsRobot(d, physics::PhysicsParams{});
  for (auto _ : state) {
    physics::Simulation sim(robot);
    sim.advanceTo(duration);
    benchmark::DoNotOptimize(sim.time());
  }
  rate(state, duration);
}
BENCHMARK(BM_Physics_mujocoStepsOnly)->Unit(benchmark::kMillisecond)->Iterations(2)->MeasureProcessCPUTime();

// Peer: the kinematic Walker alone (eq. 18 for four legs at 1 kHz).
void BM_Physics_walkerOnly(benchmark::State& state) {
  const RobotDescription d = physicsRobotDescription();
  const GaitSchedule schedule = planGait(d, shortPlan());
  for (auto _ : state) {
    Walker walker(d, schedule);
    while (!walker.finished()) walker.step();
    benchmark::DoNotOptimize(walker.sample().p_WB.data());
  }
  rate(state, schedule.duration_s);
}
BENCHMARK(BM_Physics_walkerOnly)->Unit(benchmark::kMillisecond)->Iterations(2)->MeasureProcessCPUTime();

void closedLoop(benchmark::State& state, bool closed) {
  const RobotDescription d = physicsRobotDescription();
  const vision::CameraModel camera = vision::loadCamera(QUADTRACK_SOURCE_DIR "/examples/config/ceiling_camera.yaml");
  loop::ClosedLoopParams p;
  p.closed = closed;
  p.camera.noise_sigma = 2.0;
  loop::ClosedLoopResult r;
  for (auto _ : state) {
    r = loop::runClosedLoop(d, physics::PhysicsParams{}, shortScenario(), {}, {}, camera,
                            vision::defaultPalette(), p);
    benchmark::DoNotOptimize(r.estimates.data());
  }
  rate(state, r.walk_time_s);
  state.counters["frames"] = r.frames;
  state.counters["render_ms"] = r.mean_render_ms;
  state.counters["detect_ms"] = r.mean_detect_ms;
  state.counters["estimate_ms"] = r.mean_estimate_ms;
  state.counters["final_distance_m"] = r.final_distance_m;
}
void BM_ClosedLoop_short(benchmark::State& state) { closedLoop(state, true); }
BENCHMARK(BM_ClosedLoop_short)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();
// Peer: the same walk open loop (one plan, the camera watching every frame).
void BM_ClosedLoop_short_openLoop(benchmark::State& state) { closedLoop(state, false); }
BENCHMARK(BM_ClosedLoop_short_openLoop)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();

}  // namespace
