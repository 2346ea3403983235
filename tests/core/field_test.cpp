#include "quadtrack/field/potential_field.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "support/finite_diff.hpp"
#include "support/rc_doctest.hpp"

using quadtrack::CircleObstacle;
using quadtrack::FieldParams;
using quadtrack::FieldSample;
using quadtrack::PotentialField;
using Eigen::Vector2d;

namespace {

constexpr double kGradientTol = 1e-6;  // relative, central differences on smooth U
constexpr double kHessianTol = 1e-5;

PotentialField paperLikeField() {
  return PotentialField(FieldParams{}, Vector2d(8, 8),
                        {CircleObstacle{Vector2d(1, 3), 0.25}, CircleObstacle{Vector2d(5, 7), 0.0},
                         CircleObstacle{Vector2d(4, 3.8), 0.5}});
}

double relError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

// Points where U is smooth: away from the Q* and d*_goal switches (where the
// Hessian jumps) and outside every obstacle.
bool awayFromSwitches(const PotentialField& f, const Vector2d& p) {
  for (const CircleObstacle& o : f.obstacles()) {
    const double d = (p - o.center_W).norm() - o.radius_m;
    if (d < 0.05 || std::abs(d - f.params().q_star_m) < 1e-3) return false;
  }
  return std::abs((p - f.goal()).norm() - f.params().d_goal_star_m) > 1e-3;
}

}  // namespace

TEST_CASE("attractive potential is quadratic within d*_goal and conic beyond, eqs (6)-(7)") {
  const FieldParams params{0.1, 2.0, 1.5, 3.0};
  const PotentialField field(params, Vector2d(1, 1), {});
  const FieldSample near = field.evaluate(Vector2d(2, 1));  // distance 1 <= 3
  CHECK(near.value == doctest::Approx(0.5 * 2.0 * 1.0));
  CHECK(near.gradient.isApprox(Vector2d(2.0, 0.0)));
  const FieldSample far = field.evaluate(Vector2d(1, 6));  // distance 5 > 3
  CHECK(far.value == doctest::Approx(3.0 * 2.0 * 5.0 - 0.5 * 2.0 * 9.0));
  CHECK(far.gradient.isApprox(Vector2d(0.0, 3.0 * 2.0)));  // constant magnitude d* zeta
  // Continuous value and gradient across the switch.
  const FieldSample in = field.evaluate(Vector2d(1, 1 + 3.0 - 1e-9));
  const FieldSample out = field.evaluate(Vector2d(1, 1 + 3.0 + 1e-9));
  CHECK(in.value == doctest::Approx(out.value).epsilon(1e-8));
  CHECK((in.gradient - out.gradient).norm() < 1e-7);
}

TEST_CASE("repulsive potential follows FIRAS eq (3) with the boundary distance and vanishes beyond Q*") {
  const FieldParams params{0.5, 1e-9, 1.0, 100.0};  // attraction negligible
  const Vector2d c(0, 0);
  const double R = 0.4;
  const PotentialField field(params, Vector2d(50, 0), {CircleObstacle{c, R}});
  const double d = 0.3;  // boundary distance
  const FieldSample s = field.evaluate(Vector2d(R + d, 0));
  const double expected = 0.5 * 0.5 * std::pow(1.0 / d - 1.0 / 1.0, 2);
  CHECK(s.value == doctest::Approx(expected).epsilon(1e-6));
  // Eq. (4): eta (1/Q* - 1/d) / d^2 along grad d = (p - c)/|p - c| (pointing away: negative x-gradient).
  CHECK(s.gradient.x() == doctest::Approx(0.5 * (1.0 - 1.0 / d) / (d * d)).epsilon(1e-6));
  const FieldSample beyond = field.evaluate(Vector2d(R + 1.2, 0));
  CHECK(beyond.value == doctest::Approx(0.5 * 1e-9 * std::pow(50 - R - 1.2, 2)).epsilon(1e-6));
}

TEST_CASE("gradient matches central differences of U") {
  const PotentialField field = paperLikeField();
  quadtrack::test::checkProperty("grad U = FD(U)", [&field] {
    const Vector2d p(*rc::gen::inRange(-2000, 11000) / 1000.0,
                     *rc::gen::inRange(-2000, 11000) / 1000.0);
    RC_PRE(awayFromSwitches(field, p));
    const FieldSample s = field.evaluate(p);
    RC_ASSERT(s.valid);
    const auto U = [&field](const Vector2d& x) { return field.evaluate(x).value; };
    const Vector2d fd = quadtrack::test::centralGradient<2>(U, p);
    RC_ASSERT(relError(s.gradient, fd) < kGradientTol);
    Vector2d fast;
    RC_ASSERT(field.gradient(p, &fast));
    RC_ASSERT((fast - s.gradient).norm() <= 1e-12 * std::max(1.0, s.gradient.norm()));
  });
}

TEST_CASE("Hessian matches central differences of the analytic gradient and is symmetric") {
  const PotentialField field = paperLikeField();
  quadtrack::test::checkProperty("H = FD(grad U)", [&field] {
    const Vector2d p(*rc::gen::inRange(-2000, 11000) / 1000.0,
                     *rc::gen::inRange(-2000, 11000) / 1000.0);
    RC_PRE(awayFromSwitches(field, p));
    const FieldSample s = field.evaluate(p);
    const auto grad = [&field](const Vector2d& x) { return field.evaluate(x).gradient; };
    const Eigen::Matrix2d fd = quadtrack::test::centralJacobian<2, 2>(grad, p);
    RC_ASSERT(relError(s.hessian, fd) < kHessianTol);
    RC_ASSERT(std::abs(s.hessian(0, 1) - s.hessian(1, 0)) <= 1e-12 * s.hessian.norm());
  });
}

TEST_CASE("inside or on an obstacle the field says so instead of returning inf or NaN") {
  const PotentialField field = paperLikeField();
  for (const Vector2d& p : {Vector2d(1, 3), Vector2d(1.25, 3), Vector2d(5, 7), Vector2d(4.2, 3.9)}) {
    const FieldSample s = field.evaluate(p);
    CHECK_FALSE(s.valid);
    CHECK(s.obstacle.has_value());
    CHECK(std::isfinite(s.value));
    CHECK(s.gradient.allFinite());
    CHECK(s.hessian.allFinite());
    Vector2d g(7, 7);
    double clearance = 1.0;
    CHECK_FALSE(field.gradient(p, &g, &clearance));
    CHECK(g == Vector2d(7, 7));
    CHECK(clearance <= 0.0);
    CHECK(field.obstacleContaining(p) == s.obstacle);
  }
  CHECK(field.evaluate(Vector2d(1.2501, 3)).valid);
}

TEST_CASE("a point obstacle approached to a nanometre is contact, not an overflow to inf or NaN") {
  // At the origin, so that the distances are exact.
  const PotentialField field(FieldParams{}, Vector2d(8, 8), {{Vector2d(0, 0), 0.0}});
  for (const double d : {1e-300, 1e-100, 1e-10, 1e-9}) {
    const FieldSample s = field.evaluate(Vector2d(d, 0));
    CHECK_FALSE(s.valid);
    CHECK(field.obstacleContaining(Vector2d(d, 0)) == 0);
  }
  const FieldSample near = field.evaluate(Vector2d(1e-8, 0));
  CHECK(near.valid);
  CHECK(std::isfinite(near.value));
  CHECK(near.gradient.allFinite());
  CHECK(near.hessian.allFinite());
}

TEST_CASE("the clearance of a point inside one obstacle is the deepest over all of them") {
  // Two overlapping discs: inside the first, deeper inside the second.
  const PotentialField field(FieldParams{}, Vector2d(8, 8),
                             {{Vector2d(0, 0), 0.5}, {Vector2d(0.4, 0), 1.0}});
  Vector2d g;
  double clearance = 0.0;
  CHECK_FALSE(field.gradient(Vector2d(0.3, 0), &g, &clearance));
  CHECK(clearance == doctest::Approx(field.clearance(Vector2d(0.3, 0))));
  CHECK(clearance == doctest::Approx(-0.9));
}

TEST_CASE("clearance is the distance to the nearest obstacle boundary") {
  const PotentialField field = paperLikeField();
  CHECK(field.clearance(Vector2d(1, 4)) == doctest::Approx(0.75));
  CHECK(field.clearance(Vector2d(1, 3.1)) == doctest::Approx(-0.15));
  const PotentialField empty(FieldParams{}, Vector2d(0, 0), {});
  CHECK(std::isinf(empty.clearance(Vector2d(1, 1))));
}

TEST_CASE("invalid gains and obstacles are rejected with the parameter's key") {
  FieldParams bad;
  bad.q_star_m = 0.0;
  CHECK_THROWS_WITH_AS(PotentialField(bad, Vector2d(0, 0), {}),
                       doctest::Contains("planner.q_star"), quadtrack::ParamError);
  bad = FieldParams{};
  bad.eta = std::nan("");
  CHECK_THROWS_AS(PotentialField(bad, Vector2d(0, 0), {}), quadtrack::ParamError);
  CHECK_THROWS_WITH_AS(
      PotentialField(FieldParams{}, Vector2d(0, 0), {CircleObstacle{Vector2d(1, 1), -0.1}}),
      doctest::Contains("obstacles[0].radius"), quadtrack::ParamError);
}
