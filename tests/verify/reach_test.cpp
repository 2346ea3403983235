#include "quadtrack/verify/reach.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include "quadtrack/common/random.hpp"

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"

using namespace quadtrack;
using namespace quadtrack::verify;
using Eigen::Vector3d;

namespace {
constexpr double kMarchAgreement_m = 1e-4;  // docs/verification.md, "Crab-step reach": 0.1 mm
constexpr double kSolverAgreement_m = 1e-7; // two Ipopt runs of the same problem
constexpr int kRandomLegs = 6;

// A leg with random link lengths, limits and home (within the limits).
LegParams randomLeg(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  LegParams leg;
  leg.a_m = Vector3d(0.01, 0.04, 0.06) + Vector3d(0.03, 0.06, 0.08).cwiseProduct(drawVector<3>(unit, rng));
  for (int i = 0; i < 3; ++i) {
    const double half = (i == 2 ? 2.0 : 1.2) + 0.5 * unit(rng);
    leg.q_min_rad(i) = -half;
    leg.q_max_rad(i) = half;
  }
  // Home with the foot well inside the workspace and a bent knee.
  const Vector3d u = drawVector<3>(unit, rng);
  leg.home_rad = Vector3d(0.4 * (u(0) - 0.5), 0.3 + 0.6 * u(1), -1.2 - 0.8 * u(2));
  return leg;
}

void checkAgainstMarch(const LegParams& leg, const ReachParams& params) {
  const ReachEnvelope env = reachEnvelope(leg, params);
  REQUIRE(env.directions.size() == static_cast<std::size_t>(params.directions));
  CHECK(env.failures == 0);
  double worst = 0.0;
  for (const DirectionReach& d : env.directions) {
    CHECK_MESSAGE(d.solve.usable, "beta = " << d.beta_rad << ": " << d.solve.status);
    const double march = marchReach(leg, d.beta_rad, params.sigma_min_m);
    worst = std::max(worst, std::abs(d.r_max_m - march));
    CHECK_MESSAGE(std::abs(d.r_max_m - march) <= kMarchAgreement_m,
                  "beta = " << d.beta_rad << ": Ipopt " << d.r_max_m << ", march " << march);
  }
  MESSAGE("largest |Ipopt - march| = " << worst << " m");
}
}  // namespace

TEST_CASE("the Ipopt envelope of the paper's leg agrees with the brute-force IK march within 0.1 mm") {
  ReachParams params;
  checkAgainstMarch(paper::leg(), params);
}

TEST_CASE("with a sigma_min bound the envelope shrinks and still agrees with the march") {
  const LegParams leg = paper::leg();
  ReachParams params;
  params.directions = 36;
  const double free_min = reachEnvelope(leg, params).min_r_max_m;
  for (double S : {0.01, 0.03}) {
    params.sigma_min_m = S;
    checkAgainstMarch(leg, params);
    CHECK(reachEnvelope(leg, params).min_r_max_m < free_min);
  }
}

TEST_CASE("random legs: the envelope agrees with the march within 0.1 mm") {
  std::mt19937_64 rng(20261212);
  ReachParams params;
  params.directions = 24;
  for (int k = 0; k < kRandomLegs; ++k) {
    const LegParams leg = randomLeg(rng);
    CAPTURE(leg.a_m.transpose());
    CAPTURE(leg.home_rad.transpose());
    checkAgainstMarch(leg, params);
  }
}

TEST_CASE("the paper leg's envelope: towards -x the step ends where theta1 reaches its limit") {
  // Behind the hip the foot would need theta1 beyond -pi/2 (or turned by pi,
  // another IK branch): the step ends on the plane x = 0 of the hip frame.
  const LegParams leg = paper::leg();
  const double x0 = footPosition(leg, leg.home_rad).x();
  ReachParams params;
  for (double beta : {4.2, 4.5, 5.0}) {
    const std::vector<DirectionReach> d = reachInDirections(leg, params, {beta});
    REQUIRE(d[0].solve.usable);
    CHECK(d[0].r_max_m == doctest::Approx(x0 / -std::sin(beta)).epsilon(1e-6));
  }
}

TEST_CASE("warm and cold starts give the same envelope and warm needs fewer iterations") {
  const LegParams leg = paper::leg();
  ReachParams warm;
  warm.directions = 24;
  ReachParams cold = warm;
  cold.warm_start = false;
  const ReachEnvelope a = reachEnvelope(leg, warm), b = reachEnvelope(leg, cold);
  for (std::size_t k = 0; k < a.directions.size(); ++k)
    CHECK(std::abs(a.directions[k].r_max_m - b.directions[k].r_max_m) <= kSolverAgreement_m);
  CHECK(a.iterations < b.iterations);
  CHECK(a.directions[1].warm_started);
  CHECK_FALSE(b.directions[1].warm_started);
}

TEST_CASE("an Ipopt failure is reported for its direction and does not stop the others") {
  const LegParams leg = paper::leg();
  ReachParams params;
  params.directions = 12;
  params.max_iterations = 4;  // enough for some warm starts, not for the cold ones
  const ReachEnvelope env = reachEnvelope(leg, params);
  REQUIRE(env.directions.size() == 12);
  CHECK(env.failures > 0);
  int solved = 0;
  for (const DirectionReach& d : env.directions) {
    if (d.solve.usable) {
      ++solved;
      CHECK(std::abs(d.r_max_m - marchReach(leg, d.beta_rad, 0.0)) <= kMarchAgreement_m);
    } else {
      CHECK(std::isnan(d.r_max_m));
      CHECK(d.solve.status == "Maximum_Iterations_Exceeded");
    }
  }
  CHECK(solved + env.failures == 12);
}

TEST_CASE("a robot's envelope is the minimum over its legs, each in its own hip frame") {
  const LegParams leg = paper::leg();
  RobotParams robot;
  robot.legs.push_back(RobotLeg{"a", Vector3d(0.1, 0.1, 0.0), 0.0, leg});
  robot.legs.push_back(RobotLeg{"b", Vector3d(0.1, -0.1, 0.0), M_PI / 2, leg});
  ReachParams params;
  params.directions = 8;
  std::vector<ReachEnvelope> per_leg;
  const ReachEnvelope env = reachEnvelope(robot, params, &per_leg);
  const ReachEnvelope single = reachEnvelope(leg, params);
  REQUIRE(per_leg.size() == 2);
  for (int k = 0; k < 8; ++k) {
    const double beta = 2.0 * M_PI * k / 8;
    // Leg b's hip frame is turned by pi/2: body direction beta is beta + pi/2 there.
    const double r_b = single.directions[static_cast<std::size_t>((k + 2) % 8)].r_max_m;
    const double r_a = single.directions[static_cast<std::size_t>(k)].r_max_m;
    CHECK(env.directions[static_cast<std::size_t>(k)].beta_rad == doctest::Approx(beta));
    CHECK(std::abs(per_leg[1].directions[static_cast<std::size_t>(k)].r_max_m - r_b) <= kSolverAgreement_m);
    CHECK(std::abs(env.directions[static_cast<std::size_t>(k)].r_max_m - std::min(r_a, r_b)) <=
          kSolverAgreement_m);
    CHECK(env.directions[static_cast<std::size_t>(k)].leg == (r_a <= r_b ? 0 : 1));
  }
}

TEST_CASE("the nearest reachable point: a reachable point is itself, a far one is on the stretched leg") {
  const LegParams leg = paper::leg();
  const Vector3d q(0.3, 0.4, -1.1);
  const NearestPoint inside = nearestReachable(leg, footPosition(leg, q));
  CHECK(inside.reachable);
  CHECK(inside.distance_m <= NearestPoint::kReachableTolerance_m);
  CHECK((footPosition(leg, inside.q_rad) - footPosition(leg, q)).norm() <= 1e-7);
  CHECK(withinLimits(leg, inside.q_rad));

  // Straight out along +x: the nearest point is the stretched leg, (a1+a2+a3, 0, 0).
  const NearestPoint far = nearestReachable(leg, Vector3d(0.5, 0.0, 0.0));
  CHECK_FALSE(far.reachable);
  CHECK(far.distance_m == doctest::Approx(0.5 - leg.a_m.sum()).epsilon(1e-6));
  CHECK((far.nearest_H - Vector3d(leg.a_m.sum(), 0.0, 0.0)).norm() < 1e-6);
}

TEST_CASE("with sigma_min the nearest point keeps away from the singular stretched leg") {
  const LegParams leg = paper::leg();
  const double S = 0.02;
  const Vector3d stretched = footPosition(leg, Vector3d::Zero());
  const NearestPoint n = nearestReachable(leg, stretched, S);
  CHECK_FALSE(n.reachable);
  CHECK(n.sigma_min_m >= S * (1.0 - 1e-6));
  CHECK(n.distance_m > 0.0);
  CHECK(nearestReachable(leg, stretched).reachable);
}

TEST_CASE("planned steps are checked at their own direction and the worst is the largest overshoot") {
  const LegParams leg = paper::leg();
  const RobotParams robot = singleLegRobot(leg);
  ReachParams params;
  const double beta = 0.7;
  const double r_max = reachInDirections(leg, params, {beta})[0].r_max_m;
  const std::vector<Eigen::Vector2d> steps = {{0.02, beta}, {r_max + 0.01, beta}, {0.02, -2.0},
                                              {r_max + 0.02, beta}, {0.0, 1.0}};
  const StepCheckResult r = checkSteps(robot, params, steps);
  REQUIRE(r.steps.size() == steps.size());
  CHECK(r.violations == 2);
  CHECK(r.worst == std::optional<int>(3));
  CHECK(r.steps[3].margin_m == doctest::Approx(-0.02).epsilon(1e-6));
  CHECK_FALSE(r.steps[0].violation);
  CHECK(r.steps[2].r_max_m == doctest::Approx(marchReach(leg, -2.0, 0.0)).epsilon(1e-3));
  CHECK_THROWS_AS(checkSteps(robot, params, {{-0.01, 0.0}}), ParamError);
}

TEST_CASE("bad reach parameters and a sigma_min above home's are rejected with their key") {
  const LegParams leg = paper::leg();
  ReachParams params;
  params.directions = 0;
  CHECK_THROWS_WITH(reachEnvelope(leg, params), doctest::Contains("directions"));
  params = ReachParams{};
  params.sigma_min_m = -1.0;
  CHECK_THROWS_WITH(reachEnvelope(leg, params), doctest::Contains("key 'sigma_min'"));
  params.sigma_min_m = 0.05;  // home's sigma_min is 0.036 m/rad
  CHECK_THROWS_WITH(reachEnvelope(leg, params), doctest::Contains("sigma_min(J) at home"));
  LegParams bad = leg;
  bad.home_rad(1) = 2.0;
  CHECK_THROWS_WITH(reachEnvelope(bad, ReachParams{}), doctest::Contains("leg.home[1]"));
}
