#include "quadtrack/verify/lyapunov.hpp"

#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include "quadtrack/common/random.hpp"

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;
using namespace quadtrack::verify;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {
constexpr int kSolverCases = 25;         // property cases that each run the verifier
constexpr int kStatesPerCase = 60;       // random states checked per such case
constexpr double kRk4RatioTol = 1e-9;    // RK4 at dt = 1 ms against exp(-2 k dt)

// Random SPD K with eigenvalues in [lo, hi] and random eigenvectors.
Matrix3d randomSpd(double lo, double hi) {
  Matrix3d A;
  for (int i = 0; i < 9; ++i) A(i / 3, i % 3) = *rc::gen::inRange(-1000, 1001) / 1000.0;
  const Eigen::HouseholderQR<Matrix3d> qr(A + 1e-3 * Matrix3d::Identity());
  const Matrix3d Q = qr.householderQ();
  Vector3d lambda;
  for (int i = 0; i < 3; ++i) lambda(i) = lo + (hi - lo) * (*rc::gen::inRange(0, 1001) / 1000.0);
  return Q * lambda.asDiagonal() * Q.transpose();
}

Vector3d randomAngles(const LegParams& leg) {
  Vector3d q;
  for (int i = 0; i < 3; ++i)
    q(i) = leg.q_min_rad(i) +
           (leg.q_max_rad(i) - leg.q_min_rad(i)) * (*rc::gen::inRange(0, 10001) / 10000.0);
  return q;
}

// A random state of the region (q with sigma_min >= S, |e| <= radius), from a
// plain generator: rejection loops must not draw from rapidcheck, whose
// shrinking replays the same values.
void randomState(const LegParams& leg, const LyapunovRegion& region, std::mt19937_64& rng,
                 Vector3d* q, Vector3d* p_d) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  do {
    for (int i = 0; i < 3; ++i)
      (*q)(i) = leg.q_min_rad(i) + (leg.q_max_rad(i) - leg.q_min_rad(i)) * unit(rng);
  } while (legKinematics(leg, *q).sigmaMin() < region.sigma_min_m);
  Vector3d e;
  do {
    e = 2.0 * drawVector<3>(unit, rng) - Vector3d::Ones();
  } while (e.norm() > 1.0 || e.norm() < 1e-3);
  *p_d = footPosition(leg, *q) + region.radius_m * e;
}

LyapunovSearch smallSearch() {
  LyapunovSearch s;
  s.samples = 400;
  s.starts = 6;
  s.max_evaluations = 400;
  s.jobs = 1;
  return s;
}

// The part of the region where the paper's argument applies: J well
// conditioned (no damping) and no joint clamped by the step.
LyapunovRegion provenRegion() {
  LyapunovRegion r;
  r.sigma_min_m = 0.01;  // above the default damping threshold, 0.005
  r.exclude_clamped = true;
  return r;
}
}  // namespace

TEST_CASE("the continuous law decreases V for random SPD K and random reachable targets") {
  const LegParams leg = paper::leg();
  quadtrack::test::checkProperty("Vdot < 0 (and = -e^T K^2 e without damping)", [&leg] {
    ControllerParams params;
    params.K = randomSpd(0.5, 30.0);
    const Vector3d q = randomAngles(leg);
    RC_PRE(legKinematics(leg, q).sigmaMin() > 1e-4);
    const Vector3d p_d = footPosition(leg, randomAngles(leg));  // reachable
    const LyapunovState s = evaluateState(leg, params, q, p_d);
    RC_PRE(s.e_H.norm() > 1e-6);
    RC_ASSERT(s.vdot < 0.0);
    if (s.lambda_m == 0.0) {
      const double closed_form = -s.e_H.dot(params.K * params.K * s.e_H);  // eqs. (15)-(16)
      RC_ASSERT(std::abs(s.vdot - closed_form) <= 1e-9 * std::abs(closed_form));
    }
  });
}

TEST_CASE("the discrete step decreases V for every dt below the bound the verifier reports") {
  const LegParams leg = paper::leg();
  const LyapunovRegion region = provenRegion();
  quadtrack::test::checkPropertyCases("V(e_k+1) < V(e_k) for dt < max_dt", kSolverCases, [&] {
    ControllerParams params;
    params.K = randomSpd(1.0, 40.0);
    params.integrator = *rc::gen::inRange(0, 2) == 0 ? Integrator::kEuler : Integrator::kRk4;
    params.dt_s = 0.01;
    const MaxDtResult bound = findMaxDt(leg, params, region, smallSearch());
    RC_ASSERT(bound.max_dt_s.has_value());
    std::mt19937_64 rng(static_cast<std::uint64_t>(*rc::gen::inRange(0, 1 << 30)));
    for (int k = 0; k < kStatesPerCase; ++k) {
      params.dt_s = *bound.max_dt_s * std::uniform_real_distribution<double>(0.05, 0.95)(rng);
      Vector3d q, p_d;
      randomState(leg, region, rng, &q, &p_d);
      const LyapunovState s = evaluateState(leg, params, q, p_d);
      if (s.clamped) continue;  // outside the region
      RC_ASSERT(s.V_after < s.V_before);
    }
  });
}

TEST_CASE("the verifier finds the violation of explicit Euler when dt lambda_max(K) > 2") {
  const LegParams leg = paper::leg();
  const LyapunovRegion region = provenRegion();
  quadtrack::test::checkPropertyCases("Euler, dt lambda_max > 2: violated", kSolverCases, [&] {
    ControllerParams params;
    params.K = randomSpd(1.0, 40.0);
    params.integrator = Integrator::kEuler;
    const double lambda_max = Eigen::SelfAdjointEigenSolver<Matrix3d>(params.K).eigenvalues()(2);
    params.dt_s = (*rc::gen::inRange(2050, 3500) / 1000.0) / lambda_max;
    const LyapunovReport r = verifyLyapunov(leg, params, region, smallSearch());
    RC_ASSERT(!r.holds);
    RC_ASSERT(r.worst.has_value());
    RC_ASSERT(r.worst->ratio >= 1.0);
    RC_ASSERT(r.worst->cause == DecreaseCause::kIntegration);
    RC_ASSERT(!r.worst->clamped);
  });
}

TEST_CASE("with K = kI, RK4 at 1 ms and no damping or clamping, the worst ratio is exp(-2 k dt)") {
  const LegParams leg = paper::leg();
  ControllerParams params = paper::controller();  // K = 5 I, RK4, dt = 1 ms
  LyapunovSearch search = smallSearch();
  search.samples = 5000;
  const LyapunovReport r = verifyLyapunov(leg, params, provenRegion(), search);
  CHECK(r.holds);
  CHECK(r.sampling_violations == 0);
  CHECK(r.worst_ratio == doctest::Approx(std::exp(-2.0 * 5.0 * 1e-3)).epsilon(kRk4RatioTol));
  CHECK(r.continuous_worst_rate == doctest::Approx(-10.0).epsilon(1e-9));  // -2 k
  CHECK(r.excluded > 0);
}

TEST_CASE("over all joint configurations the verifier shows the violation at a joint limit") {
  const LegParams leg = paper::leg();
  const LyapunovReport r = verifyLyapunov(leg, paper::controller(), LyapunovRegion{}, smallSearch());
  CHECK_FALSE(r.holds);
  REQUIRE(r.worst.has_value());
  CHECK(r.worst->V_after >= r.worst->V_before);
  CHECK(r.worst->clamped);
  CHECK(r.worst->cause == DecreaseCause::kJointLimit);
  CHECK(withinLimits(leg, r.worst->q_next_rad));
}

TEST_CASE("at the singular stretched leg the damped law cannot move a target straight out") {
  // J's x row vanishes at q = 0: e along +x lies in null(J^T), qdot = 0, V stays.
  const LegParams leg = paper::leg();
  const Vector3d q = Vector3d::Zero();
  const LyapunovState s =
      evaluateState(leg, paper::controller(), q, footPosition(leg, q) + Vector3d(0.01, 0.0, 0.0));
  CHECK(s.ratio == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(s.cause == DecreaseCause::kSingularJacobian);
  CHECK(s.lambda_m > 0.0);
  CHECK(s.vdot == doctest::Approx(0.0));
}

TEST_CASE("the largest dt is bracketed: decrease holds just below it and fails just above") {
  const LegParams leg = paper::leg();
  ControllerParams params = paper::controller();
  params.integrator = Integrator::kEuler;
  const LyapunovSearch search = smallSearch();
  const MaxDtResult m = findMaxDt(leg, params, provenRegion(), search);
  REQUIRE(m.max_dt_s.has_value());
  CHECK(*m.max_dt_s < 2.0 / 5.0);  // at most the linear bound dt k < 2
  CHECK(m.violated_dt_s / *m.max_dt_s - 1.0 <= 2.0 * MaxDtResult::kRelativePrecision);
  params.dt_s = 0.99 * *m.max_dt_s;
  CHECK(verifyLyapunov(leg, params, provenRegion(), search).holds);
  params.dt_s = 1.01 * m.violated_dt_s;
  CHECK_FALSE(verifyLyapunov(leg, params, provenRegion(), search).holds);
}

TEST_CASE("when joint limits break the decrease at every dt there is no max dt") {
  LyapunovSearch search = smallSearch();
  search.samples = 100;
  const MaxDtResult m = findMaxDt(paper::leg(), paper::controller(), LyapunovRegion{}, search);
  CHECK_FALSE(m.max_dt_s.has_value());
  REQUIRE(m.violation.has_value());
  CHECK(m.violation->cause == DecreaseCause::kJointLimit);
  CHECK(m.note.find("joint_limit") != std::string::npos);
}

TEST_CASE("the result does not depend on the number of threads") {
  const LegParams leg = paper::leg();
  LyapunovSearch one = smallSearch();
  one.samples = 20000;  // several chunks
  LyapunovSearch two = one;
  two.jobs = 2;
  const LyapunovReport a = verifyLyapunov(leg, paper::controller(), LyapunovRegion{}, one);
  const LyapunovReport b = verifyLyapunov(leg, paper::controller(), LyapunovRegion{}, two);
  CHECK(a.worst_ratio == b.worst_ratio);
  CHECK(a.sampling_violations == b.sampling_violations);
  CHECK(a.sampling_worst_ratio == b.sampling_worst_ratio);
}

TEST_CASE("bad verifier inputs name their key") {
  const LegParams leg = paper::leg();
  ControllerParams params = paper::controller();
  LyapunovSearch search = smallSearch();
  search.samples = 0;
  CHECK_THROWS_WITH(verifyLyapunov(leg, params, {}, search), doctest::Contains("samples"));
  LyapunovRegion region;
  region.radius_m = -0.01;
  CHECK_THROWS_WITH(verifyLyapunov(leg, params, region, smallSearch()), doctest::Contains("key 'radius'"));
  region = LyapunovRegion{};
  region.sigma_min_m = 1.0;  // no configuration reaches it
  CHECK_THROWS_WITH(verifyLyapunov(leg, params, region, smallSearch()),
                    doctest::Contains("key 'sigma_min'"));
  // A step so long that every state clamps a joint: with --exclude-clamped
  // nothing is left to check, which is not a "holds".
  ControllerParams huge_dt = params;
  huge_dt.dt_s = 1e6;
  region = LyapunovRegion{};
  region.exclude_clamped = true;
  CHECK_THROWS_WITH(verifyLyapunov(leg, huge_dt, region, smallSearch()),
                    doctest::Contains("exclude_clamped"));
  params.K(0, 0) = -1.0;
  CHECK_THROWS_WITH(verifyLyapunov(leg, params, {}, smallSearch()), doctest::Contains("controller.K"));
}
