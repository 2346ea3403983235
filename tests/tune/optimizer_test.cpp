#include "quadtrack/tune/optimizer.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/tune/checkpoint.hpp"
#include "support/scratch.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;
namespace fs = std::filesystem;

namespace {

// Rastrigin-like in 2D: many local minima, the global one at (0.3, -0.2).
Evaluation bumpy(const std::vector<double>& x) {
  double f = 0.0;
  const double c[2] = {0.3, -0.2};
  for (int i = 0; i < 2; ++i) {
    const double d = x[static_cast<std::size_t>(i)] - c[i];
    f += d * d + 0.1 * (1.0 - std::cos(6.0 * M_PI * d));
  }
  return {f, 0.0};
}

OptimizationProblem bumpyProblem(const std::string& algorithm) {
  OptimizationProblem p;
  p.lower = {-2.0, -2.0};
  p.upper = {2.0, 2.0};
  p.start = {1.5, 1.5};
  p.evaluate = bumpy;
  p.spec = parseOptimizerSpec(algorithm, ProblemKind::kBounds);
  p.max_evaluations = 400;
  return p;
}

}  // namespace

TEST_CASE("global then local stages find the global minimum of a function with many local minima") {
  for (const char* algorithm :
       {"GN_DIRECT_L+LN_SBPLX", "gn_crs2_lm+ln_bobyqa", "GN_ISRES+LN_NELDERMEAD"}) {
    CAPTURE(algorithm);
    const OptimizationResult r = minimize(bumpyProblem(algorithm), nullptr);
    CHECK(r.feasible);
    CHECK(r.evaluations <= 400);
    CHECK(r.stages.size() == 2);
    CHECK(r.x[0] == doctest::Approx(0.3).epsilon(1e-3));
    CHECK(r.x[1] == doctest::Approx(-0.2).epsilon(1e-3));
  }
}

TEST_CASE("the same seed gives the same run, the constrained solver respects c(x) <= 0") {
  const OptimizationResult a = minimize(bumpyProblem("GN_CRS2_LM"), nullptr);
  const OptimizationResult b = minimize(bumpyProblem("GN_CRS2_LM"), nullptr);
  CHECK(a.x == b.x);
  CHECK(a.evaluations == b.evaluations);

  // min x + y subject to x^2 + y^2 <= 1: (-1/sqrt 2, -1/sqrt 2).
  for (const char* algorithm : {"LN_COBYLA", "AUGLAG", "GN_ISRES+LN_COBYLA"}) {
    CAPTURE(algorithm);
    OptimizationProblem p;
    p.lower = {-2.0, -2.0};
    p.upper = {2.0, 2.0};
    p.start = {0.5, 0.0};
    p.kind = ProblemKind::kConstrained;
    p.spec = parseOptimizerSpec(algorithm, ProblemKind::kConstrained);
    p.max_evaluations = 2000;
    p.local_xtol_rel = 1e-8;
    p.evaluate = [](const std::vector<double>& x) {
      return Evaluation{x[0] + x[1], x[0] * x[0] + x[1] * x[1] - 1.0};
    };
    const OptimizationResult r = minimize(p, nullptr);
    CHECK(r.feasible);
    CHECK(r.best.constraint <= 0.0);
    CHECK(r.best.objective == doctest::Approx(-std::sqrt(2.0)).epsilon(1e-4));
  }
}

TEST_CASE("a run resumed from its journal replays the recorded evaluations and ends the same") {
  const fs::path f = quadtrack::test::scratchPath("optimizer_journal");
  fs::remove(f);
  const OptimizationResult plain = minimize(bumpyProblem("GN_DIRECT_L+LN_SBPLX"), nullptr);
  // An interrupted run: the evaluator fails after 57 evaluations.
  {
    OptimizationProblem p = bumpyProblem("GN_DIRECT_L+LN_SBPLX");
    int calls = 0;
    p.evaluate = [&calls](const std::vector<double>& x) {
      if (++calls > 57) throw std::runtime_error("killed");
      return bumpy(x);
    };
    EvaluationJournal journal(f.string(), "bumpy");
    CHECK_THROWS_WITH(minimize(p, &journal), "killed");
  }
  OptimizationProblem p = bumpyProblem("GN_DIRECT_L+LN_SBPLX");
  int computed = 0;
  p.evaluate = [&computed](const std::vector<double>& x) {
    ++computed;
    return bumpy(x);
  };
  EvaluationJournal journal(f.string(), "bumpy");
  CHECK(journal.loaded() == 57);
  int last_progress = 0;
  const OptimizationResult resumed = minimize(
      p, &journal, [&](const OptimizationProgress& pr) { last_progress = pr.evaluations; });
  // Recorded points are replayed whenever asked for again, so a point the run
  // revisits later also counts.
  CHECK(resumed.replayed >= 57);
  CHECK(computed == plain.evaluations - resumed.replayed);
  CHECK(resumed.x == plain.x);
  CHECK(resumed.best.objective == plain.best.objective);
  CHECK(resumed.evaluations == plain.evaluations);
  CHECK(last_progress == plain.evaluations);
}

TEST_CASE("unknown algorithms and bad bounds are ParamErrors that list what is valid") {
  CHECK_THROWS_WITH_AS(parseOptimizerSpec("GN_DIRECTX", ProblemKind::kBounds),
                       doctest::Contains("GN_DIRECT_L"), ParamError);
  CHECK_THROWS_WITH_AS(parseOptimizerSpec("LD_LBFGS", ProblemKind::kBounds),
                       doctest::Contains("LN_SBPLX"), ParamError);
  CHECK_THROWS_AS(parseOptimizerSpec("LN_SBPLX", ProblemKind::kConstrained), ParamError);
  CHECK_THROWS_AS(parseOptimizerSpec("GN_DIRECT_L+", ProblemKind::kBounds), ParamError);
  CHECK(parseOptimizerSpec("ln_cobyla", ProblemKind::kConstrained).name() == "LN_COBYLA");
  OptimizationProblem p = bumpyProblem("LN_SBPLX");
  p.lower[1] = 3.0;
  CHECK_THROWS_WITH_AS(minimize(p, nullptr), doctest::Contains("bounds[1]"), ParamError);
}

TEST_CASE("a problem's own global stage is budgeted and journaled, and the local stage starts from its best point") {
  const fs::path f = quadtrack::test::scratchPath("optimizer_own_stage");
  fs::remove(f);
  // A grid walk along x0 that would go on forever: the budget stops it.
  const auto grid = [](const std::vector<double>& start, int, const StageEvaluator& evaluate) {
    int asked = 0;
    for (double x = -1.9; evaluate({x, start[1]}); x += 0.125) ++asked;
    return std::to_string(asked) + " points";
  };
  const auto problem = [&] {
    OptimizationProblem p = bumpyProblem("LN_SBPLX");
    p.spec = parseOptimizerSpec("grid+ln_sbplx", ProblemKind::kBounds, "algorithm", {"GRID"});
    p.own_global = OwnStage{"GRID", grid};
    p.max_evaluations = 40;
    return p;
  };
  std::vector<std::vector<double>> seen;
  OptimizationProblem p = problem();
  p.evaluate = [&](const std::vector<double>& x) {
    seen.push_back(x);
    return bumpy(x);
  };
  const OptimizationResult first = minimize(p, nullptr);
  REQUIRE(first.stages.size() == 2);
  CHECK(first.stages[0] == "GRID: 28 points");  // 70 % of 40
  CHECK(first.evaluations == 40);
  // The grid's best is x0 = 0.35 (bumpy's minimum in x0 is 0.3); SBPLX begins there.
  const std::vector<double> grid_best{-1.9 + 18 * 0.125, 1.5};
  REQUIRE(seen.size() == 40);
  CHECK(seen[28] == grid_best);
  CHECK(first.best.objective < bumpy(grid_best).objective);
  // Recorded, then replayed from the journal: the same run.
  {
    EvaluationJournal journal(f.string(), "own stage");
    CHECK(minimize(problem(), &journal).x == first.x);
  }
  EvaluationJournal journal(f.string(), "own stage");
  const OptimizationResult again = minimize(problem(), &journal);
  CHECK(again.replayed == 40);
  CHECK(again.x == first.x);
  CHECK(again.stages == first.stages);
  // Its name is an algorithm only where the problem has the stage.
  CHECK_THROWS_WITH_AS(parseOptimizerSpec("GRID", ProblemKind::kBounds), doctest::Contains("GN_DIRECT_L"),
                       ParamError);
  OptimizationProblem without = problem();
  without.own_global.reset();
  CHECK_THROWS_AS(minimize(without, nullptr), ParamError);
  fs::remove(f);
}
