// Ge and Cui's modified repulsion (FieldParams::repulsion = kGeCui).

#include <doctest/doctest.h>

#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/field/potential_field.hpp"
#include "support/finite_diff.hpp"

using namespace quadtrack;
using Eigen::Vector2d;

namespace {
constexpr double kGradTol = 1e-6;  // relative, central differences of U
constexpr double kHessTol = 1e-6;  // relative, central differences of grad U

FieldParams geCui(double n) {
  FieldParams p;
  p.repulsion = Repulsion::kGeCui;
  p.ge_cui_n = n;
  return p;
}
}  // namespace

TEST_CASE("Ge-Cui repulsion is the FIRAS term times |p - goal|^n") {
  const Vector2d goal(3, 0);
  const std::vector<CircleObstacle> obstacles{{Vector2d(2.4, 0.5), 0.2}};
  const PotentialField firas(FieldParams{}, goal, obstacles);
  const PotentialField ge_cui(geCui(2.0), goal, obstacles);
  const PotentialField no_obstacle(FieldParams{}, goal, {});
  const Vector2d p(2.0, 0.2);
  const double rep_firas = firas.evaluate(p).value - no_obstacle.evaluate(p).value;
  const double rep_ge_cui = ge_cui.evaluate(p).value - no_obstacle.evaluate(p).value;
  CHECK(rep_firas > 0.0);
  CHECK(rep_ge_cui == doctest::Approx(rep_firas * (p - goal).squaredNorm()).epsilon(1e-12));
}

TEST_CASE("Ge-Cui gradient and Hessian match central differences for several exponents") {
  const Vector2d goal(3, 0.1);
  const std::vector<CircleObstacle> obstacles{{Vector2d(2.4, 0.5), 0.2}, {Vector2d(1.5, -0.4), 0.3}};
  for (double n : {0.5, 1.0, 2.0, 3.0}) {
    CAPTURE(n);
    const PotentialField f(geCui(n), goal, obstacles);
    for (const Vector2d& p : {Vector2d(2.0, 0.2), Vector2d(2.9, 0.6), Vector2d(1.1, 0.3)}) {
      CAPTURE(p.transpose());
      const FieldSample s = f.evaluate(p);
      REQUIRE(s.valid);
      const Vector2d fd =
          test::centralGradient<2>([&](const Vector2d& q) { return f.evaluate(q).value; }, p);
      CHECK((s.gradient - fd).norm() <= kGradTol * (1.0 + s.gradient.norm()));
      const Eigen::Matrix2d fdh = test::centralJacobian<2, 2>(
          [&](const Vector2d& q) { return f.evaluate(q).gradient; }, p);
      CHECK((s.hessian - fdh).norm() <= kHessTol * (1.0 + s.hessian.norm()));
      Vector2d g;
      REQUIRE(f.gradient(p, &g));
      CHECK((g - s.gradient).norm() <= 1e-14 * (1.0 + g.norm()));
    }
  }
}

TEST_CASE("a goal 0.2 m from an obstacle is the minimum of U with Ge-Cui, not with FIRAS") {
  const Vector2d goal(5, 0);
  const std::vector<CircleObstacle> obstacles{{Vector2d(5.5, 0), 0.3}};  // 0.2 m from the goal
  Vector2d g;
  REQUIRE(PotentialField(FieldParams{}, goal, obstacles).gradient(goal, &g));
  CHECK(g.norm() > 1.0);  // FIRAS pushes away from the goal itself
  REQUIRE(PotentialField(geCui(2.0), goal, obstacles).gradient(goal, &g));
  CHECK(g.norm() == 0.0);
}

TEST_CASE("a Ge-Cui exponent out of range is a ParamError naming planner.ge_cui_n") {
  for (double n : {0.0, -1.0, kGeCuiMaxN * 2, std::nan("")}) {
    CHECK_THROWS_WITH_AS(PotentialField(geCui(n), Vector2d(1, 1), {}),
                         doctest::Contains("planner.ge_cui_n"), ParamError);
  }
}
