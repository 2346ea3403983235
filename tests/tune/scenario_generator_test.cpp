#include "quadtrack/tune/scenario_generator.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/input_error.hpp"
#include "support/rc_doctest.hpp"
#include "support/scratch.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;

namespace {
double clearance(const Scenario& s, const Eigen::Vector2d& p) { return makeField(s).clearance(p); }
}  // namespace

TEST_CASE(
    "every generated world is valid, solvable at its clearance, with start and goal clear and an "
    "obstacle across the line") {
  test::checkProperty("generated worlds", [] {
    ScenarioGenParams p;
    p.count = 1;
    p.seed = *rc::gen::arbitrary<std::uint32_t>();
    p.min_obstacles = *rc::gen::inRange(1, 6);
    p.max_obstacles = p.min_obstacles + *rc::gen::inRange(0, 6);
    const int index = *rc::gen::inRange(0, 1000);
    const Scenario s = generateScenario(p, index);
    validate(s);  // throws on a start or goal inside an obstacle
    RC_ASSERT(static_cast<int>(s.obstacles.size()) >= p.min_obstacles);
    RC_ASSERT(static_cast<int>(s.obstacles.size()) <= p.max_obstacles);
    RC_ASSERT(obstaclesAcrossLine(s) >= 1);
    RC_ASSERT(clearance(s, s.start_W) >= 2 * p.clearance_m);
    RC_ASSERT(clearance(s, s.goal_W) >= 2 * p.clearance_m);
    RC_ASSERT((s.goal_W - s.start_W).norm() >= p.min_start_goal_m);
    for (const Eigen::Vector2d& q : {s.start_W, s.goal_W})
      RC_ASSERT(q.minCoeff() >= 0.0 && q.maxCoeff() <= p.arena_m);
    // Solvability is checked by an independent method in generator_solvability_test.cpp.
    RC_ASSERT(s.field.eta == 0.1);  // Table I
    RC_ASSERT(s.planner.max_iterations == 20000);
  });
}

TEST_CASE("world i depends on the seed and i only: a larger set extends a smaller one") {
  ScenarioGenParams p;
  p.count = 5;
  p.seed = 42;
  const std::vector<Scenario> small = generateScenarios(p);
  p.count = 8;
  const std::vector<Scenario> large = generateScenarios(p);
  for (std::size_t i = 0; i < small.size(); ++i) {
    CHECK(small[i].start_W == large[i].start_W);
    CHECK(small[i].obstacles.size() == large[i].obstacles.size());
  }
  p.seed = 43;
  CHECK(generateScenario(p, 0).start_W != small[0].start_W);
}

TEST_CASE("the clear-path search sees a wall across the arena and the gap in it") {
  Scenario s = ScenarioGenParams::defaultBase();
  s.start_W = Eigen::Vector2d(5.0, 1.0);
  s.goal_W = Eigen::Vector2d(5.0, 9.0);
  for (int i = 0; i <= 10; ++i) s.obstacles.push_back({Eigen::Vector2d(i * 1.0, 5.0), 0.6});
  CHECK(!hasClearPath(s, 10.0, 0.1));
  s.obstacles.erase(s.obstacles.begin() + 3);  // a 0.8 m gap at x = 3
  CHECK(hasClearPath(s, 10.0, 0.1));
  CHECK(!hasClearPath(s, 10.0, 0.45));  // too narrow for that clearance
  CHECK(obstaclesAcrossLine(s) == 1);   // the disc at (5, 5)
}

TEST_CASE("impossible generation settings are ParamErrors naming the field") {
  ScenarioGenParams p;
  p.min_obstacles = 5;
  p.max_obstacles = 2;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'min_obstacles'"), ParamError);
  p = {};
  p.count = 0;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'count'"), ParamError);
  p = {};
  p.clearance_m = 0.0;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'clearance'"), ParamError);
  p = {};
  p.min_obstacles = p.max_obstacles = 60;
  p.min_radius_m = p.max_radius_m = 1.5;
  CHECK_THROWS_WITH_AS(generateScenario(p, 0), doctest::Contains("admit a solvable world"),
                       ParamError);
  // Start and goal could not be 5 m apart inside the walls' margin: refused at
  // once instead of drawing forever.
  p = {};
  p.clearance_m = 1.7;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'clearance'"), ParamError);
}

TEST_CASE("a scenario set replaces an earlier, larger one whole and reads back as written") {
  namespace fs = std::filesystem;
  const fs::path dir = test::scratchPath("scenario_set");
  fs::remove_all(dir);
  ScenarioGenParams p;
  p.count = 3;
  const std::vector<Scenario> three = generateScenarios(p);
  requireScenarioSetFolder(dir.string());
  const std::vector<std::string> files = writeScenarioSet(dir.string(), three);
  REQUIRE(files.size() == 3);
  CHECK(files[2] == (dir / "world_0002.yaml").string());
  for (std::size_t i = 0; i < three.size(); ++i) {
    const Scenario back = io::loadScenario(files[i]);
    CHECK(back.start_W == three[i].start_W);
    CHECK(back.goal_W == three[i].goal_W);
    CHECK(back.obstacles.size() == three[i].obstacles.size());
  }
  const std::vector<Scenario> one(three.begin(), three.begin() + 1);
  CHECK(writeScenarioSet(dir.string(), one).size() == 1);
  CHECK(fs::exists(dir / "world_0000.yaml"));
  CHECK(!fs::exists(dir / "world_0001.yaml"));
  CHECK(!fs::exists(dir / "world_0002.yaml"));
  // A folder holding something else is not a scenario set: refused, untouched.
  const fs::path other = test::scratchPath("scenario_set_other");
  fs::remove_all(other);
  fs::create_directories(other);
  { std::ofstream(other / "notes.txt") << "mine\n"; }
  CHECK_THROWS_AS(requireScenarioSetFolder(other.string()), io::InputError);
  CHECK_THROWS_AS(writeScenarioSet(other.string(), one), io::InputError);
  CHECK(fs::exists(other / "notes.txt"));
  fs::remove_all(dir);
  fs::remove_all(other);
}
