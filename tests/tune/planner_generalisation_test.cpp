// Gains tuned on the generator's worlds, tried on worlds of another
// distribution (docs/commands/tune.md, "Tuning that generalises"): larger and more obstacles, start and goal
// near opposite walls, obstacles crowding the start-goal corridor.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "quadtrack/tune/planner_tuning.hpp"
#include "quadtrack/tune/scenario_generator.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;
using Eigen::Vector2d;

namespace {

constexpr double kArena = 10.0;          // [m]
constexpr double kPathClearance = 0.25;  // every world has a path keeping this [m]
constexpr double kStartGoalClear = 0.5;  // start and goal from every obstacle [m]
constexpr int kMinObstacles = 4, kMaxObstacles = 9;
constexpr double kMinRadius = 0.3, kMaxRadius = 0.8;  // [m]
constexpr double kMinClearance = 0.15;  // tune planner --min-clearance [m]

// The second distribution, "wall to wall": start within 0.6-1.6 m of one wall,
// goal within 0.6-1.6 m of the opposite one (one of four orientations), 4 to 9
// discs of radius 0.3-0.8 m (the generator's: 3 to 8 of 0.2-0.6 m, start and
// goal anywhere 5 m apart), a third of them within a radius + 0.5 m of the
// straight line, the rest anywhere; kept when a path with 0.25 m clearance exists.
Scenario wallToWallWorld(std::uint64_t seed, int index) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(index), 77u};
  std::mt19937_64 rng(seq);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto uniform = [&](double lo, double hi) { return lo + unit(rng) * (hi - lo); };
  for (int attempt = 0; attempt < 500; ++attempt) {
    Scenario s = ScenarioGenParams::defaultBase();
    const double depth_start = uniform(0.6, 1.6), depth_goal = uniform(0.6, 1.6);
    Vector2d start(depth_start, uniform(1.0, kArena - 1.0));
    Vector2d goal(kArena - depth_goal, uniform(1.0, kArena - 1.0));
    const int orientation = static_cast<int>(rng() % 4);
    if (orientation & 1) std::swap(start, goal);
    if (orientation & 2) {
      start = Vector2d(start.y(), start.x());
      goal = Vector2d(goal.y(), goal.x());
    }
    s.start_W = start;
    s.goal_W = goal;
    const Vector2d line = goal - start;
    const Vector2d normal = Vector2d(-line.y(), line.x()).normalized();
    const int n = kMinObstacles + static_cast<int>(rng() % (kMaxObstacles - kMinObstacles + 1));
    for (int k = 0; k < n; ++k) {
      for (int tries = 0; tries < 200; ++tries) {
        CircleObstacle o;
        o.radius_m = uniform(kMinRadius, kMaxRadius);
        // One draw per statement, in gcc's right-to-left order, so that the
        // worlds are the same under every compiler (common/random.hpp).
        if (k < (n + 2) / 3) {
          const double offset = uniform(-1.0, 1.0);
          const double along = uniform(0.15, 0.85);
          o.center_W = start + along * line + offset * (o.radius_m + 0.5) * normal;
        } else {
          const double y = uniform(0.0, kArena);
          const double x = uniform(0.0, kArena);
          o.center_W = Vector2d(x, y);
        }
        if ((o.center_W - start).norm() - o.radius_m >= kStartGoalClear &&
            (o.center_W - goal).norm() - o.radius_m >= kStartGoalClear) {
          s.obstacles.push_back(o);
          break;
        }
      }
    }
    if (hasClearPath(s, kArena, kPathClearance)) return s;
  }
  FAIL("no wall-to-wall world " << index);
  return {};
}

std::vector<const Scenario*> pointers(const std::vector<Scenario>& worlds) {
  std::vector<const Scenario*> out;
  for (const Scenario& w : worlds) out.push_back(&w);
  return out;
}

std::vector<TuningWorld> generated(int count, std::uint64_t seed) {
  ScenarioGenParams gen;
  gen.count = count;
  gen.seed = seed;
  std::vector<TuningWorld> worlds;
  for (const Scenario& s : generateScenarios(gen))
    worlds.push_back({"world " + std::to_string(worlds.size()), s});
  return worlds;
}

std::vector<Scenario> wallToWall(int count, std::uint64_t seed) {
  std::vector<Scenario> worlds;
  for (int i = 0; i < count; ++i) worlds.push_back(wallToWallWorld(seed, i));
  return worlds;
}

// Tuned with the defaults (perturbed objective, 200 evaluations), every world tuned on.
PlannerTuningResult tuneOn(const std::vector<TuningWorld>& worlds, double perturbation_m) {
  PlannerTuningParams p;
  p.min_clearance_m = kMinClearance;
  p.holdout_fraction = 0.0;
  p.perturbation_m = perturbation_m;
  p.jobs = 2;
  return tunePlanner(worlds, p, nullptr);
}

WorldSetStats on(const std::vector<Scenario>& worlds, const PlannerGains& gains) {
  return summarize(planWorlds(pointers(worlds), gains, kMinClearance, 2));
}

}  // namespace

// The target of docs/commands/tune.md, "Tuning that generalises". One evaluation plans 100 worlds and 400 perturbed
// copies (about 25 ms on one core here); 200 evaluations, the default.
TEST_CASE(
    "gains tuned on 100 generated worlds beat Table I by 10 points of success on 100 unseen "
    "wall-to-wall worlds") {
  const PlannerTuningResult r = tuneOn(generated(100, 1), PlannerTuningParams{}.perturbation_m);
  const std::vector<Scenario> unseen = wallToWall(100, 5);
  const WorldSetStats table = on(unseen, tableIGains());
  const WorldSetStats tuned = on(unseen, r.tuned);
  std::vector<Scenario> same_kind;
  for (const TuningWorld& w : generated(100, 2)) same_kind.push_back(w.scenario);
  MESSAGE("wall-to-wall worlds: Table I " << table.successes << "/100, tuned " << tuned.successes
                                          << "/100 (too close " << tuned.failures[PlanFailure::kTooClose]
                                          << "); generator's worlds: Table I "
                                          << on(same_kind, tableIGains()).successes << ", tuned "
                                          << on(same_kind, r.tuned).successes);
  CHECK(tuned.successes >= table.successes + 10);
  // Not by skimming: the tuned plans keep the clearance on the new worlds too.
  CHECK(tuned.failures[PlanFailure::kTooClose] <= 2);
}

TEST_CASE(
    "tuned on 30 worlds, the perturbed objective does not lose to Table I on unseen worlds and "
    "does not skim obstacles at the bound") {
  const std::vector<TuningWorld> few = generated(30, 1);
  const PlannerTuningResult robust = tuneOn(few, PlannerTuningParams{}.perturbation_m);
  const PlannerTuningResult exact = tuneOn(few, 0.0);
  const std::vector<Scenario> same_kind = [] {
    std::vector<Scenario> out;
    for (const TuningWorld& w : generated(100, 2)) out.push_back(w.scenario);
    return out;
  }();
  const std::vector<Scenario> other_kind = wallToWall(100, 5);
  for (const std::vector<Scenario>* unseen : {&same_kind, &other_kind}) {
    const WorldSetStats table = on(*unseen, tableIGains());
    const WorldSetStats tuned = on(*unseen, robust.tuned);
    const WorldSetStats naive = on(*unseen, exact.tuned);
    MESSAGE("Table I " << table.successes << ", perturbed objective " << tuned.successes
                       << " (too close " << tuned.failures[PlanFailure::kTooClose]
                       << "), exact worlds only " << naive.successes << " (too close "
                       << naive.failures[PlanFailure::kTooClose] << ")");
    CHECK(tuned.successes >= table.successes);
    CHECK(tuned.successes >= naive.successes);
    CHECK(tuned.failures[PlanFailure::kTooClose] < naive.failures[PlanFailure::kTooClose]);
  }
  // Tuned on the exact worlds only, the gains sit at the bound and the result says so.
  const auto atBound = [](const PlannerTuningResult& r) {
    return std::any_of(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
      return w.find("sit at the clearance bound") != std::string::npos;
    });
  };
  CHECK(exact.worst_success_clearance_m < kMinClearance + kClearanceBoundTolerance_m);
  CHECK(atBound(exact));
  CHECK(robust.worst_success_clearance_m >= kMinClearance + kClearanceBoundTolerance_m);
  CHECK_FALSE(atBound(robust));
}
