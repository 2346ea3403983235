#include "quadtrack/paper/paper.hpp"

#include <doctest/doctest.h>

#include <algorithm>

using namespace quadtrack;

namespace {
const paper::PaperCheck& find(const std::vector<paper::PaperCheck>& checks, const std::string& id) {
  const auto it = std::find_if(checks.begin(), checks.end(),
                               [&id](const paper::PaperCheck& c) { return c.id == id; });
  REQUIRE(it != checks.end());
  return *it;
}
// A reference into a temporary vector would dangle (ASan caught one): refuse it at compile time.
const paper::PaperCheck& find(std::vector<paper::PaperCheck>&&, const std::string&) = delete;

std::vector<paper::PaperCheck> paperChecks() {
  const TrackResult step = simulateCrabStep(paper::leg(), paper::controller(), paper::kStepR_m,
                                            paper::kStepBeta_rad);
  return paper::checkPaper(paper::scenario(), paper::leg(), paper::controller(), step);
}
}  // namespace

TEST_CASE("the paper's tables are in SI units") {
  const LegParams leg = paper::leg();
  CHECK(leg.a_m(0) == doctest::Approx(0.02));
  CHECK(leg.a_m(2) == doctest::Approx(0.10));
  const Scenario s = paper::scenario();
  CHECK(s.field.q_star_m == 1.5);
  CHECK(s.field.d_goal_star_m == 10.0);
  CHECK(s.step_r_m == doctest::Approx(0.02));
  CHECK(s.obstacles.size() == 3);
  CHECK_NOTHROW(validate(s));
  CHECK_NOTHROW(validate(leg));
}

TEST_CASE("Table III's foot position disagrees with eq (9) and the program says so") {
  const auto checks = paperChecks();
  const paper::PaperCheck& c = find(checks, "table3.p_e0");
  CHECK_FALSE(c.agrees);
  CHECK(c.computed[0] == doctest::Approx(0.0624264).epsilon(1e-5));
  CHECK(c.computed[2] == doctest::Approx(0.0575736).epsilon(1e-5));
  CHECK(c.paper[0] == doctest::Approx(0.03121));
  CHECK_FALSE(find(checks, "table3.p_d").agrees);
  CHECK(find(checks, "table3.p_d_from_table_p_e0").agrees);
  CHECK(find(checks, "table3.e").agrees);
}

TEST_CASE("eq (17) drops a K: the simulated Vdot is -e'K K e") {
  const auto checks = paperChecks();
  const paper::PaperCheck& c = find(checks, "eq17.vdot");
  CHECK_FALSE(c.agrees);
  // e0 = 2 cm, K = 5 I: -e'Ke = -5 * 4e-4, -e'KKe = -25 * 4e-4.
  CHECK(c.paper[0] == doctest::Approx(-0.002));
  CHECK(c.computed[0] == doctest::Approx(-0.01).epsilon(1e-9));
}

TEST_CASE("eq (8) as printed would never start descending") {
  const auto checks = paperChecks();
  const paper::PaperCheck& c = find(checks, "eq8.loop_condition");
  CHECK_FALSE(c.agrees);
  CHECK(c.computed[0] == doctest::Approx(10.0));  // d*_goal zeta in the conic region
}

TEST_CASE("eq (18)'s (J'J)^-1 does not exist where J is singular, and the verdict follows from it") {
  // find() returns a reference into the vector: keep the vector alive.
  const auto checks = paperChecks();
  const paper::PaperCheck& c = find(checks, "eq18.pseudo_inverse");
  REQUIRE(c.computed.size() == 2);
  CHECK(c.computed[0] < 1e-12);  // the stretched leg: J is singular
  CHECK(c.computed[1] < 3.0);    // and so is J'J
  CHECK(c.agrees == (c.computed[1] == 3.0));
  CHECK_FALSE(c.agrees);
}

TEST_CASE("the Fig. 10 step settles within the paper's 2 s") {
  const auto checks = paperChecks();
  CHECK(find(checks, "fig10.settle_time").agrees);
}
