// quadtrack::tune benchmarks: the leg calibration (automatic against numeric
// differentiation of the same residual) and planner evaluations over generated
// worlds at 1 and 2 threads.

#include <benchmark/benchmark.h>

#include "quadtrack/mpi/mpi.hpp"

#include "quadtrack/paper/paper.hpp"
#include "quadtrack/tune/leg_calibration.hpp"
#include "quadtrack/tune/measurements.hpp"
#include "quadtrack/tune/planner_tuning.hpp"
#include "quadtrack/tune/scenario_generator.hpp"

namespace {

using namespace quadtrack;
using namespace quadtrack::tune;

// The data set of docs/commands/tune.md, "Leg calibration": 300 measurements, 0.3 mm noise, 5 % gross outliers, a
// leg off its drawing; the fit starts from the drawing (the paper's leg).
std::vector<LegMeasurement> calibrationData() {
  LegParams truth = paper::leg();
  truth.a_m = Eigen::Vector3d(0.0213, 0.0587, 0.1024);
  truth.theta_offset_rad = Eigen::Vector3d(0.03, -0.05, 0.02);
  MeasurementSimParams sim;
  sim.count = 300;
  sim.noise_m = 3e-4;
  sim.outlier_fraction = 0.05;
  return simulateMeasurements(truth, sim).measurements;
}

// The whole calibrateLeg: robust pass, outlier rounds, least squares on the
// inliers, identifiability check and covariance.
void calibrate(benchmark::State& state, Differentiation differentiation) {
  const std::vector<LegMeasurement> data = calibrationData();
  CalibrationOptions options;
  options.differentiation = differentiation;
  for (auto _ : state) {
    const CalibrationResult r = calibrateLeg(data, paper::leg(), options);
    benchmark::DoNotOptimize(r.estimate);
  }
}

void BM_CalibrateLeg_300(benchmark::State& state) { calibrate(state, Differentiation::kAutomatic); }
BENCHMARK(BM_CalibrateLeg_300)->Unit(benchmark::kMillisecond);

// Peer: the same fit with Ceres' central numeric differences of the same functor.
void BM_CalibrateLeg_300_NumericDiff(benchmark::State& state) {
  calibrate(state, Differentiation::kNumeric);
}
BENCHMARK(BM_CalibrateLeg_300_NumericDiff)->Unit(benchmark::kMillisecond);

// One planner evaluation of the tuner: Table I gains planned on 40 generated
// worlds with `jobs` threads per MPI rank; items = plans. A fixed iteration
// count, so that under `mpirun -np N quadtrack-bench --benchmark_filter=PlanEval`
// every rank runs the same collectives; compare plans_per_second across N.
void BM_PlanEval(benchmark::State& state) {
  ScenarioGenParams gen;
  gen.count = 40;
  gen.seed = 1;
  static const std::vector<Scenario> worlds = generateScenarios(gen);
  std::vector<const Scenario*> pointers;
  for (const Scenario& s : worlds) pointers.push_back(&s);
  const int jobs = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const std::vector<PlanOutcome> outcomes = planWorlds(pointers, tableIGains(), 0.1, jobs);
    benchmark::DoNotOptimize(outcomes.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pointers.size()));
  state.counters["ranks"] = quadtrack::mpi::size();
  state.counters["plans_per_second"] = benchmark::Counter(
      static_cast<double>(state.iterations() * static_cast<std::int64_t>(pointers.size())),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PlanEval)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Iterations(40)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
