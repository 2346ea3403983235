// Verification benchmarks: the 72-direction reach envelope by Ipopt (warm and
// cold starts) beside its brute-force peer, the IK march; the Lyapunov
// verifier with 10^6 samples on 2 threads.

#include <benchmark/benchmark.h>

#include <cmath>

#include "quadtrack/paper/paper.hpp"
#include "quadtrack/verify/lyapunov.hpp"
#include "quadtrack/verify/reach.hpp"

namespace {

using namespace quadtrack;
using namespace quadtrack::verify;

constexpr int kDirections = 72;

// The whole envelope of the paper's leg; arg 1 = warm start from the
// neighbour direction, 0 = every direction cold.
void BM_ReachEnvelope_72(benchmark::State& state) {
  const LegParams leg = paper::leg();
  ReachParams params;
  params.directions = kDirections;
  params.warm_start = state.range(0) == 1;
  ReachEnvelope env;
  for (auto _ : state) {
    env = reachEnvelope(leg, params);
    benchmark::DoNotOptimize(env.min_r_max_m);
  }
  state.counters["ipopt_iterations_per_direction"] =
      static_cast<double>(env.iterations) / kDirections;
  state.counters["failures"] = env.failures;
  state.SetLabel(params.warm_start ? "warm" : "cold");
}
BENCHMARK(BM_ReachEnvelope_72)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// The peer: r_max by marching along each segment with the analytic IK (0.1 mm
// steps, then bisection to 10 nm), the reference the tests compare with.
void BM_ReachMarch_72(benchmark::State& state) {
  const LegParams leg = paper::leg();
  double sum = 0.0;
  for (auto _ : state) {
    sum = 0.0;
    for (int k = 0; k < kDirections; ++k) sum += marchReach(leg, 2.0 * M_PI * k / kDirections, 0.0);
    benchmark::DoNotOptimize(sum);
  }
}
BENCHMARK(BM_ReachMarch_72)->Unit(benchmark::kMillisecond);

// verify lyapunov with 10^6 samples and the default 32 optimisation starts
// (plus the probes), on `arg` threads, the paper's leg and controller.
void BM_VerifyLyapunov_1e6(benchmark::State& state) {
  const LegParams leg = paper::leg();
  const ControllerParams params = paper::controller();
  LyapunovSearch search;
  search.samples = 1000000;
  search.jobs = static_cast<int>(state.range(0));
  LyapunovReport report;
  for (auto _ : state) {
    report = verifyLyapunov(leg, params, LyapunovRegion{}, search);
    benchmark::DoNotOptimize(report.worst_ratio);
  }
  state.counters["samples_per_second"] = benchmark::Counter(
      static_cast<double>(search.samples), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_VerifyLyapunov_1e6)->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
