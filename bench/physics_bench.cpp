// The walk under MuJoCo on a short diagonal walk (0.42 m, 21 crab steps; the
// default robot for BM_Physics_walk, robot_physics.yaml's 2 s cycle for the
// others): the whole physics walk against its two parts run alone,
// MuJoCo stepping with held servo set points and the kinematic Walker; and
// the closed loop with the camera rendered and detected at every 30 Hz frame
// against the same loop open (one plan, camera still estimating). Counters:
// simulated seconds per second (x_real_time, on the benchmark's own CPU
// time: the machine may be shared) and the per-frame times.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <string>

#include "quadtrack/io/config.hpp"
#include "quadtrack/loop/closed_loop.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/physics/walking_robot.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "quadtrack/walk/default_robot.hpp"

namespace {

using namespace quadtrack;

// The inputs of the CLI's loop test (tests/loop/loop_cli_test.cpp), read by
// the CLI's own loaders: the robot file's physics section (gains, masses,
// friction) and the scenario's planner are the ones `walk` uses.
const std::string kTestRobotFile = QUADTRACK_SOURCE_DIR "/tests/data/physics/robot_physics.yaml";
const std::string kShortScenarioFile = QUADTRACK_SOURCE_DIR "/tests/data/physics/short.yaml";
const std::string kCeilingCameraFile = QUADTRACK_SOURCE_DIR "/examples/config/ceiling_camera.yaml";
constexpr double kNoise = 2.0;        // walk --noise 2 --seed 1
constexpr std::uint64_t kSeed = 1;

RobotDescription physicsRobotDescription() { return io::loadWalkingRobot(kTestRobotFile); }
physics::PhysicsParams physicsParams() { return physics::loadPhysicsParams(kTestRobotFile); }

WalkPlan shortPlan() {
  const Scenario s = io::loadScenario(kShortScenarioFile);
  const PlanResult p = plan(makeField(s), s.planner, s.start_W);
  return WalkPlan{discretizePath(p.path_W, s.step_r_m), s.goal_W, s.planner.goal_tolerance_m};
}

void rate(benchmark::State& state, double simulated_s) {
  state.counters["x_real_time"] =
      benchmark::Counter(simulated_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// The default robot (its servos, 2.2 s cycle, the physics defaults) on the short walk.
void BM_Physics_walk(benchmark::State& state) {
  const RobotDescription d = defaultRobot();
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
  const physics::PhysicsRobot robot = physics::physicsRobot(d, physicsParams());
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
  const physics::PhysicsParams physics = physicsParams();
  const Scenario scenario = io::loadScenario(kShortScenarioFile);
  const vision::CameraModel camera = vision::loadCamera(kCeilingCameraFile);
  loop::ClosedLoopParams p;
  p.closed = closed;
  p.camera.noise_sigma = kNoise;
  p.camera.seed = kSeed;
  loop::ClosedLoopResult r;
  for (auto _ : state) {
    r = loop::runScenarioLoop(d, physics, scenario, camera, vision::defaultPalette(), p);
    benchmark::DoNotOptimize(r.estimates.data());
  }
  if (r.physics.report.fell) state.SkipWithError("the robot fell");
  else if (closed && !r.reached)
    state.SkipWithError(("the closed loop ended " + std::to_string(r.final_distance_m) +
                         " m from the goal (more than the 2 cm it must reach)").c_str());
  rate(state, r.walk_time_s);
  // Millimetres and microseconds: Google Benchmark prints 0.00316 as "3.16m"
  // (milli), which next to a name in metres reads as 3.16 m.
  state.counters["frames"] = r.frames;
  state.counters["render_us"] = 1e3 * r.mean_render_ms;
  state.counters["detect_us"] = 1e3 * r.mean_detect_ms;
  state.counters["estimate_us"] = 1e3 * r.mean_estimate_ms;
  state.counters["final_distance_mm"] = 1e3 * r.final_distance_m;
  state.counters["max_heading_error_mrad"] = 1e3 * r.max_heading_error_rad;
}
void BM_ClosedLoop_short(benchmark::State& state) { closedLoop(state, true); }
BENCHMARK(BM_ClosedLoop_short)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();
// Peer: the same walk open loop (one plan, the camera watching every frame).
void BM_ClosedLoop_short_openLoop(benchmark::State& state) { closedLoop(state, false); }
BENCHMARK(BM_ClosedLoop_short_openLoop)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();

}  // namespace
