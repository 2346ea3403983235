#include "quadtrack/tune/planner_tuning.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include "quadtrack/common/format.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/common/parallel.hpp"
#include "quadtrack/mpi/mpi.hpp"

namespace quadtrack::tune {

namespace fs = std::filesystem;

namespace {

constexpr double kMaxMethodClearance_m = 2.0;  // inflation_m, walk_clearance_m
constexpr int kPerturbationDraws = 50;
constexpr double kWilsonZ = 1.959963984540054;  // standard normal quantile at 97.5 %

double clearanceOf(const std::vector<CircleObstacle>& obstacles, const Eigen::Vector2d& p) {
  double c = std::numeric_limits<double>::infinity();
  for (const CircleObstacle& o : obstacles) c = std::min(c, (p - o.center_W).norm() - o.radius_m);
  return c;
}

void requireRange(const char* key, const GainRange& r) {
  if (!(std::isfinite(r.min) && std::isfinite(r.max) && r.min > 0.0 && r.min < r.max))
    throw ParamError(key, "MIN:MAX with 0 < MIN < MAX",
                     formatNumber(r.min) + ":" + formatNumber(r.max));
}

// A method's clearance setting, searched linearly.
void requireClearanceRange(const char* key, const GainRange& r) {
  if (!(std::isfinite(r.min) && std::isfinite(r.max) && r.min >= 0.0 && r.min < r.max &&
        r.max <= kMaxMethodClearance_m))
    throw ParamError(key,
                     "MIN:MAX with 0 <= MIN < MAX <= " + formatNumber(kMaxMethodClearance_m) + " m",
                     formatNumber(r.min) + ":" + formatNumber(r.max));
}

PlanOutcome planOne(const Scenario& world, const PlannerGains& gains, double min_clearance_m) {
  FieldParams field = world.field;
  field.eta = gains.eta;
  field.zeta = gains.zeta;
  field.q_star_m = gains.q_star_m;
  PlannerParams planner = world.planner;
  if (std::isfinite(gains.inflation_m)) planner.navigation.inflation_m = gains.inflation_m;
  if (std::isfinite(gains.walk_clearance_m)) planner.escape.walk_clearance_m = gains.walk_clearance_m;
  const PlanResult r =
      plan(PotentialField(field, world.goal_W, world.obstacles), planner, world.start_W);
  PlanOutcome o;
  o.status = r.status;
  o.min_clearance_m = r.min_clearance_m;
  const double straight_m = (world.goal_W - world.start_W).norm();
  o.length_ratio = straight_m > 0.0 ? r.path_length_m / straight_m : 1.0;
  o.success = r.reached() && r.min_clearance_m >= min_clearance_m;
  o.too_close = r.reached() && !o.success;
  return o;
}


std::vector<const Scenario*> pick(const std::vector<TuningWorld>& worlds,
                                  const std::vector<int>& idx) {
  std::vector<const Scenario*> out;
  for (int i : idx) out.push_back(&worlds[static_cast<std::size_t>(i)].scenario);
  return out;
}

std::vector<std::string> names(const std::vector<TuningWorld>& worlds,
                               const std::vector<int>& idx) {
  std::vector<std::string> out;
  for (int i : idx) out.push_back(worlds[static_cast<std::size_t>(i)].name);
  return out;
}

}  // namespace

PlannerGains tableIGains() {
  const FieldParams table = paper::scenario().field;
  return {table.eta, table.zeta, table.q_star_m};
}

void validate(const PlannerTuningParams& p) {
  using P = PlannerTuningParams;
  fields::validate(p, "");
  requireRange(fields::keyOf(&P::eta), p.eta);
  requireRange(fields::keyOf(&P::zeta), p.zeta);
  requireRange(fields::keyOf(&P::q_star_m), p.q_star_m);
  requireClearanceRange(fields::keyOf(&P::inflation_m), p.inflation_m);
  requireClearanceRange(fields::keyOf(&P::walk_clearance_m), p.walk_clearance_m);
}

std::vector<PlanOutcome> planWorlds(const std::vector<const Scenario*>& worlds,
                                    const PlannerGains& gains, double min_clearance_m, int jobs) {
  // Each MPI rank plans its own worlds (round-robin) in `jobs` threads; the
  // outcomes, gathered in world order, are the same on every rank and for
  // every rank count.
  const int n = static_cast<int>(worlds.size());
  std::vector<std::vector<double>> mine(worlds.size());
  parallelFor(n, jobs, [&](int i) {
    if (!mpi::owns(i)) return;
    const PlanOutcome o = planOne(*worlds[static_cast<std::size_t>(i)], gains, min_clearance_m);
    mine[static_cast<std::size_t>(i)] = {static_cast<double>(o.status), o.success ? 1.0 : 0.0,
                                         o.too_close ? 1.0 : 0.0, o.min_clearance_m,
                                         o.length_ratio};
  });
  const std::vector<std::vector<double>> all = mpi::allGather(n, mine);
  std::vector<PlanOutcome> out(worlds.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::vector<double>& v = all[i];
    out[i].status = static_cast<PlanStatus>(static_cast<int>(v[0]));
    out[i].success = v[1] != 0.0;
    out[i].too_close = v[2] != 0.0;
    out[i].min_clearance_m = v[3];
    out[i].length_ratio = v[4];
  }
  return out;
}

WorldSetStats summarize(const std::vector<PlanOutcome>& outcomes) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  WorldSetStats s;
  s.worlds = static_cast<int>(outcomes.size());
  double clearance_sum = 0.0, ratio_sum = 0.0;
  int with_obstacles = 0;
  s.worst_clearance_m = std::numeric_limits<double>::infinity();
  s.worst_length_ratio = 0.0;
  for (const PlanOutcome& o : outcomes) {
    if (std::isfinite(o.min_clearance_m)) {
      clearance_sum += o.min_clearance_m;
      s.worst_clearance_m = std::min(s.worst_clearance_m, o.min_clearance_m);
      ++with_obstacles;
    }
    if (o.success) {
      ++s.successes;
      ratio_sum += o.length_ratio;
      s.worst_length_ratio = std::max(s.worst_length_ratio, o.length_ratio);
    } else if (o.too_close) {
      ++s.failures[PlanFailure::kTooClose];
    } else {
      // Spelt as the status: a status that is not a failure cannot be here.
      ++s.failures[fields::parseName<PlanFailure>(statusName(o.status)).value()];
    }
  }
  s.mean_clearance_m = with_obstacles > 0 ? clearance_sum / with_obstacles : nan;
  if (with_obstacles == 0) s.worst_clearance_m = nan;
  const int failures = s.worlds - s.successes;
  if (s.successes > 0) {
    s.mean_length_ratio = ratio_sum / s.successes;
    s.objective = failures + (1.0 - 1.0 / std::max(1.0, s.mean_length_ratio));
  } else {
    s.mean_length_ratio = nan;
    s.worst_length_ratio = nan;
    s.objective = failures + 1.0;
  }
  return s;
}

SuccessInterval wilsonInterval95(int successes, int trials) {
  if (trials <= 0) return {};
  const double n = trials, p = static_cast<double>(successes) / n, z2 = kWilsonZ * kWilsonZ;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half =
      kWilsonZ / (1.0 + z2 / n) * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  // At k = 0 and k = n the closed forms are exactly 0 and 1; round-off is not.
  return {successes <= 0 ? 0.0 : std::max(0.0, centre - half),
          successes >= trials ? 1.0 : std::min(1.0, centre + half)};
}

Scenario perturbedWorld(const Scenario& world, double size_m, double min_clearance_m,
                        std::uint64_t seed, int world_index, int copy) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(world_index), static_cast<std::uint32_t>(copy),
                    0x70657274u};
  std::mt19937_64 rng(seq);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto shift = [&] {
    const double angle = 2.0 * M_PI * unit(rng), length = size_m * std::sqrt(unit(rng));
    return Eigen::Vector2d(length * std::cos(angle), length * std::sin(angle));
  };
  // A copy may not bring start or goal closer to an obstacle than the
  // clearance asked for (or than the world itself has them, when closer).
  const double start_floor = std::min(min_clearance_m, clearanceOf(world.obstacles, world.start_W));
  const double goal_floor = std::min(min_clearance_m, clearanceOf(world.obstacles, world.goal_W));
  for (int draw = 0; draw < kPerturbationDraws; ++draw) {
    Scenario s = world;
    s.start_W += shift();
    s.goal_W += shift();
    for (CircleObstacle& o : s.obstacles) o.center_W += shift();
    const double start_c = clearanceOf(s.obstacles, s.start_W);
    const double goal_c = clearanceOf(s.obstacles, s.goal_W);
    if (start_c > 0.0 && goal_c > 0.0 && start_c >= start_floor && goal_c >= goal_floor) return s;
  }
  throw ParamError(fields::keyOf(&PlannerTuningParams::perturbation_m),
                   "a size whose perturbed copies keep start and goal " +
                       formatNumber(min_clearance_m) + " m from every obstacle",
                   formatNumber(size_m) + " m: no such copy of world " +
                       std::to_string(world_index) + " in " + std::to_string(kPerturbationDraws) +
                       " draws");
}

std::string describeObjective(double objective, int worlds) {
  const double failures = std::floor(objective);
  const double fraction = objective - failures;
  const int successes = worlds - static_cast<int>(failures);
  std::string text =
      std::to_string(std::max(0, successes)) + "/" + std::to_string(worlds) + " succeed";
  if (successes > 0 && fraction < 1.0) text += ", length ratio " + formatSignificant(1.0 / (1.0 - fraction), 4);
  return text;
}

WorldSplit splitWorlds(int count, double holdout_fraction, std::uint64_t seed) {
  int held = static_cast<int>(std::lround(holdout_fraction * count));
  if (holdout_fraction > 0.0 && count >= 2) held = std::max(held, 1);
  held = std::min(held, count - 1);
  std::vector<int> order(static_cast<std::size_t>(count));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  WorldSplit split;
  split.holdout.assign(order.begin(), order.begin() + std::max(0, held));
  split.training.assign(order.begin() + std::max(0, held), order.end());
  std::sort(split.holdout.begin(), split.holdout.end());
  std::sort(split.training.begin(), split.training.end());
  return split;
}

int plansPerEvaluation(int world_count, const PlannerTuningParams& p) {
  const int training =
      static_cast<int>(splitWorlds(world_count, p.holdout_fraction, p.seed).training.size());
  return training * (1 + (p.perturbation_m > 0.0 ? p.perturbed_copies : 0));
}

std::string plannerTuningJob(const std::vector<TuningWorld>& worlds, const PlannerTuningParams& p) {
  std::string job = "tune planner\n";
  for (const TuningWorld& w : worlds) job += w.name + "\n" + io::toYaml(w.scenario);
  job += "min_clearance " + io::exactNumber(p.min_clearance_m) + "\neta " +
         io::exactNumber(p.eta.min) + " " + io::exactNumber(p.eta.max) + "\nzeta " +
         io::exactNumber(p.zeta.min) + " " + io::exactNumber(p.zeta.max) + "\nq_star " +
         io::exactNumber(p.q_star_m.min) + " " + io::exactNumber(p.q_star_m.max) + "\ninflation " +
         io::exactNumber(p.inflation_m.min) + " " + io::exactNumber(p.inflation_m.max) +
         "\nwalk_clearance " + io::exactNumber(p.walk_clearance_m.min) + " " +
         io::exactNumber(p.walk_clearance_m.max) + "\nmax_evals " +
         std::to_string(p.max_evaluations) + "\nperturbation " +
         io::exactNumber(p.perturbation_m) + " " + std::to_string(p.perturbed_copies) +
         "\nalgorithm " + p.algorithm.name() + "\nholdout " +
         io::exactNumber(p.holdout_fraction) + "\nseed " + std::to_string(p.seed) + "\n";
  return job;
}

PlannerTuningResult tunePlanner(const std::vector<TuningWorld>& worlds,
                                const PlannerTuningParams& p, EvaluationJournal* journal,
                                const ProgressCallback& progress) {
  validate(p);
  if (worlds.empty()) throw ParamError("worlds", "at least one world", "none");
  // The worlds share epsilon and goal_tolerance (loadTuningWorlds checks it).
  const PlannerParams& descent = worlds.front().scenario.planner;
  const double zeta_floor = descent.epsilon / descent.goal_tolerance_m;
  if (!(p.zeta.min > zeta_floor)) {
    throw ParamError(fields::keyOf(&PlannerTuningParams::zeta),
                     "MIN > planner.epsilon / planner.goal_tolerance = " +
                         formatNumber(zeta_floor) +
                         " of the worlds (with a smaller zeta a plan stops short of the goal)",
                     formatNumber(p.zeta.min) + ":" + formatNumber(p.zeta.max));
  }
  const WorldSplit split = splitWorlds(static_cast<int>(worlds.size()), p.holdout_fraction, p.seed);
  const std::vector<const Scenario*> training = pick(worlds, split.training);
  if (mpi::size() > static_cast<int>(training.size()))
    throw ParamError("mpirun -np",
                     "at most " + std::to_string(training.size()) +
                         " ranks (one tuning world each at least)",
                     std::to_string(mpi::size()) + " ranks");
  const std::vector<const Scenario*> holdout = pick(worlds, split.holdout);

  // The objective's worlds: the tuning worlds, then their perturbed copies
  // (all drawn before the first evaluation, the same on every MPI rank).
  const int copies = p.perturbation_m > 0.0 ? p.perturbed_copies : 0;
  std::vector<Scenario> perturbed;
  perturbed.reserve(training.size() * static_cast<std::size_t>(copies));
  for (int i : split.training) {
    for (int k = 0; k < copies; ++k) {
      try {
        perturbed.push_back(perturbedWorld(worlds[static_cast<std::size_t>(i)].scenario,
                                           p.perturbation_m, p.min_clearance_m, p.seed, i, k));
      } catch (const ParamError& e) {
        throw ParamError(e.key(), e.expected(),
                         formatNumber(p.perturbation_m) + " m: no such copy of " +
                             worlds[static_cast<std::size_t>(i)].name + " in " +
                             std::to_string(kPerturbationDraws) + " draws");
      }
    }
  }
  std::vector<const Scenario*> objective_worlds = training;
  for (const Scenario& w : perturbed) objective_worlds.push_back(&w);

  // `navigation` descends a navigation function that does not use the gains:
  // its own clearance setting, planner.navigation.inflation, is tuned instead.
  const bool navigation = descent.method == PlannerMethod::kNavigation;
  PlannerGains table = tableIGains();
  if (navigation) table.inflation_m = descent.navigation.inflation_m;
  // `escape`'s random walks keep their own clearance: tuned with the gains.
  const bool escape = descent.method == PlannerMethod::kEscape;
  if (escape) table.walk_clearance_m = descent.escape.walk_clearance_m;
  const auto gainsAt = [&](const std::vector<double>& x) {
    if (navigation) {
      PlannerGains g = table;
      g.inflation_m = x[0];
      return g;
    }
    PlannerGains g{std::exp(x[0]), std::exp(x[1]), std::exp(x[2])};
    if (escape) g.walk_clearance_m = x[3];
    return g;
  };
  OptimizationProblem problem;
  if (navigation) {
    problem.lower = {p.inflation_m.min};
    problem.upper = {p.inflation_m.max};
    problem.start = {descent.navigation.inflation_m};
  } else {
    problem.lower = {std::log(p.eta.min), std::log(p.zeta.min), std::log(p.q_star_m.min)};
    problem.upper = {std::log(p.eta.max), std::log(p.zeta.max), std::log(p.q_star_m.max)};
    problem.start = {std::log(table.eta), std::log(table.zeta), std::log(table.q_star_m)};
    if (escape) {
      problem.lower.push_back(p.walk_clearance_m.min);
      problem.upper.push_back(p.walk_clearance_m.max);
      problem.start.push_back(descent.escape.walk_clearance_m);
    }
  }
  problem.kind = ProblemKind::kBounds;
  problem.spec = p.algorithm;
  problem.max_evaluations = p.max_evaluations;
  problem.seed = p.seed;
  problem.evaluate = [&](const std::vector<double>& x) {
    return Evaluation{
        summarize(planWorlds(objective_worlds, gainsAt(x), p.min_clearance_m, p.jobs)).objective,
        0.0};
  };
  const OptimizationResult opt = minimize(problem, journal, progress);

  PlannerTuningResult r;
  r.evaluations = opt.evaluations;
  r.replayed = opt.replayed;
  r.stages = opt.stages;
  r.training = names(worlds, split.training);
  r.holdout = names(worlds, split.holdout);
  r.tuned = gainsAt(opt.x);
  const auto statsOn = [&](const std::vector<const Scenario*>& set, const PlannerGains& gains) {
    return summarize(planWorlds(set, gains, p.min_clearance_m, p.jobs));
  };
  r.perturbed_before = statsOn(objective_worlds, table);
  r.perturbed_after = statsOn(objective_worlds, r.tuned);
  // A tie keeps Table I too: the tuner found nothing better.
  if (r.perturbed_before.objective <= r.perturbed_after.objective) {
    r.warnings.push_back(navigation ? "the tuner found no inflation better than the worlds' own "
                                      "within its budget: it is kept"
                                    : "the tuner found nothing better than Table I on the tuning "
                                      "worlds within its budget: Table I's gains are kept");
    r.tuned = table;
    r.perturbed_after = r.perturbed_before;
  }
  const std::vector<PlanOutcome> tuned_training =
      planWorlds(training, r.tuned, p.min_clearance_m, p.jobs);
  r.before = statsOn(training, table);
  r.after = summarize(tuned_training);
  r.holdout_before = statsOn(holdout, table);
  r.holdout_after = statsOn(holdout, r.tuned);
  r.holdout_ci_before = wilsonInterval95(r.holdout_before.successes, r.holdout_before.worlds);
  r.holdout_ci_after = wilsonInterval95(r.holdout_after.successes, r.holdout_after.worlds);

  r.worst_success_clearance_m = std::numeric_limits<double>::quiet_NaN();
  for (const PlanOutcome& o : tuned_training)
    if (o.success && std::isfinite(o.min_clearance_m) &&
        !(o.min_clearance_m >= r.worst_success_clearance_m))
      r.worst_success_clearance_m = o.min_clearance_m;

  if (holdout.empty()) {
    r.warnings.push_back(
        "no world held out (one world, or --holdout 0): the table shows only "
        "the tuning worlds");
  } else if (r.holdout_after.worlds < kMinUsefulHoldout ||
             r.holdout_ci_after.width() > kMaxUsefulCiWidth) {
    r.warnings.push_back(
        std::to_string(r.holdout_after.worlds) +
        " worlds held out: the 95 % interval of the tuned held-out success rate is [" +
        formatSignificant(r.holdout_ci_after.lo, 4) + ", " + formatSignificant(r.holdout_ci_after.hi, 4) +
        "], too wide to tell the tuned gains from Table I (wanted: at least " +
        std::to_string(kMinUsefulHoldout) + " held-out worlds and a width <= " +
        formatSignificant(kMaxUsefulCiWidth, 4) + "; generate more worlds or raise --holdout)");
  }
  // navigation's path keeps the inflation by construction, on any world: its
  // tuned value sits at the bound without the risk the warning is about.
  if (!navigation && std::isfinite(r.worst_success_clearance_m) &&
      r.worst_success_clearance_m < p.min_clearance_m + kClearanceBoundTolerance_m) {
    r.warnings.push_back(
        "the tuned gains sit at the clearance bound: a successful tuning plan keeps only " +
        formatSignificant(r.worst_success_clearance_m, 4) + " m for --min-clearance " + formatSignificant(p.min_clearance_m, 4) +
        " m (within " + formatSignificant(kClearanceBoundTolerance_m, 4) +
        " m): on other worlds such plans come closer; " +
        "ask for more clearance than the robot needs, or raise --perturbation / "
        "--perturbed-copies");
  }
  r.planner.field = worlds.front().scenario.field;
  r.planner.planner = worlds.front().scenario.planner;
  r.planner.field.eta = r.tuned.eta;
  r.planner.field.zeta = r.tuned.zeta;
  r.planner.field.q_star_m = r.tuned.q_star_m;
  if (navigation) r.planner.planner.navigation.inflation_m = r.tuned.inflation_m;
  if (escape) r.planner.planner.escape.walk_clearance_m = r.tuned.walk_clearance_m;
  return r;
}

std::vector<TuningWorld> loadTuningWorlds(const std::vector<std::string>& paths) {
  std::vector<TuningWorld> worlds;
  for (const std::string& path : paths)
    for (const std::string& f : io::scenarioFiles(path)) worlds.push_back({f, io::loadScenario(f)});
  if (worlds.empty())
    throw ParamError("paths", "at least one scenario file or folder", "none");

  // One planner section for all worlds, but for the gains being tuned (eta,
  // zeta, Q*): any other field that differs from the first world's is named.
  const TuningWorld& first = worlds.front();
  const io::PlannerConfig reference{first.scenario.field, first.scenario.planner};
  for (const TuningWorld& w : worlds) {
    io::PlannerConfig mine{w.scenario.field, w.scenario.planner};
    mine.field.eta = reference.field.eta;
    mine.field.zeta = reference.field.zeta;
    mine.field.q_star_m = reference.field.q_star_m;
    if (const auto d = fields::firstDifference(mine, reference, "")) {
      throw io::InputError(w.name, d->key,
                           "the same value as in " + first.name + " (" + d->theirs +
                               "): tune planner finds one planner section for all worlds",
                           d->mine);
    }
  }
  return worlds;
}

}  // namespace quadtrack::tune
