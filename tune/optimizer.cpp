#include "quadtrack/tune/optimizer.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <nlopt.hpp>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/tune/checkpoint.hpp"

namespace quadtrack::tune {

namespace {

constexpr const char* kAugLag = "AUGLAG";
constexpr double kLocalInitialStep = 0.1;  // of each bound range

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

nlopt::algorithm algorithmFromName(const std::string& name) {
  if (name == kAugLag) return nlopt::AUGLAG;
  return static_cast<nlopt::algorithm>(nlopt_algorithm_from_string(name.c_str()));
}

std::string resultName(nlopt::result r) {
  return nlopt_result_to_string(static_cast<nlopt_result>(r));
}

using Clock = std::chrono::steady_clock;

// Counts, replays, records and remembers the best of every evaluation that the
// NLopt stages ask for.
class Runner {
 public:
  Runner(const OptimizationProblem& p, EvaluationJournal* journal, const ProgressCallback& progress)
      : p_(p), journal_(journal), progress_(progress), t0_(Clock::now()) {}

  static double objective(unsigned n, const double* x, double*, void* data) {
    return static_cast<Runner*>(data)->call(n, x).objective;
  }
  static double constraint(unsigned n, const double* x, double*, void* data) {
    return static_cast<Runner*>(data)->call(n, x).constraint;
  }

  void runStage(const std::string& name, int budget, const std::vector<double>& x0, bool local) {
    const unsigned n = static_cast<unsigned>(p_.lower.size());
    nlopt::opt opt(algorithmFromName(name), n);
    opt.set_lower_bounds(p_.lower);
    opt.set_upper_bounds(p_.upper);
    opt.set_min_objective(&Runner::objective, this);
    if (p_.kind == ProblemKind::kConstrained)
      opt.add_inequality_constraint(&Runner::constraint, this, p_.constraint_tolerance);
    opt.set_maxeval(budget);
    if (local) {
      std::vector<double> step(n);
      for (unsigned i = 0; i < n; ++i) step[i] = kLocalInitialStep * (p_.upper[i] - p_.lower[i]);
      if (name == kAugLag) {
        nlopt::opt sub(nlopt::LN_SBPLX, n);
        sub.set_xtol_rel(p_.local_xtol_rel);
        sub.set_initial_step(step);
        opt.set_local_optimizer(sub);
      } else {
        opt.set_initial_step(step);
      }
      opt.set_xtol_rel(p_.local_xtol_rel);
    }
    nlopt::srand(p_.seed);
    std::vector<double> x = x0;
    double f = 0.0;
    std::string status;
    try {
      status = resultName(opt.optimize(x, f));
    } catch (const nlopt::roundoff_limited&) {
      status = "ROUNDOFF_LIMITED";
    } catch (const nlopt::forced_stop&) {
      if (error_) std::rethrow_exception(error_);
      status = budget_spent_ ? "MAXEVAL_REACHED" : "FORCED_STOP";
    } catch (const std::runtime_error&) {
      if (error_) std::rethrow_exception(error_);
      status = "FAILURE";  // NLopt's generic failure; the best point so far stands
    }
    result_.stages.push_back(name + ": " + status);
  }

  void runOwnStage(const OwnStage& stage, int budget, const std::vector<double>& x0) {
    const int first = result_.evaluations;
    const StageEvaluator evaluate = [&](const std::vector<double>& x) -> std::optional<Evaluation> {
      if (x.size() != p_.lower.size())
        throw std::logic_error(stage.name + ": a point of " + std::to_string(x.size()) +
                               " values for " + std::to_string(p_.lower.size()) + " variables");
      if (result_.evaluations - first >= budget || result_.evaluations >= p_.max_evaluations)
        return std::nullopt;
      std::vector<double> inside = x;
      for (std::size_t i = 0; i < x.size(); ++i)
        inside[i] = std::clamp(x[i], p_.lower[i], p_.upper[i]);
      return this->evaluate(inside);
    };
    result_.stages.push_back(stage.name + ": " + stage.run(x0, budget, evaluate));
  }

  OptimizationResult finish() { return result_; }
  bool haveBest() const { return have_best_; }
  const std::vector<double>& bestX() const { return result_.x; }

 private:
  Evaluation call(unsigned n, const double* xp) {
    std::vector<double> x(xp, xp + n);
    // NLopt asks for the objective and the constraint at the same point apart.
    if (have_last_ && x == last_x_) return last_;
    // Some algorithms (DIRECT's first sweep) ask for more points than their
    // maxeval; the job's budget is what --max-evals says.
    if (result_.evaluations >= p_.max_evaluations) {
      budget_spent_ = true;
      throw nlopt::forced_stop();
    }
    Evaluation e;
    try {
      e = evaluate(x);
    } catch (...) {
      error_ = std::current_exception();
      throw nlopt::forced_stop();
    }
    last_x_ = x;
    last_ = e;
    have_last_ = true;
    return e;
  }

  Evaluation evaluate(const std::vector<double>& x) {
    ++result_.evaluations;
    Evaluation e;
    const auto recorded = journal_ ? journal_->find(x) : std::nullopt;
    if (recorded && recorded->size() == 2) {
      e = {(*recorded)[0], (*recorded)[1]};
      ++result_.replayed;
    } else {
      const Clock::time_point t = Clock::now();
      e = p_.evaluate(x);
      computed_s_ += std::chrono::duration<double>(Clock::now() - t).count();
      ++computed_;
      if (journal_) journal_->record(x, {e.objective, e.constraint});
    }
    const bool feasible =
        p_.kind == ProblemKind::kBounds || e.constraint <= p_.constraint_tolerance;
    const bool better =
        !have_best_ || (feasible && !result_.feasible) ||
        (feasible == result_.feasible && (feasible ? e.objective < result_.best.objective
                                                   : e.constraint < result_.best.constraint));
    if (better) {
      have_best_ = true;
      result_.x = x;
      result_.best = e;
      result_.feasible = feasible;
    }
    if (progress_) {
      OptimizationProgress pr;
      pr.evaluations = result_.evaluations;
      pr.max_evaluations = p_.max_evaluations;
      pr.replayed = result_.replayed;
      pr.have_best = have_best_;
      pr.best = result_.best;
      pr.best_feasible = result_.feasible;
      pr.elapsed_s = std::chrono::duration<double>(Clock::now() - t0_).count();
      pr.remaining_s = computed_ > 0 ? computed_s_ / computed_ *
                                           std::max(0, p_.max_evaluations - result_.evaluations)
                                     : 0.0;
      progress_(pr);
    }
    return e;
  }

  const OptimizationProblem& p_;
  EvaluationJournal* journal_;
  const ProgressCallback& progress_;
  Clock::time_point t0_;
  OptimizationResult result_;
  bool have_best_ = false;
  double computed_s_ = 0.0;
  int computed_ = 0;
  std::exception_ptr error_;
  bool budget_spent_ = false;
  std::vector<double> last_x_;
  Evaluation last_;
  bool have_last_ = false;
};

}  // namespace

std::string OptimizerSpec::name() const {
  if (global.empty()) return local;
  if (local.empty()) return global;
  return global + "+" + local;
}

std::vector<std::string> globalAlgorithms(ProblemKind kind) {
  if (kind == ProblemKind::kConstrained) return {"GN_ISRES", "GN_ORIG_DIRECT", "GN_ORIG_DIRECT_L"};
  return {"GN_DIRECT", "GN_DIRECT_L", "GN_DIRECT_L_RAND", "GN_CRS2_LM", "GN_ISRES", "GN_ESCH"};
}

std::vector<std::string> localAlgorithms(ProblemKind kind) {
  if (kind == ProblemKind::kConstrained) return {"LN_COBYLA", kAugLag};
  return {"LN_SBPLX", "LN_BOBYQA", "LN_NELDERMEAD", "LN_COBYLA", "LN_PRAXIS", "LN_NEWUOA_BOUND"};
}

OptimizerSpec parseOptimizerSpec(const std::string& text, ProblemKind kind, const std::string& key,
                                 const std::vector<std::string>& own_globals) {
  std::vector<std::string> globals = globalAlgorithms(kind);
  globals.insert(globals.end(), own_globals.begin(), own_globals.end());
  const std::vector<std::string> locals = localAlgorithms(kind);
  const std::string name = upper(text);
  const std::size_t plus = name.find('+');
  OptimizerSpec spec;
  bool ok = false;
  if (plus == std::string::npos) {
    if (contains(globals, name)) {
      spec.global = name;
      ok = true;
    } else if (contains(locals, name)) {
      spec.local = name;
      ok = true;
    }
  } else {
    spec.global = name.substr(0, plus);
    spec.local = name.substr(plus + 1);
    ok = contains(globals, spec.global) && contains(locals, spec.local);
  }
  if (!ok) {
    std::string list;
    for (const std::string& g : globals) list += (list.empty() ? "" : ", ") + g;
    std::string llist;
    for (const std::string& l : locals) llist += (llist.empty() ? "" : ", ") + l;
    throw ParamError(
        key,
        "GLOBAL+LOCAL, GLOBAL or LOCAL with GLOBAL one of " + list + " and LOCAL one of " + llist,
        "'" + text + "'");
  }
  return spec;
}

OptimizationResult minimize(const OptimizationProblem& p, EvaluationJournal* journal,
                            const ProgressCallback& progress) {
  const std::size_t n = p.lower.size();
  if (n == 0 || p.upper.size() != n || p.start.size() != n)
    throw ParamError("bounds", "one lower and upper bound and a start per variable", "a mismatch");
  for (std::size_t i = 0; i < n; ++i) {
    if (!(p.lower[i] < p.upper[i]) || !std::isfinite(p.lower[i]) || !std::isfinite(p.upper[i]))
      throw ParamError("bounds[" + std::to_string(i) + "]", "finite min < max",
                       formatNumber(p.lower[i]) + ":" + formatNumber(p.upper[i]));
  }
  if (p.max_evaluations < 1)
    throw ParamError("max_evaluations", "at least 1", std::to_string(p.max_evaluations));

  Runner runner(p, journal, progress);
  std::vector<double> start = p.start;
  for (std::size_t i = 0; i < n; ++i) start[i] = std::clamp(start[i], p.lower[i], p.upper[i]);
  int global_budget = 0;
  if (!p.spec.global.empty()) {
    global_budget =
        p.spec.local.empty()
            ? p.max_evaluations
            : std::max(1, static_cast<int>(std::lround(p.global_share * p.max_evaluations)));
    if (p.own_global && p.own_global->name == p.spec.global)
      runner.runOwnStage(*p.own_global, global_budget, start);
    else if (contains(globalAlgorithms(p.kind), p.spec.global))
      runner.runStage(p.spec.global, global_budget, start, false);
    else
      throw ParamError("algorithm", "a global stage of NLopt's or of the problem's own",
                       "'" + p.spec.global + "'");
  }
  if (!p.spec.local.empty()) {
    const int used = runner.finish().evaluations;
    const int budget = p.max_evaluations - used;
    if (budget > 0)
      runner.runStage(p.spec.local, budget, runner.haveBest() ? runner.bestX() : start, true);
  }
  return runner.finish();
}

}  // namespace quadtrack::tune
