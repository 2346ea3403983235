#include "quadtrack/verify/descent.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "quadtrack/paper/paper.hpp"

using namespace quadtrack;
using namespace quadtrack::verify;

namespace {
constexpr double kAlphaTol = 1e-6;  // relative, the line search bisects to ~1e-12

// No obstacles, the goal inside d*_goal: U = zeta/2 |p - goal|^2 everywhere on
// the path, and a step of alpha grad U descends exactly when alpha < 2 / zeta.
Scenario quadraticBowl(double zeta, double alpha, double max_step) {
  Scenario s;
  s.start_W = Eigen::Vector2d(0.0, 0.0);
  s.goal_W = Eigen::Vector2d(3.0, 4.0);
  s.field.zeta = zeta;
  s.field.d_goal_star_m = 10.0;
  s.planner.alpha = alpha;
  s.planner.max_step_m = max_step;
  s.planner.max_iterations = 1000;
  return s;
}
}  // namespace

TEST_CASE("in a quadratic bowl the alpha bound is 2 / zeta, with or without shortening") {
  const double zeta = 0.8;
  const DescentReport r = verifyDescent(quadraticBowl(zeta, 0.5, 100.0));
  CHECK(r.plan.reached());
  CHECK(r.violations == 0);
  CHECK(r.alpha_max == doctest::Approx(2.0 / zeta).epsilon(kAlphaTol));
  CHECK(r.alpha_max_unshortened == doctest::Approx(2.0 / zeta).epsilon(kAlphaTol));
}

TEST_CASE("shortening to max_step keeps U decreasing where eq. (8) as printed would not") {
  // max_step 0.05 m: far from the goal every shortened step descends whatever
  // alpha; the bound comes from the last iterates, where the steps are short.
  const DescentReport r = verifyDescent(quadraticBowl(1.0, 0.01, 0.05));
  CHECK(r.violations == 0);
  CHECK(r.alpha_max == doctest::Approx(2.0).epsilon(kAlphaTol));
  CHECK(r.alpha_max_unshortened == doctest::Approx(2.0).epsilon(kAlphaTol));
}

TEST_CASE("an alpha above 2 / zeta makes U increase along the iterates, and the check says where") {
  const DescentReport r = verifyDescent(quadraticBowl(1.0, 2.2, 100.0));
  CHECK(r.violations > 0);
  CHECK(r.first_violation == std::optional<int>(0));
  CHECK(r.first_U_after > r.first_U_before);
  CHECK(r.max_increase > 0.0);
  CHECK(r.alpha_max == doctest::Approx(2.0).epsilon(kAlphaTol));
}

TEST_CASE("the paper's plan decreases U at every iterate, and obstacles bound the unshortened alpha") {
  const DescentReport r = verifyDescent(paper::scenario());
  CHECK(r.plan.reached());
  CHECK(r.violations == 0);
  CHECK(r.max_increase < 0.0);
  CHECK(r.alpha_max_unshortened < r.alpha_max);
  CHECK(r.alpha_max_unshortened > paper::scenario().planner.alpha);
}
