// Core benchmarks: the leg step against KDL, and the planner.

#include <benchmark/benchmark.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "alloc_counter.hpp"
#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"

namespace {

using namespace quadtrack;

// Slightly different joint angles each iteration so that nothing is hoisted.
Eigen::Vector3d jiggle(const Eigen::Vector3d& home, int i) {
  return home + Eigen::Vector3d::Constant(1e-4 * (i & 15));
}

// The leg step, as the controller computes it at every integration stage:
// FK, Jacobian, sigma_min(J), and the control law qdot = J^+(pdot_d + K e)
// with its damping decision (damped least squares when sigma_min is below the
// threshold). Two pairs, each side producing the same outputs as its peer:
//   BM_LegStep_*        FK + J + sigma_min + controlLaw (qdot and lambda);
//   BM_LegStepNoSigma_* FK + J + qdot = J^-1 K e (no sigma_min, no damping).
// quadtrack's sigma_min is closed form (J's first column is orthogonal to the
// others); KDL has none, so its side takes sigma_min from an SVD of the
// positional block, as KDL's own pseudo-inverse velocity solvers do.

KDL::Chain kdlChain(const LegParams& leg) {
  KDL::Chain chain;
  for (const DhRow& row : dhTable(leg)) {
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                  KDL::Frame::DH(row.a_m, row.alpha_rad, row.d_m, 0.0)));
  }
  return chain;
}

// The solvers are built once, on the finished chain (they size themselves on
// construction).
struct KdlLeg {
  explicit KdlLeg(const LegParams& leg) : chain(kdlChain(leg)) {}
  // FK and the positional 3x3 block of the 6x3 Jacobian.
  void evaluate(const Eigen::Vector3d& q_rad, Eigen::Vector3d* p, Eigen::Matrix3d* J) {
    q.data = q_rad;
    fk.JntToCart(q, frame);
    jac_solver.JntToJac(q, jac);
    *p = Eigen::Vector3d(frame.p.x(), frame.p.y(), frame.p.z());
    *J = jac.data.topRows<3>();
  }
  KDL::Chain chain;
  KDL::ChainFkSolverPos_recursive fk{chain};
  KDL::ChainJntToJacSolver jac_solver{chain};
  KDL::JntArray q{3};
  KDL::Frame frame;
  KDL::Jacobian jac{3};
};

struct StepOutput {
  Eigen::Vector3d qdot_rad_s;
  double sigma_min_m = 0.0;
  double lambda_m = 0.0;
};

StepOutput quadtrackStep(const LegParams& leg, const ControllerParams& params,
                         const Eigen::Vector3d& q, const Eigen::Vector3d& p_d) {
  const LegKinematics kin = legKinematics(leg, q);
  const ControlCommand cmd =
      controlLaw(params, kin.J_HF_q, kin.sigmaMin(), p_d - kin.p_HF, Eigen::Vector3d::Zero());
  return {cmd.qdot_rad_s, kin.sigmaMin(), cmd.lambda_m};
}

// GCC 12 warns that Eigen's fixed-size JacobiSVD may read its singular values
// uninitialised here; they are written by the decomposition (a false positive).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
StepOutput kdlStep(KdlLeg& kdl, const ControllerParams& params, const Eigen::Vector3d& q,
                   const Eigen::Vector3d& p_d) {
  Eigen::Vector3d p;
  Eigen::Matrix3d J;
  kdl.evaluate(q, &p, &J);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(J);
  const double sigma_min = svd.singularValues()(2);
  const ControlCommand cmd = controlLaw(params, J, sigma_min, p_d - p, Eigen::Vector3d::Zero());
  return {cmd.qdot_rad_s, sigma_min, cmd.lambda_m};
}
#pragma GCC diagnostic pop

// The poses of the benchmark: home (well conditioned) and, with range(0) = 1,
// a nearly stretched elbow where sigma_min is below the damping threshold, so
// that the damped branch is what is timed.
Eigen::Vector3d benchPose(const LegParams& leg, int64_t pose) {
  return pose == 0 ? leg.home_rad : Eigen::Vector3d(0.0, 0.3, -0.02);
}

// Both sides must agree before either is timed: the same qdot, sigma_min and
// damping decision.
bool sameOutputs(benchmark::State& state, const LegParams& leg, const ControllerParams& params,
                 KdlLeg& kdl, const Eigen::Vector3d& q, const Eigen::Vector3d& p_d) {
  const StepOutput a = quadtrackStep(leg, params, q, p_d);
  const StepOutput b = kdlStep(kdl, params, q, p_d);
  const bool same = (a.qdot_rad_s - b.qdot_rad_s).norm() <= 1e-9 * (1.0 + a.qdot_rad_s.norm()) &&
                    std::abs(a.sigma_min_m - b.sigma_min_m) <= 1e-12 &&
                    (a.lambda_m > 0.0) == (b.lambda_m > 0.0) &&
                    std::abs(a.lambda_m - b.lambda_m) <= 1e-9;
  if (!same) state.SkipWithError("quadtrack and KDL disagree on this leg step");
  state.counters["sigma_min_m"] = a.sigma_min_m;
  state.counters["damped"] = a.lambda_m > 0.0 ? 1.0 : 0.0;
  return same;
}

// The pair's set-up: the paper leg at benchPose(range(0)) stepping towards the
// paper's crab step target, both sides checked to agree there.
struct LegStepCase {
  LegParams leg = paper::leg();
  ControllerParams params = paper::controller();
  Eigen::Vector3d q0;
  Eigen::Vector3d p_d;
  KdlLeg kdl{leg};
  explicit LegStepCase(int64_t pose)
      : q0(benchPose(leg, pose)),
        p_d(crabStepTarget(footPosition(leg, q0), paper::kStepR_m, paper::kStepBeta_rad)) {}
  bool agrees(benchmark::State& state) { return sameOutputs(state, leg, params, kdl, q0, p_d); }
};

void BM_LegStep_quadtrack(benchmark::State& state) {
  LegStepCase c(state.range(0));
  if (!c.agrees(state)) return;
  int i = 0;
  for (auto _ : state) {
    const StepOutput out = quadtrackStep(c.leg, c.params, jiggle(c.q0, i++), c.p_d);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_LegStep_quadtrack)->ArgName("near_singular")->Arg(0)->Arg(1);

void BM_LegStep_kdl(benchmark::State& state) {
  LegStepCase c(state.range(0));
  if (!c.agrees(state)) return;
  int i = 0;
  for (auto _ : state) {
    const StepOutput out = kdlStep(c.kdl, c.params, jiggle(c.q0, i++), c.p_d);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_LegStep_kdl)->ArgName("near_singular")->Arg(0)->Arg(1);

// The same pair without sigma_min and damping: FK + J + the plain eq. (16).
void BM_LegStepNoSigma_quadtrack(benchmark::State& state) {
  const LegParams leg = paper::leg();
  const ControllerParams params = paper::controller();
  const Eigen::Vector3d p_d =
      crabStepTarget(footPosition(leg, leg.home_rad), paper::kStepR_m, paper::kStepBeta_rad);
  int i = 0;
  for (auto _ : state) {
    const Eigen::Vector3d q = jiggle(leg.home_rad, i++);
    const Eigen::Vector3d p = footPosition(leg, q);
    const Eigen::Matrix3d J = footJacobian(leg, q);
    const Eigen::Vector3d qdot = J.inverse() * (params.K * (p_d - p));
    benchmark::DoNotOptimize(qdot);
  }
}
BENCHMARK(BM_LegStepNoSigma_quadtrack);

void BM_LegStepNoSigma_kdl(benchmark::State& state) {
  const LegParams leg = paper::leg();
  const ControllerParams params = paper::controller();
  KdlLeg kdl(leg);
  const Eigen::Vector3d p_d =
      crabStepTarget(footPosition(leg, leg.home_rad), paper::kStepR_m, paper::kStepBeta_rad);
  int i = 0;
  Eigen::Vector3d p;
  Eigen::Matrix3d J;
  for (auto _ : state) {
    kdl.evaluate(jiggle(leg.home_rad, i++), &p, &J);
    const Eigen::Vector3d qdot = J.inverse() * (params.K * (p_d - p));
    benchmark::DoNotOptimize(qdot);
  }
}
BENCHMARK(BM_LegStepNoSigma_kdl);

// The paper plan: three obstacles, start (0, 0) to goal (8, 8).
void BM_PlanPaper(benchmark::State& state) {
  const Scenario s = paper::scenario();
  const PotentialField field = makeField(s);
  int iterations = 0;
  std::size_t allocs = 0;
  for (auto _ : state) {
    const std::size_t before = bench::allocations();
    PlanResult r = plan(field, s.planner, s.start_W);
    allocs = bench::allocations() - before;
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.path_W.data());
  }
  state.counters["descent_iterations"] = iterations;
  state.counters["allocations_per_plan"] = static_cast<double>(allocs);
}
BENCHMARK(BM_PlanPaper)->Unit(benchmark::kMicrosecond);

// Cost per descent iteration against obstacle count: obstacles far off the
// path (outside Q*) so the path and the iteration count stay the same.
void BM_PlanObstacles(benchmark::State& state) {
  Scenario s = paper::scenario();
  s.obstacles.clear();
  for (int k = 0; k < state.range(0); ++k)
    s.obstacles.push_back(CircleObstacle{Eigen::Vector2d(-20.0 - k, 20.0 + k), 0.25});
  const PotentialField field = makeField(s);
  long total_iterations = 0;
  for (auto _ : state) {
    PlanResult r = plan(field, s.planner, s.start_W);
    total_iterations += r.iterations;
    benchmark::DoNotOptimize(r.path_W.data());
  }
  state.SetComplexityN(state.range(0));
  state.counters["ns_per_iteration"] = benchmark::Counter(
      static_cast<double>(total_iterations), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PlanObstacles)->RangeMultiplier(4)->Range(1, 256)->Complexity(benchmark::oN)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
