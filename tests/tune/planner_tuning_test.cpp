#include "quadtrack/tune/planner_tuning.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/tune/scenario_generator.hpp"
#include "support/rc_doctest.hpp"
#include "support/scratch.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;
namespace fs = std::filesystem;

namespace {

std::vector<TuningWorld> generatedWorlds(int count, std::uint64_t seed) {
  ScenarioGenParams gen;
  gen.count = count;
  gen.seed = seed;
  std::vector<TuningWorld> worlds;
  int i = 0;
  for (const Scenario& s : generateScenarios(gen))
    worlds.push_back({"world " + std::to_string(i++), s});
  return worlds;
}

std::vector<const Scenario*> pointers(const std::vector<TuningWorld>& worlds) {
  std::vector<const Scenario*> out;
  for (const TuningWorld& w : worlds) out.push_back(&w.scenario);
  return out;
}

fs::path freshDir(const std::string& name) {
  const fs::path dir = quadtrack::test::scratchPath("planner_tuning_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST_CASE("tuning on generated worlds beats Table I on the held-out worlds it never saw") {
  const std::vector<TuningWorld> worlds = generatedWorlds(40, 1);
  PlannerTuningParams p;
  p.min_clearance_m = 0.1;
  p.max_evaluations = 100;
  const PlannerTuningResult r = tunePlanner(worlds, p, nullptr);
  REQUIRE(r.holdout.size() == 10);
  REQUIRE(r.training.size() == 30);
  for (const std::string& h : r.holdout)
    CHECK(std::find(r.training.begin(), r.training.end(), h) == r.training.end());
  CHECK(r.evaluations <= 100);
  CHECK(r.after.objective <= r.before.objective);
  CHECK(r.holdout_after.objective < r.holdout_before.objective);
  CHECK(r.holdout_after.successes >= r.holdout_before.successes);
  // Ten held-out worlds are too few for the interval to tell the gains apart.
  REQUIRE(r.warnings.size() == 1);
  CHECK(r.warnings[0].find("10 worlds held out: the 95 % interval") != std::string::npos);
  CHECK(r.holdout_ci_after.lo == wilsonInterval95(r.holdout_after.successes, 10).lo);
  CHECK(r.holdout_after.worlds < kMinUsefulHoldout);
  // The tuned planner section carries the tuned gains and the worlds' other settings.
  CHECK(r.planner.field.eta == r.tuned.eta);
  CHECK(r.planner.field.q_star_m == r.tuned.q_star_m);
  CHECK(r.planner.planner.max_iterations == worlds[0].scenario.planner.max_iterations);
  // "after" is what the tuned gains give, recomputed.
  const std::vector<const Scenario*> all = pointers(worlds);
  std::vector<const Scenario*> training;
  for (int i : splitWorlds(40, p.holdout_fraction, p.seed).training)
    training.push_back(all[static_cast<std::size_t>(i)]);
  CHECK(summarize(planWorlds(training, r.tuned, 0.1, 1)).objective == r.after.objective);
  // The objective's plans: 30 tuning worlds and 4 perturbed copies of each.
  CHECK(r.perturbed_after.worlds == 150);
}

TEST_CASE("the Wilson interval matches its closed form, holds the rate and narrows with trials") {
  // Closed forms at z = 1.96: k = 0 gives [0, z^2 / (n + z^2)].
  const double z2 = 1.959963984540054 * 1.959963984540054;
  CHECK(wilsonInterval95(0, 10).lo == 0.0);
  CHECK(wilsonInterval95(0, 10).hi == doctest::Approx(z2 / (10 + z2)));
  CHECK(wilsonInterval95(10, 10).lo == doctest::Approx(10 / (10 + z2)));
  CHECK(wilsonInterval95(10, 10).hi == 1.0);
  CHECK(wilsonInterval95(5, 10).lo == doctest::Approx(0.2366).epsilon(1e-3));
  CHECK(wilsonInterval95(5, 10).hi == doctest::Approx(0.7634).epsilon(1e-3));
  CHECK(wilsonInterval95(0, 0).lo == 0.0);
  CHECK(wilsonInterval95(0, 0).hi == 1.0);
  test::checkProperty("interval", [] {
    const int n = *rc::gen::inRange(1, 2000);
    const int k = *rc::gen::inRange(0, n + 1);
    const SuccessInterval ci = wilsonInterval95(k, n);
    const double rate = static_cast<double>(k) / n;
    RC_ASSERT(0.0 <= ci.lo && ci.lo <= rate + 1e-12 && rate <= ci.hi + 1e-12 && ci.hi <= 1.0);
    const SuccessInterval more = wilsonInterval95(4 * k, 4 * n);
    RC_ASSERT(more.width() < ci.width());
  });
}

TEST_CASE("perturbed copies are seeded, move every point by at most the size, keep start and goal "
          "clear, and a size that cannot is a ParamError") {
  const Scenario w = generatedWorlds(1, 4)[0].scenario;
  const Scenario a = perturbedWorld(w, 0.3, 0.15, 7, 0, 2);
  const Scenario b = perturbedWorld(w, 0.3, 0.15, 7, 0, 2);
  const Scenario c = perturbedWorld(w, 0.3, 0.15, 7, 0, 3);
  CHECK(a.start_W == b.start_W);
  CHECK(a.start_W != c.start_W);
  CHECK((a.start_W - w.start_W).norm() <= 0.3);
  CHECK((a.goal_W - w.goal_W).norm() <= 0.3);
  REQUIRE(a.obstacles.size() == w.obstacles.size());
  for (std::size_t i = 0; i < w.obstacles.size(); ++i) {
    CHECK((a.obstacles[i].center_W - w.obstacles[i].center_W).norm() <= 0.3);
    CHECK(a.obstacles[i].radius_m == w.obstacles[i].radius_m);
    CHECK((a.start_W - a.obstacles[i].center_W).norm() - a.obstacles[i].radius_m >= 0.15);
    CHECK((a.goal_W - a.obstacles[i].center_W).norm() - a.obstacles[i].radius_m >= 0.15);
  }
  // A start in a ring of 16 discs, exactly at the clearance from each: a
  // copy keeps it only if no disc comes closer, which almost never happens.
  Scenario squeezed = w;
  squeezed.start_W = Eigen::Vector2d(2.0, 2.0);
  squeezed.goal_W = Eigen::Vector2d(8.0, 2.0);
  squeezed.obstacles.clear();
  for (int k = 0; k < 16; ++k)
    squeezed.obstacles.push_back(
        {squeezed.start_W + Eigen::Vector2d(std::cos(k * M_PI / 8), std::sin(k * M_PI / 8)),
         0.5});
  CHECK_THROWS_WITH_AS(perturbedWorld(squeezed, 0.5, 0.5, 1, 0, 0),
                       doctest::Contains("key 'perturbation'"), ParamError);
  PlannerTuningParams p;
  p.min_clearance_m = 0.5;
  p.perturbation_m = 0.5;
  std::vector<TuningWorld> worlds = generatedWorlds(3, 4);
  worlds[1].scenario = squeezed;
  p.holdout_fraction = 0.0;
  CHECK_THROWS_WITH_AS(tunePlanner(worlds, p, nullptr),
                       doctest::Contains("no such copy of world 1"), ParamError);
}

TEST_CASE("planning in two threads gives exactly the outcomes of one") {
  const std::vector<TuningWorld> worlds = generatedWorlds(12, 3);
  const PlannerGains gains{0.05, 2.0, 1.0};
  const std::vector<PlanOutcome> one = planWorlds(pointers(worlds), gains, 0.1, 1);
  const std::vector<PlanOutcome> two = planWorlds(pointers(worlds), gains, 0.1, 2);
  REQUIRE(one.size() == 12);
  for (std::size_t i = 0; i < one.size(); ++i) {
    CHECK(one[i].status == two[i].status);
    CHECK(one[i].min_clearance_m == two[i].min_clearance_m);
    CHECK(one[i].length_ratio == two[i].length_ratio);
  }
}

TEST_CASE("the objective orders success rate first, then length ratio") {
  test::checkProperty("one more success beats any length ratio", [] {
    const int n = *rc::gen::inRange(2, 30);
    const int successes = *rc::gen::inRange(0, n);
    const auto set = [n](int k, double ratio) {
      std::vector<PlanOutcome> outcomes(static_cast<std::size_t>(n));
      for (int i = 0; i < k; ++i) {
        outcomes[static_cast<std::size_t>(i)].success = true;
        outcomes[static_cast<std::size_t>(i)].status = PlanStatus::kReached;
        outcomes[static_cast<std::size_t>(i)].length_ratio = ratio;
      }
      return summarize(outcomes);
    };
    const double long_ratio = 1.0 + *rc::gen::inRange(0, 100000) / 10.0;
    const double short_ratio = 1.0 + *rc::gen::inRange(0, 1000) / 1000.0;
    if (successes < n)
      RC_ASSERT(set(successes + 1, long_ratio).objective < set(successes, short_ratio).objective);
    if (successes > 0 && short_ratio < long_ratio)
      RC_ASSERT(set(successes, short_ratio).objective < set(successes, long_ratio).objective);
  });
  std::vector<PlanOutcome> outcomes(3);
  outcomes[0] = {PlanStatus::kReached, true, false, 0.3, 1.2};
  outcomes[1] = {PlanStatus::kReached, false, true, 0.05, 1.1};
  outcomes[2] = {PlanStatus::kLocalMinimum, false, false, 0.2, 0.7};
  const WorldSetStats s = summarize(outcomes);
  CHECK(s.successes == 1);
  CHECK(s.failures[PlanFailure::kTooClose] == 1);
  CHECK(s.failures[PlanFailure::kLocalMinimum] == 1);
  CHECK(s.failures[PlanFailure::kCollision] == 0);
  CHECK(s.worst_clearance_m == 0.05);
  CHECK(s.mean_clearance_m == doctest::Approx(0.55 / 3));
  CHECK(s.mean_length_ratio == 1.2);
  CHECK(s.objective == doctest::Approx(2.0 + (1.0 - 1.0 / 1.2)));
  CHECK(describeObjective(s.objective, 3) == "1/3 succeed, length ratio 1.2");
}

TEST_CASE("the held-out split is seeded, disjoint and never takes every world") {
  test::checkProperty("split", [] {
    const int n = *rc::gen::inRange(1, 200);
    const double fraction = *rc::gen::inRange(0, 99) / 100.0;
    const std::uint64_t seed = *rc::gen::arbitrary<std::uint32_t>();
    const WorldSplit s = splitWorlds(n, fraction, seed);
    RC_ASSERT(static_cast<int>(s.training.size() + s.holdout.size()) == n);
    RC_ASSERT(!s.training.empty());
    if (fraction > 0.0 && n >= 2) RC_ASSERT(!s.holdout.empty());
    std::vector<int> all = s.training;
    all.insert(all.end(), s.holdout.begin(), s.holdout.end());
    std::sort(all.begin(), all.end());
    RC_ASSERT(std::adjacent_find(all.begin(), all.end()) == all.end());
    RC_ASSERT(splitWorlds(n, fraction, seed).holdout == s.holdout);
  });
}

TEST_CASE("with nothing better inside the bounds, Table I is kept and the result says so") {
  PlannerTuningParams p;
  p.min_clearance_m = 0.1;
  p.max_evaluations = 5;
  p.eta = {5.0, 10.0};  // a repulsion this strong stalls the plans
  p.q_star_m = {4.0, 5.0};
  const PlannerTuningResult r = tunePlanner(generatedWorlds(8, 2), p, nullptr);
  REQUIRE(r.warnings.size() == 2);
  CHECK(r.warnings[0].find("Table I's gains are kept") != std::string::npos);
  CHECK(r.warnings[1].find("2 worlds held out") != std::string::npos);
  CHECK(r.tuned.eta == 0.1);
  CHECK(r.after.objective == r.before.objective);
}

TEST_CASE(
    "with method navigation the inflation is tuned in place of the gains, and it brings the "
    "plans to the clearance asked for") {
  std::vector<TuningWorld> worlds = generatedWorlds(20, 2);
  for (TuningWorld& w : worlds) w.scenario.planner.method = PlannerMethod::kNavigation;
  PlannerTuningParams p;
  p.min_clearance_m = 0.2;  // more than the default inflation, 0.15 m, keeps
  p.max_evaluations = 20;
  p.perturbed_copies = 1;
  p.holdout_fraction = 0.0;
  const PlannerTuningResult r = tunePlanner(worlds, p, nullptr);
  MESSAGE("inflation " << r.tuned.inflation_m << ": " << r.before.successes << " -> "
                       << r.after.successes << " of 20");
  CHECK(r.tuned.eta == tableIGains().eta);
  CHECK(r.tuned.q_star_m == tableIGains().q_star_m);
  CHECK(r.tuned.inflation_m >= p.min_clearance_m);
  CHECK(r.tuned.inflation_m <= p.inflation_m.max);
  CHECK(r.after.successes >= r.before.successes + 5);
  CHECK(r.planner.planner.method == PlannerMethod::kNavigation);
  CHECK(r.planner.planner.navigation.inflation_m == r.tuned.inflation_m);
  // Gradient worlds keep their own inflation (the gains' NaN).
  CHECK(std::isnan(tableIGains().inflation_m));
}

TEST_CASE("with method escape its walk clearance is tuned with the gains") {
  std::vector<TuningWorld> worlds = generatedWorlds(20, 2);
  for (TuningWorld& w : worlds) w.scenario.planner.method = PlannerMethod::kEscape;
  PlannerTuningParams p;
  p.min_clearance_m = 0.2;  // more than the default walk clearance, 0.15 m, keeps
  p.max_evaluations = 30;
  p.perturbed_copies = 1;
  p.holdout_fraction = 0.0;
  const PlannerTuningResult r = tunePlanner(worlds, p, nullptr);
  MESSAGE("walk clearance " << r.tuned.walk_clearance_m << ": " << r.before.successes << " -> "
                            << r.after.successes << " of 20");
  CHECK(std::isfinite(r.tuned.walk_clearance_m));
  CHECK(r.tuned.walk_clearance_m >= p.walk_clearance_m.min);
  CHECK(r.tuned.walk_clearance_m <= p.walk_clearance_m.max);
  CHECK(std::isnan(r.tuned.inflation_m));
  CHECK(r.after.objective < r.before.objective);
  CHECK(r.after.successes >= r.before.successes + 4);
  CHECK(r.planner.planner.escape.walk_clearance_m == r.tuned.walk_clearance_m);
  CHECK(r.planner.planner.method == PlannerMethod::kEscape);
}

TEST_CASE(
    "loading worlds: folders give their *.yaml sorted, broken or empty inputs are errors naming "
    "the file") {
  const fs::path dir = freshDir("load");
  const std::vector<TuningWorld> worlds = generatedWorlds(3, 5);
  for (int i = 2; i >= 0; --i)
    io::writeFileAtomic((dir / ("w" + std::to_string(i) + ".yaml")).string(),
                        io::toYaml(worlds[static_cast<std::size_t>(i)].scenario));
  std::ofstream(dir / "notes.txt") << "not a world";
  const std::vector<TuningWorld> loaded = loadTuningWorlds({dir.string()});
  REQUIRE(loaded.size() == 3);
  CHECK(loaded[0].name == (dir / "w0.yaml").string());
  CHECK(loaded[2].scenario.start_W == worlds[2].scenario.start_W);

  const fs::path empty = freshDir("empty");
  CHECK_THROWS_WITH_AS(
      loadTuningWorlds({empty.string()}),
      doctest::Contains("expected scenario files (*.yaml) in this folder, found none"),
      io::InputError);
  std::ofstream(dir / "w3.yaml") << "start: [0, 0]\ngoal: [1, 1]\n";
  CHECK_THROWS_WITH_AS(loadTuningWorlds({dir.string()}), doctest::Contains("w3.yaml"),
                       io::InputError);
  fs::remove(dir / "w3.yaml");

  Scenario other = worlds[0].scenario;
  other.planner.alpha = 0.02;
  io::writeFileAtomic((dir / "w4.yaml").string(), io::toYaml(other));
  CHECK_THROWS_WITH_AS(
      loadTuningWorlds({dir.string()}),
      doctest::Contains("w4.yaml: key 'planner.alpha': expected the same value as in"),
      io::InputError);
  // The method and its settings are part of the one planner section too.
  other = worlds[0].scenario;
  other.planner.method = PlannerMethod::kEscape;
  io::writeFileAtomic((dir / "w4.yaml").string(), io::toYaml(other));
  const std::string method_message = "w4.yaml: key 'planner.method': expected the same value as in " +
                                     (dir / "w0.yaml").string() + " (gradient)";
  CHECK_THROWS_WITH_AS(loadTuningWorlds({dir.string()}),
                       doctest::Contains(method_message.c_str()), io::InputError);
  other.planner.method = worlds[0].scenario.planner.method;
  other.planner.escape.walk_clearance_m = 0.3;
  io::writeFileAtomic((dir / "w4.yaml").string(), io::toYaml(other));
  CHECK_THROWS_WITH_AS(loadTuningWorlds({dir.string()}),
                       doctest::Contains("key 'planner.escape.walk_clearance'"), io::InputError);
}

TEST_CASE("invalid tuning settings are ParamErrors naming the field") {
  PlannerTuningParams p;
  p.eta = {1.0, 1.0};
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'eta'"), ParamError);
  p = {};
  p.inflation_m = {-0.1, 0.5};
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'inflation'"), ParamError);
  p.inflation_m = {0.0, 3.0};
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'inflation'"), ParamError);
  p = {};
  p.walk_clearance_m = {0.3, 0.3};
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'walk_clearance'"), ParamError);
  p = {};
  p.q_star_m = {2.0, 1.0};
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'q_star'"), ParamError);
  p = {};
  p.min_clearance_m = -0.1;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'min_clearance'"), ParamError);
  p = {};
  p.jobs = 0;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'jobs'"), ParamError);
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    p = {};
    p.perturbation_m = bad;
    CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'perturbation'"), ParamError);
  }
  p = {};
  p.perturbed_copies = 101;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'perturbed_copies'"), ParamError);
  p = {};
  p.holdout_fraction = 1.0;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'holdout'"), ParamError);
  CHECK_THROWS_WITH_AS(tunePlanner({}, PlannerTuningParams{}, nullptr),
                       doctest::Contains("key 'worlds'"), ParamError);
  CHECK_THROWS_WITH_AS(loadTuningWorlds({}), doctest::Contains("key 'paths'"), ParamError);
}

TEST_CASE("an evaluation plans the split's tuning worlds and their perturbed copies") {
  PlannerTuningParams p;
  p.holdout_fraction = 0.25;
  p.seed = 7;
  p.perturbation_m = 0.3;
  p.perturbed_copies = 4;
  const int training = static_cast<int>(splitWorlds(20, 0.25, 7).training.size());
  CHECK(training == 15);
  CHECK(plansPerEvaluation(20, p) == 15 * 5);
  p.perturbation_m = 0.0;  // no copies without a size, whatever the count
  CHECK(plansPerEvaluation(20, p) == 15);
  p.holdout_fraction = 0.0;
  CHECK(plansPerEvaluation(1, p) == 1);
}
