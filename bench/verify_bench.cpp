// Verification benchmarks: the 72-direction reach envelope by Ipopt (warm and
// cold starts) beside its brute-force peer, the IK march; the Lyapunov
// falsifier's sampling (10^6 samples, no optimisation) on 1 and 2 threads; the
// certificate search's boxes per second on 1 and 2 threads beside its peer,
// the same step evaluated at single states.

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "quadtrack/paper/paper.hpp"
#include "quadtrack/verify/certify.hpp"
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

// The falsifier's sampling alone (starts = 0, so no optimisation time): 10^6
// states of the paper's leg and controller, on `arg` threads.
void BM_VerifyLyapunov_1e6(benchmark::State& state) {
  const LegParams leg = paper::leg();
  const ControllerParams params = paper::controller();
  LyapunovSearch search;
  search.samples = 1000000;
  search.starts = 0;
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

// The paper's leg on a patch of joint space around home (tests/data/verify/leg_patch.yaml).
LegParams patchLeg() {
  LegParams leg = paper::leg();
  leg.q_min_rad = Eigen::Vector3d(-0.2, 0.55, -2.5);
  leg.q_max_rad = Eigen::Vector3d(0.2, 0.95, -2.1);
  return leg;
}

// The certificate search, 20000 boxes at a margin it cannot finish (G =
// 0.0099), on `arg` threads: boxes per second (each box: one enclosure of the
// step, and for an undecided box a centre probe and 12 trial enclosures).
void BM_CertifyBoxes_2e4(benchmark::State& state) {
  CertifyRegion region;
  region.sigma_min_m = 0.01;
  region.exclude_clamped = true;
  region.margin = 0.0099;
  CertifySearch search;
  // The box set of the figures in docs/benchmarks.md: with RK4's cancelling
  // form the patch's six roots are proved at once even at G = 0.0099.
  search.cancelling_form = false;
  search.max_boxes = 20000;
  search.jobs = static_cast<int>(state.range(0));
  CertifyReport report;
  for (auto _ : state) {
    report = certifyLyapunov(patchLeg(), paper::controller(), region, search);
    benchmark::DoNotOptimize(report.proved);
  }
  state.counters["boxes_per_second"] = benchmark::Counter(
      static_cast<double>(report.total), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CertifyBoxes_2e4)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Certifies once per iteration; the tree's boxes are the counter "boxes", and
// a verdict other than certified is the benchmark's error (false).
bool certifyOrSkip(benchmark::State& state, const LegParams& leg, const ControllerParams& controller,
                   const CertifyRegion& region, const CertifySearch& search) {
  CertifyReport report;
  for (auto _ : state) {
    report = certifyLyapunov(leg, controller, region, search);
    benchmark::DoNotOptimize(report.proved);
  }
  if (report.verdict != Verdict::kCertified) {
    state.SkipWithError((std::string("verdict ") + verdictName(report.verdict)).c_str());
    return false;
  }
  state.counters["boxes"] = static_cast<double>(report.total);
  return true;
}

// The reference case end to end (docs/benchmarks.md, BM_Certify_paper_leg): the paper leg on its whole joint box (sigma_min
// >= 0.01, |e| <= 2 cm, clamped states excluded, K = 5 I, RK4, dt = 1 ms),
// `arg` threads, once. An error unless the verdict is certified.
void BM_Certify_paper_leg(benchmark::State& state) {
  CertifyRegion region;
  region.sigma_min_m = 0.01;
  region.radius_m = 0.02;
  region.exclude_clamped = true;
  CertifySearch search;
  search.jobs = static_cast<int>(state.range(0));
  if (!certifyOrSkip(state, paper::leg(), paper::controller(), region, search)) return;
  state.counters["boxes_per_second"] = benchmark::Counter(
      state.counters["boxes"].value, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Certify_paper_leg)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// Large steps (dt = 0.09 s) on +-0.01 rad around home, certified with the
// affine form (arg 1) and without it (arg 0, the peer: the mean-value and
// direct forms alone); an error unless certified. The tree's boxes are a
// counter, so the two rows give the box ratio and the time ratio of one run.
void BM_Certify_large_step(benchmark::State& state) {
  LegParams leg = paper::leg();
  leg.q_min_rad = leg.home_rad - Eigen::Vector3d::Constant(0.01);
  leg.q_max_rad = leg.home_rad + Eigen::Vector3d::Constant(0.01);
  ControllerParams controller = paper::controller();
  controller.dt_s = 0.09;
  CertifyRegion region;
  region.sigma_min_m = 0.01;
  region.exclude_clamped = true;
  CertifySearch search;
  search.jobs = 1;
  search.affine_form = state.range(0) != 0;
  certifyOrSkip(state, leg, controller, region, search);
}
BENCHMARK(BM_Certify_large_step)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

// RK4's cancelling form (arg 1) against the search without it (arg 0, the
// peer): the patch at dt = 0.04 s with the rotation symmetry, one thread; an
// error unless certified. The tree's boxes are a counter.
void BM_Certify_cancelling(benchmark::State& state) {
  ControllerParams controller = paper::controller();
  controller.dt_s = 0.04;
  CertifyRegion region;
  region.sigma_min_m = 0.01;
  region.exclude_clamped = true;
  CertifySearch search;
  search.jobs = 1;
  search.rotation_symmetry = true;
  search.cancelling_form = state.range(0) != 0;
  certifyOrSkip(state, patchLeg(), controller, region, search);
}
BENCHMARK(BM_Certify_cancelling)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

// The peer: the same step at 20000 single states of the patch (evaluateState,
// the falsifier's evaluation), one thread.
void BM_CertifyPeer_PointSteps_2e4(benchmark::State& state) {
  const LegParams leg = patchLeg();
  const ControllerParams params = paper::controller();
  double worst = 0.0;
  for (auto _ : state) {
    worst = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const double t = k / 20000.0;
      const Eigen::Vector3d q(-0.2 + 0.4 * t, 0.55 + 0.4 * std::fmod(7.0 * t, 1.0),
                              -2.5 + 0.4 * std::fmod(13.0 * t, 1.0));
      const Eigen::Vector3d e = 0.01 * Eigen::Vector3d(std::cos(20 * t), std::sin(20 * t), 0.5);
      worst = std::max(worst, evaluateState(leg, params, q, footPosition(leg, q) + e).ratio);
    }
    benchmark::DoNotOptimize(worst);
  }
  state.counters["states_per_second"] =
      benchmark::Counter(20000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CertifyPeer_PointSteps_2e4)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
