#pragma once
// Derivative-free minimization with NLopt in stages: a global algorithm, then
// a local one from its best point (either may be left out), seeded, with a
// budget of evaluations, an optional checkpoint journal and a progress callback.
// NLopt stays out of this header.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace quadtrack::tune {

class EvaluationJournal;

/// Which problems an algorithm has to handle.
enum class ProblemKind {
  kBounds,      // box bounds only
  kConstrained  // box bounds and one inequality constraint c(x) <= 0
};

/// NLopt algorithm names (NLopt's own spelling, e.g. "GN_DIRECT_L", "LN_SBPLX").
struct OptimizerSpec {
  std::string global;  // empty: no global stage
  std::string local;   // empty: no local stage
  /// "GLOBAL+LOCAL", "GLOBAL" or "LOCAL".
  std::string name() const;
  bool operator==(const OptimizerSpec& o) const { return global == o.global && local == o.local; }
};

/// The names accepted for `kind`: globals, then locals. For kConstrained,
/// "AUGLAG" is NLopt's augmented Lagrangian around LN_SBPLX.
std::vector<std::string> globalAlgorithms(ProblemKind kind);
std::vector<std::string> localAlgorithms(ProblemKind kind);

/// Parses "GLOBAL+LOCAL", "GLOBAL" or "LOCAL" (case-insensitive). Throws
/// ParamError(key, "one of ...", text) listing the valid names. `own_globals`
/// are global stages of the caller's problem (OptimizationProblem::own_global),
/// accepted and listed after NLopt's.
OptimizerSpec parseOptimizerSpec(const std::string& text, ProblemKind kind,
                                 const std::string& key = "algorithm",
                                 const std::vector<std::string>& own_globals = {});

/// One evaluation: the objective and, for constrained problems, c(x) (<= 0 feasible).
struct Evaluation {
  double objective = 0.0;
  double constraint = 0.0;
};

/// What a problem's own stage evaluates through: counted, replayed from and
/// recorded in the journal, and best-tracked like NLopt's stages' points;
/// nullopt once the stage's budget is spent.
using StageEvaluator = std::function<std::optional<Evaluation>(const std::vector<double>&)>;

/// A global stage that knows the problem (a structured search NLopt's
/// general-purpose algorithms cannot make), run when spec.global is its name.
/// Deterministic like the objective, so that a checkpoint replays it.
struct OwnStage {
  std::string name;  // as --algorithm spells it, upper case
  /// From `start`, at most `budget` evaluations; returns its outcome in words
  /// (the stage's line in OptimizationResult::stages after "NAME: ").
  std::function<std::string(const std::vector<double>& start, int budget,
                            const StageEvaluator& evaluate)>
      run;
};

struct OptimizationProblem {
  std::vector<double> lower, upper;  // box bounds, lower < upper
  std::vector<double> start;         // first point of a local-only run; inside the bounds
  /// Deterministic: the same x gives the same values (checkpoints rely on it).
  std::function<Evaluation(const std::vector<double>&)> evaluate;
  ProblemKind kind = ProblemKind::kBounds;
  OptimizerSpec spec;
  int max_evaluations = 200;     // over both stages
  double global_share = 0.7;     // of the budget, when there are two stages
  double local_xtol_rel = 1e-4;  // local stage stops when steps are this small (relative)
  std::uint64_t seed = 1;        // NLopt's random algorithms (CRS2, ISRES, ...)
  double constraint_tolerance = 0.0;
  std::optional<OwnStage> own_global;  // used when spec.global == own_global->name
};

struct OptimizationProgress {
  int evaluations = 0;
  int max_evaluations = 0;
  int replayed = 0;  // taken from the checkpoint
  bool have_best = false;
  Evaluation best;
  bool best_feasible = false;
  double elapsed_s = 0.0;
  double remaining_s = 0.0;  // estimate from the evaluations computed so far
};
using ProgressCallback = std::function<void(const OptimizationProgress&)>;

struct OptimizationResult {
  std::vector<double> x;  // best point: feasible first, then lowest objective
  Evaluation best;
  bool feasible = false;
  int evaluations = 0;
  int replayed = 0;
  std::vector<std::string> stages;  // "GN_DIRECT_L: MAXEVAL_REACHED", ...
};

/// Runs the stages. Evaluations found in `journal` (may be null) are replayed,
/// new ones recorded. Throws ParamError for invalid bounds, and what `evaluate`
/// throws.
OptimizationResult minimize(const OptimizationProblem& problem, EvaluationJournal* journal,
                            const ProgressCallback& progress = nullptr);

}  // namespace quadtrack::tune
