#pragma once
// Planner gain tuning (`tune planner`): eta, zeta and Q* of eqs. (3)/(6) over a
// set of worlds. A plan succeeds when it reaches the goal and no iterate comes
// closer than a clearance to an obstacle; the tuner maximises the success rate,
// then minimises the mean path length over straight-line length, with NLopt's
// derivative-free algorithms on log-scaled gains. A seeded part of the worlds
// is held out: the tuner never sees it, and the before/after table reports it.
// So that the gains do not fit the tuning worlds' exact geometry (and skim
// their obstacles at exactly the clearance), the objective also plans seeded
// perturbed copies of every tuning world: start, goal and obstacle centres
// moved by up to a perturbation size.

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "quadtrack/io/config.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/tune/optimizer.hpp"

namespace quadtrack::tune {

struct TuningWorld {
  std::string name;  // where it came from (file path)
  Scenario scenario;
};

/// The tuned gains (and method parameter).
struct PlannerGains {
  double eta = 0.1;       // repulsive gain, eq. (3)
  double zeta = 1.0;      // attractive gain, eq. (6)
  double q_star_m = 1.5;  // obstacle influence distance Q* [m]
  /// planner.navigation.inflation [m] for worlds of method navigation (whose
  /// navigation function ignores the three gains); NaN: each world's own.
  double inflation_m = std::numeric_limits<double>::quiet_NaN();
  /// planner.escape.walk_clearance [m] for worlds of method escape, tuned
  /// with the gains; NaN: each world's own.
  double walk_clearance_m = std::numeric_limits<double>::quiet_NaN();
};
/// Table I: eta = 0.1, zeta = 1, Q* = 1.5 m.
PlannerGains tableIGains();

struct GainRange {
  double min = 0.0;
  double max = 0.0;
  bool operator==(const GainRange& o) const { return min == o.min && max == o.max; }
};

struct PlannerTuningParams {
  double min_clearance_m = 0.0;  // required clearance of a successful plan [m], >= 0
  GainRange eta{1e-3, 10.0};     // searched in log scale
  /// Its MIN must exceed the worlds' epsilon / goal_tolerance (0.1 for the
  /// default planner section): below it a plan stops short of the goal.
  GainRange zeta{0.2, 50.0};
  GainRange q_star_m{0.2, 5.0};  // [m]
  /// Worlds of method navigation: planner.navigation.inflation is tuned in
  /// place of the gains, linearly within this [m], 0 <= MIN < MAX <= 2.
  GainRange inflation_m{0.0, 0.5};
  /// Worlds of method escape: planner.escape.walk_clearance is tuned with the
  /// gains, linearly within this [m], 0 <= MIN < MAX <= 2.
  GainRange walk_clearance_m{0.0, 0.5};
  int max_evaluations = 200;     // objective evaluations (each plans every tuning world)
  /// Start, goal and every obstacle centre of a perturbed copy move by a
  /// seeded random vector of length <= this [m], in [0, 1]; 0: no copies.
  double perturbation_m = 0.3;
  int perturbed_copies = 4;  // perturbed copies of each tuning world in the objective, [0, 100]
  OptimizerSpec algorithm{"GN_DIRECT_L", "LN_SBPLX"};
  double holdout_fraction = 0.25;  // share of the worlds held out, [0, 1)
  std::uint64_t seed = 1;          // split and NLopt's random algorithms
  int jobs = 1;                    // threads planning worlds in parallel

  /// The settings of `tune planner` (its flags); the gain ranges' MIN < MAX is
  /// validate()'s.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = PlannerTuningParams;
    a(field("min_clearance", &P::min_clearance_m).unit("m").nonNegative().flag("--min-clearance")
          .doc("a successful plan keeps at least this from every obstacle"));
    a(field("eta", &P::eta).optional().flag("--eta").doc("bounds of eta, searched in log scale"));
    a(field("zeta", &P::zeta).optional().flag("--zeta").doc("bounds of zeta, searched in log scale"));
    a(field("q_star", &P::q_star_m).unit("m").optional().flag("--q-star")
          .doc("bounds of Q*, searched in log scale"));
    a(field("inflation", &P::inflation_m).unit("m").optional().flag("--inflation")
          .doc("bounds of planner.navigation.inflation for worlds of method navigation"));
    a(field("walk_clearance", &P::walk_clearance_m).unit("m").optional().flag("--walk-clearance")
          .doc("bounds of planner.escape.walk_clearance for worlds of method escape"));
    a(field("max_evaluations", &P::max_evaluations).in(1, 1e6).expect("an integer in [1, 1e6]")
          .optional().flag("--max-evals").doc("objective evaluations"));
    a(field("perturbation", &P::perturbation_m).unit("m").in(0.0, 1.0).noun("a length").optional()
          .flag("--perturbation").doc("start, goal and obstacles of a perturbed copy move by up to this"));
    a(field("perturbed_copies", &P::perturbed_copies).in(0, 100).optional()
          .flag("--perturbed-copies").doc("perturbed copies of each tuning world"));
    a(field("algorithm", &P::algorithm).optional().flag("--algorithm")
          .doc("NLopt GLOBAL+LOCAL, GLOBAL or LOCAL"));
    a(field("holdout", &P::holdout_fraction).interval(0.0, 1.0, false, true).noun("a fraction")
          .optional().flag("--holdout").doc("share of the worlds held out"));
    a(field("seed", &P::seed).optional().flag("--seed").doc("seed of the split and of NLopt"));
    a(field("jobs", &P::jobs).in(1, 256).optional().flag("--jobs")
          .doc("threads planning worlds in parallel"));
  }
};

/// Throws ParamError keyed by the field (PlannerTuningParams::Describe's
/// keys: "min_clearance", "eta", ...) for values out of range, min >= max.
void validate(const PlannerTuningParams& params);

/// One world planned with some gains.
struct PlanOutcome {
  PlanStatus status = PlanStatus::kMaxIterations;
  bool success = false;          // reached and min_clearance >= the required clearance
  bool too_close = false;        // reached, but closer than the required clearance
  double min_clearance_m = 0.0;  // over the iterates, as `plan` reports (+inf without obstacles)
  double length_ratio = 0.0;     // path length / straight start-goal distance
};

/// Plans every world with `gains` (each world's other settings kept) in `jobs`
/// threads; the outcomes are in the worlds' order whatever the thread count.
std::vector<PlanOutcome> planWorlds(const std::vector<const Scenario*>& worlds,
                                    const PlannerGains& gains, double min_clearance_m, int jobs);

/// Why a tuning plan is not a success: its status (each but reached, spelt as
/// PlanStatus is) or reached too close to an obstacle. In name order: the
/// order of the reports' rows and JSON keys.
enum class PlanFailure {
  kCollision, kLocalMinimum, kMaxIterations, kMaximum, kSaddle, kStalled, kTooClose
};
inline constexpr std::array<fields::EnumName<PlanFailure>, 7> kPlanFailureNames{{
    {PlanFailure::kCollision, "collision"},
    {PlanFailure::kLocalMinimum, "local_minimum"},
    {PlanFailure::kMaxIterations, "max_iterations"},
    {PlanFailure::kMaximum, "maximum"},
    {PlanFailure::kSaddle, "saddle"},
    {PlanFailure::kStalled, "stalled"},
    {PlanFailure::kTooClose, "too_close"}}};
constexpr const auto& enumNames(PlanFailure) { return kPlanFailureNames; }

/// Success rate, failures by reason, clearance and length ratio of a set of plans.
struct WorldSetStats {
  int worlds = 0;
  int successes = 0;
  fields::EnumCounts<PlanFailure> failures;
  double mean_clearance_m = 0.0;    // over plans in worlds with obstacles; NaN if none
  double worst_clearance_m = 0.0;   // smallest; NaN if none
  double mean_length_ratio = 0.0;   // over successes; NaN if none
  double worst_length_ratio = 0.0;  // largest over successes; NaN if none
  /// What the tuner minimises: failures + (1 - 1 / mean_length_ratio), or
  /// failures + 1 without a success. The fraction is below 1, so one more
  /// success always beats any length ratio (lexicographic order).
  double objective = 0.0;

  double successRate() const { return worlds > 0 ? static_cast<double>(successes) / worlds : 0.0; }
};
WorldSetStats summarize(const std::vector<PlanOutcome>& outcomes);

/// Wilson score interval of a success rate at 95 % confidence (z = 1.96):
/// {lo, hi} within [0, 1]; {0, 1} for no trials.
struct SuccessInterval {
  double lo = 0.0;
  double hi = 1.0;
  double width() const { return hi - lo; }
};
SuccessInterval wilsonInterval95(int successes, int trials);

/// Held-out parts smaller than this, or whose tuned success interval is wider
/// than kMaxUsefulCiWidth, say little about the tuned gains: a warning says so.
constexpr int kMinUsefulHoldout = 20;
constexpr double kMaxUsefulCiWidth = 0.3;
/// Tuned gains whose worst successful tuning plan keeps less than
/// --min-clearance + this sit at the clearance bound: a warning says so [m].
constexpr double kClearanceBoundTolerance_m = 0.01;

/// Copy `copy` of `world` for the objective: start, goal and obstacle centres
/// each moved by a random vector of length <= size_m, drawn from (seed,
/// world_index, copy) alone, redrawn until start and goal keep
/// `min_clearance_m` from every obstacle. Throws ParamError("perturbation_m")
/// when no such copy is found in a few dozen draws.
Scenario perturbedWorld(const Scenario& world, double size_m, double min_clearance_m,
                        std::uint64_t seed, int world_index, int copy);

/// "18/20 succeed, length ratio 1.083" from an objective value over `worlds` worlds.
std::string describeObjective(double objective, int worlds);

/// Which worlds are held out: round(fraction * n) of them (at least one when
/// fraction > 0 and n >= 2, never all), drawn with the seed; both lists ascending.
struct WorldSplit {
  std::vector<int> training;
  std::vector<int> holdout;
};
WorldSplit splitWorlds(int count, double holdout_fraction, std::uint64_t seed);

/// The plans of one objective evaluation of tunePlanner over `world_count`
/// worlds: the tuning part of their split and its perturbed copies (the count
/// describeObjective takes).
int plansPerEvaluation(int world_count, const PlannerTuningParams& params);

struct PlannerTuningResult {
  PlannerGains tuned;
  io::PlannerConfig planner;                    // the worlds' planner section with the tuned gains
  WorldSetStats before, after;                  // tuning worlds: Table I, tuned
  WorldSetStats holdout_before, holdout_after;  // held-out worlds
  /// The objective's plans: tuning worlds and their perturbed copies
  /// (equal to before/after without copies).
  WorldSetStats perturbed_before, perturbed_after;
  SuccessInterval holdout_ci_before, holdout_ci_after;  // Wilson 95 % of the held-out success
  double worst_success_clearance_m = 0.0;  // tuned, over successful tuning plans; NaN if none
  std::vector<std::string> training, holdout;   // world names
  int evaluations = 0;
  int replayed = 0;                 // evaluations taken from the checkpoint
  std::vector<std::string> stages;  // NLopt stages and how they ended
  std::vector<std::string> warnings;
};

/// Everything that changes the result (worlds as parsed, parameters except
/// `jobs`), for the checkpoint's fingerprint.
std::string plannerTuningJob(const std::vector<TuningWorld>& worlds,
                             const PlannerTuningParams& params);

/// Tunes on the training part. `journal` (may be null) replays and records
/// evaluations. Throws ParamError for invalid params (keyed by the field; "zeta"
/// also when its MIN is too small for the worlds) or no worlds ("worlds").
PlannerTuningResult tunePlanner(const std::vector<TuningWorld>& worlds,
                                const PlannerTuningParams& params, EvaluationJournal* journal,
                                const ProgressCallback& progress = nullptr);

/// Worlds from folders (every *.yaml / *.yml in it, sorted by name) and files.
/// Throws ParamError("paths") for no paths, io::InputError naming the file: unreadable or broken scenario, a
/// folder without scenarios, or planner settings other than eta, zeta and Q*
/// that differ from the first world's (the tuner finds one planner section).
std::vector<TuningWorld> loadTuningWorlds(const std::vector<std::string>& paths);

}  // namespace quadtrack::tune
