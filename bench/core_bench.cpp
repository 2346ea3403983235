// Core benchmarks: the leg step against KDL, and the planner.

#include <benchmark/benchmark.h>

#include <Eigen/LU>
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

// FK + Jacobian (with singular values) + one evaluation of the control law
// (a 3x3 solve), for the paper leg.
void BM_LegStep_quadtrack(benchmark::State& state) {
  const LegParams leg = paper::leg();
  const ControllerParams params = paper::controller();
  const Eigen::Vector3d p_d =
      crabStepTarget(footPosition(leg, leg.home_rad), paper::kStepR_m, paper::kStepBeta_rad);
  int i = 0;
  for (auto _ : state) {
    const Eigen::Vector3d q = jiggle(leg.home_rad, i++);
    const LegKinematics kin = legKinematics(leg, q);
    const ControlCommand cmd =
        controlLaw(params, kin.J_HF_q, kin.sigmaMin(), p_d - kin.p_HF, Eigen::Vector3d::Zero());
    benchmark::DoNotOptimize(cmd.qdot_rad_s);
  }
}
BENCHMARK(BM_LegStep_quadtrack);

// The same computation with KDL: FK and Jacobian solvers built once, the
// positional 3x3 block of the 6x3 Jacobian solved with the same LU.
void BM_LegStep_kdl(benchmark::State& state) {
  const LegParams leg = paper::leg();
  const ControllerParams params = paper::controller();
  KDL::Chain chain;
  for (const DhRow& row : dhTable(leg)) {
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                  KDL::Frame::DH(row.a_m, row.alpha_rad, row.d_m, 0.0)));
  }
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac_solver(chain);
  KDL::JntArray q(3);
  KDL::Frame frame;
  KDL::Jacobian jac(3);
  const Eigen::Vector3d p_d =
      crabStepTarget(footPosition(leg, leg.home_rad), paper::kStepR_m, paper::kStepBeta_rad);
  int i = 0;
  for (auto _ : state) {
    q.data = jiggle(leg.home_rad, i++);
    fk.JntToCart(q, frame);
    jac_solver.JntToJac(q, jac);
    const Eigen::Vector3d p(frame.p.x(), frame.p.y(), frame.p.z());
    const Eigen::Matrix3d J = jac.data.topRows<3>();
    const Eigen::Vector3d qdot = J.inverse() * (params.K * (p_d - p));
    benchmark::DoNotOptimize(qdot);
  }
}
BENCHMARK(BM_LegStep_kdl);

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
