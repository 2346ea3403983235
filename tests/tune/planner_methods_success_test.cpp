// escape and navigation on generated solvable worlds: the bar is >= 97 %
// reached with clearance >= 0.10 m (docs/commands/planners.md, the comparison
// table), while gradient reports its stalls.

#include <doctest/doctest.h>

#include "quadtrack/tune/scenario_generator.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;

namespace {
constexpr int kWorlds = 100;
constexpr double kRequiredRate = 0.97;
constexpr double kRequiredClearance_m = 0.10;

struct Tally {
  int successes = 0;
  int reached_short = 0;  // "reached" farther than the tolerance: must never happen
  int stalls = 0;
};

Tally run(const std::vector<Scenario>& worlds, PlannerMethod method, Repulsion repulsion) {
  Tally t;
  for (Scenario s : worlds) {
    s.planner.method = method;
    s.field.repulsion = repulsion;
    const PlanResult r = plan(makeField(s), s.planner, s.start_W);
    if (r.reached() && r.min_clearance_m >= kRequiredClearance_m) ++t.successes;
    if (r.reached() && r.final_distance_m > s.planner.goal_tolerance_m) ++t.reached_short;
    if (r.status == PlanStatus::kLocalMinimum || r.status == PlanStatus::kSaddle) ++t.stalls;
  }
  return t;
}
}  // namespace

TEST_CASE("escape (Ge-Cui) and navigation reach >= 97 % of generated worlds with 0.10 m clearance, "
          "gradient stalls honestly") {
  ScenarioGenParams gen;
  gen.count = kWorlds;
  gen.seed = 11;
  const std::vector<Scenario> worlds = generateScenarios(gen);
  const Tally gradient = run(worlds, PlannerMethod::kGradient, Repulsion::kFiras);
  const Tally escape = run(worlds, PlannerMethod::kEscape, Repulsion::kGeCui);
  const Tally navigation = run(worlds, PlannerMethod::kNavigation, Repulsion::kFiras);
  MESSAGE("gradient " << gradient.successes << ", escape+ge_cui " << escape.successes
                      << ", navigation " << navigation.successes << " of " << kWorlds);
  CHECK(escape.successes >= kRequiredRate * kWorlds);
  CHECK(navigation.successes >= kRequiredRate * kWorlds);
  // Table I's gradient descent stalls in some of them, and says so.
  CHECK(gradient.stalls > 0);
  CHECK(gradient.successes + gradient.stalls == kWorlds);
  for (const Tally& t : {gradient, escape, navigation}) CHECK(t.reached_short == 0);
}
