#include "quadtrack/gait/crab_steps.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;
using Eigen::Vector2d;

TEST_CASE("beta is measured from +y towards +x as in eq (11)") {
  CHECK(discretizePath({Vector2d(0, 0), Vector2d(0, 1)}, 1.0).front().beta_rad ==
        doctest::Approx(0.0));
  CHECK(discretizePath({Vector2d(0, 0), Vector2d(1, 0)}, 1.0).front().beta_rad ==
        doctest::Approx(M_PI / 2));
  CHECK(discretizePath({Vector2d(0, 0), Vector2d(1, 1)}, 2.0).front().beta_rad ==
        doctest::Approx(M_PI / 4));
  CHECK(discretizePath({Vector2d(0, 0), Vector2d(0, -1)}, 1.0).front().beta_rad ==
        doctest::Approx(M_PI));
  CHECK(stepDisplacement(0.02, M_PI / 4).isApprox(Vector2d(0.02 / std::sqrt(2.0), 0.02 / std::sqrt(2.0))));
}

TEST_CASE("a straight path of 10.5 r gives ten full steps and a shorter last one") {
  const double r = 0.02;
  const auto steps = discretizePath({Vector2d(0, 0), Vector2d(0.21, 0)}, r);
  REQUIRE(steps.size() == 11);
  for (std::size_t k = 0; k < 10; ++k) CHECK(steps[k].r_m == doctest::Approx(r));
  CHECK(steps.back().r_m == doctest::Approx(0.01));
  CHECK(steps.back().end_W == Vector2d(0.21, 0));
}

TEST_CASE("a path of exactly n r gives n steps and no zero-length remainder") {
  const auto steps = discretizePath({Vector2d(0, 0), Vector2d(0.1, 0), Vector2d(0.1, 0.1)}, 0.05);
  REQUIRE(steps.size() == 4);
  for (const CrabStep& s : steps) CHECK(s.r_m == doctest::Approx(0.05));
}

TEST_CASE("empty, single-point and zero-length paths give no steps, and r must be positive") {
  CHECK(discretizePath({}, 0.02).empty());
  CHECK(discretizePath({Vector2d(1, 1)}, 0.02).empty());
  CHECK(discretizePath({Vector2d(1, 1), Vector2d(1, 1)}, 0.02).empty());
  CHECK_THROWS_AS(discretizePath({Vector2d(0, 0), Vector2d(1, 0)}, 0.0), ParamError);
  CHECK_THROWS_AS(discretizePath({Vector2d(0, 0), Vector2d(NAN, 0)}, 0.02), ParamError);
}

TEST_CASE("the paper path's crab steps chain from start to the final iterate") {
  const Scenario s = paper::scenario();
  const PlanResult r = plan(makeField(s), s.planner, s.start_W);
  const auto steps = discretizePath(r.path_W, s.step_r_m);
  REQUIRE(!steps.empty());
  Vector2d p = r.path_W.front();
  for (const CrabStep& st : steps) {
    CHECK((st.start_W - p).norm() < 1e-15);
    p += stepDisplacement(st.r_m, st.beta_rad);
    CHECK((p - st.end_W).norm() < 1e-12);
    CHECK(st.r_m <= s.step_r_m * (1 + 1e-12));
  }
  CHECK((p - r.path_W.back()).norm() < 1e-10);
}

TEST_CASE("the discretized steps add up to the path") {
  quadtrack::test::checkProperty("sum of steps = path end - start, arc length kept", [] {
    const int n = *rc::gen::inRange(2, 40);
    std::vector<Vector2d> path;
    Vector2d p(0, 0);
    path.push_back(p);
    for (int i = 1; i < n; ++i) {
      // Mostly forward with some wiggle, like planner iterates.
      const double angle = *rc::gen::inRange(-600, 600) / 1000.0;
      const double len = *rc::gen::inRange(1, 60) / 1000.0;
      p += len * Vector2d(std::cos(angle), std::sin(angle));
      path.push_back(p);
    }
    const double r = *rc::gen::inRange(5, 50) / 1000.0;
    const auto steps = discretizePath(path, r);
    double arc = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) arc += (path[i] - path[i - 1]).norm();
    RC_PRE(arc > 1e-9);
    Vector2d sum = Vector2d::Zero();
    double chord_sum = 0.0;
    for (const CrabStep& st : steps) {
      RC_ASSERT(st.r_m <= r * (1 + 1e-12));
      RC_ASSERT(st.r_m > 0.0);
      sum += stepDisplacement(st.r_m, st.beta_rad);
      chord_sum += st.r_m;
    }
    RC_ASSERT((sum - (path.back() - path.front())).norm() < 1e-12);
    // Steps never take a longer way than the path; they cut corners only.
    RC_ASSERT(chord_sum <= arc * (1 + 1e-12));
    RC_ASSERT(static_cast<double>(steps.size()) >= std::floor(arc / r - 1e-9));
    RC_ASSERT(static_cast<double>(steps.size()) <= std::ceil(arc / r + 1e-9));
  });
}
