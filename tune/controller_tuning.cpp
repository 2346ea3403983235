#include "quadtrack/tune/controller_tuning.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/control/controller.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/common/parallel.hpp"
#include "quadtrack/mpi/mpi.hpp"

namespace quadtrack::tune {

namespace {

constexpr double kStartSpeedShare = 0.9;  // the start's peak speed, fraction of the limit

// Settle cost of one step: the 1 % crossing interpolated between samples.
double settleCost(const TrackResult& t, double dt_s, double duration_s) {
  const std::vector<TrackSample>& s = t.samples;
  const double e0 = s.front().e_H.norm();
  if (e0 == 0.0) return 0.0;
  const double threshold = TrackResult::kSettleFraction * e0;
  std::size_t last_above = 0;
  for (std::size_t k = s.size(); k-- > 0;) {
    if (s[k].e_H.norm() >= threshold) {
      last_above = k;
      break;
    }
  }
  if (last_above + 1 >= s.size()) {
    return duration_s * (1.0 + std::log(s.back().e_H.norm() / threshold));
  }
  const double above = s[last_above].e_H.norm(), below = s[last_above + 1].e_H.norm();
  return s[last_above].t_s + (above - threshold) / (above - below) * dt_s;
}

Eigen::Matrix3d gainAt(const std::vector<double>& x, GainForm form) {
  if (form == GainForm::kDiagonal)
    return Eigen::Vector3d(std::exp(x[0]), std::exp(x[1]), std::exp(x[2])).asDiagonal();
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(0, 0) = std::exp(x[0]);
  L(1, 0) = x[1];
  L(1, 1) = std::exp(x[2]);
  L(2, 0) = x[3];
  L(2, 1) = x[4];
  L(2, 2) = std::exp(x[5]);
  return L * L.transpose();
}

std::vector<double> coordinatesOf(const Eigen::Matrix3d& K, GainForm form) {
  if (form == GainForm::kDiagonal) return {std::log(K(0, 0)), std::log(K(1, 1)), std::log(K(2, 2))};
  const Eigen::Matrix3d L = K.llt().matrixL();
  return {std::log(L(0, 0)), L(1, 0), std::log(L(1, 1)), L(2, 0), L(2, 1), std::log(L(2, 2))};
}

}  // namespace

const char* gainFormName(GainForm form) { return fields::nameOf(form); }

GainForm gainFormFromName(const std::string& name) {
  if (const std::optional<GainForm> form = fields::parseName<GainForm>(name)) return *form;
  throw ParamError(fields::keyOf(&ControllerTuningParams::form), "'diagonal' or 'full'",
                   "'" + name + "'");
}

namespace {
constexpr double kMinGain_1_s = 1e-3;
constexpr double kMaxGain_1_s = 1e4;
}  // namespace

void validate(const ControllerTuningParams& p) {
  using P = ControllerTuningParams;
  fields::validate(p, "");
  // Gains beyond [1e-3, 1e4] 1/s settle in hours or need a step below the
  // integrator's; at 1e-300 the Cholesky factor underflows to a singular K.
  if (!(p.k_min >= kMinGain_1_s && p.k_min < p.k_max && p.k_max <= kMaxGain_1_s)) {
    const bool min_ok = p.k_min >= kMinGain_1_s && p.k_min < p.k_max;
    throw ParamError(fields::keyOf(min_ok ? &P::k_max : &P::k_min),
                     "MIN:MAX with 0.001 <= MIN < MAX <= 10000 [1/s]",
                     formatNumber(p.k_min) + ":" + formatNumber(p.k_max));
  }
}

GainEvaluation evaluateGain(const io::LegConfig& config, const Eigen::Matrix3d& K,
                            const ControllerTuningParams& p) {
  ControllerParams c = config.controller;
  c.K = K;
  c.max_joint_speed_rad_s = std::numeric_limits<double>::infinity();
  validate(c);
  GainEvaluation ev;
  ev.K = K;
  // Each MPI rank simulates its own directions (round-robin) in `jobs`
  // threads; the outcomes, gathered in direction order, are the same on every
  // rank and for every rank count, and so is everything computed from them.
  const int n = p.directions;
  std::vector<std::vector<double>> mine(static_cast<std::size_t>(n));
  parallelFor(n, p.jobs, [&](int k) {
    if (!mpi::owns(k)) return;
    const TrackResult t = simulateCrabStep(config.leg, c, p.step_r_m, 2.0 * M_PI * k / n);
    mine[static_cast<std::size_t>(k)] = {t.converged ? 1.0 : 0.0, t.settle_time_s,
                                         t.max_joint_speed_rad_s,
                                         settleCost(t, c.dt_s, c.duration_s)};
  });
  const std::vector<std::vector<double>> all = mpi::allGather(n, mine);
  ev.directions.resize(static_cast<std::size_t>(n));
  std::vector<double> costs(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const std::vector<double>& v = all[static_cast<std::size_t>(k)];
    DirectionOutcome& d = ev.directions[static_cast<std::size_t>(k)];
    d.beta_rad = 2.0 * M_PI * k / n;
    d.converged = v[0] != 0.0;
    d.settle_time_s = v[1];
    d.peak_joint_speed_rad_s = v[2];
    costs[static_cast<std::size_t>(k)] = v[3];
  }
  ev.objective = *std::max_element(costs.begin(), costs.end());
  bool all_settled = true;
  for (const DirectionOutcome& d : ev.directions) {
    ev.peak_joint_speed_rad_s = std::max(ev.peak_joint_speed_rad_s, d.peak_joint_speed_rad_s);
    ev.worst_settle_time_s = std::max(ev.worst_settle_time_s, d.settle_time_s);
    all_settled = all_settled && d.converged;
  }
  if (!all_settled) ev.worst_settle_time_s = std::numeric_limits<double>::quiet_NaN();
  ev.feasible = ev.peak_joint_speed_rad_s <= p.max_joint_speed_rad_s;
  return ev;
}

std::string controllerTuningJob(const io::LegConfig& config, const ControllerTuningParams& p) {
  return "tune controller\n" + io::toYaml(config) + "max_joint_speed " +
         io::exactNumber(p.max_joint_speed_rad_s) + "\ndirections " + std::to_string(p.directions) +
         "\nr " + io::exactNumber(p.step_r_m) + "\nform " + gainFormName(p.form) + "\nk " +
         io::exactNumber(p.k_min) + " " + io::exactNumber(p.k_max) + "\nmax_evals " +
         std::to_string(p.max_evaluations) + "\nalgorithm " + p.algorithm.name() + "\nseed " +
         std::to_string(p.seed) + "\n";
}

ControllerTuningResult tuneController(const io::LegConfig& config, const ControllerTuningParams& p,
                                      EvaluationJournal* journal,
                                      const ProgressCallback& progress) {
  validate(p);
  validate(config.leg);
  validate(config.controller);
  // A step the leg cannot reach is no question of gains: say so before the
  // speed limit check would blame the limit for it.
  const Eigen::Vector3d p_e0 = footPosition(config.leg, config.leg.home_rad);
  for (int k = 0; k < p.directions; ++k) {
    const double beta = 2.0 * M_PI * k / p.directions;
    if (!reachableWithinLimits(config.leg, crabStepTarget(p_e0, p.step_r_m, beta))) {
      throw ParamError(fields::keyOf(&ControllerTuningParams::step_r_m), "a step length the leg reaches from its home in every direction",
                       formatNumber(p.step_r_m) + " m, beyond reach (no joint solution within "
                       "the limits) at beta = " + formatNumber(beta) + " rad");
    }
  }
  if (mpi::size() > p.directions)
    throw ParamError("mpirun -np",
                     "at most " + std::to_string(p.directions) +
                         " ranks (one step direction each at least; --directions)",
                     std::to_string(mpi::size()) + " ranks");
  ControllerTuningResult r;
  r.before = evaluateGain(config, config.controller.K, p);

  const GainEvaluation slowest = evaluateGain(config, p.k_min * Eigen::Matrix3d::Identity(), p);
  if (!slowest.feasible) {
    throw ParamError(fields::keyOf(&ControllerTuningParams::max_joint_speed_rad_s),
                     "a limit that K = k_min I meets (its peak joint speed is " +
                         formatNumber(slowest.peak_joint_speed_rad_s) + " rad/s)",
                     formatNumber(p.max_joint_speed_rad_s));
  }

  OptimizationProblem problem;
  const double log_min = std::log(p.k_min), log_max = std::log(p.k_max);
  if (p.form == GainForm::kDiagonal) {
    problem.lower.assign(3, log_min);
    problem.upper.assign(3, log_max);
  } else {
    // Cholesky diagonal l_ii = exp(x) in [sqrt(k_min), sqrt(k_max)], off-diagonals bounded alike.
    const double off = std::sqrt(p.k_max);
    problem.lower = {0.5 * log_min, -off, 0.5 * log_min, -off, -off, 0.5 * log_min};
    problem.upper = {0.5 * log_max, off, 0.5 * log_max, off, off, 0.5 * log_max};
  }
  const double scale =
      r.before.peak_joint_speed_rad_s > 0.0
          ? kStartSpeedShare * p.max_joint_speed_rad_s / r.before.peak_joint_speed_rad_s
          : 1.0;
  problem.start = coordinatesOf(scale * config.controller.K, p.form);
  problem.kind = ProblemKind::kConstrained;
  problem.spec = p.algorithm;
  problem.max_evaluations = p.max_evaluations;
  problem.seed = p.seed;
  problem.evaluate = [&](const std::vector<double>& x) {
    const GainEvaluation ev = evaluateGain(config, gainAt(x, p.form), p);
    return Evaluation{ev.objective, ev.peak_joint_speed_rad_s / p.max_joint_speed_rad_s - 1.0};
  };
  const OptimizationResult opt = minimize(problem, journal, progress);
  r.evaluations = opt.evaluations;
  r.replayed = opt.replayed;
  r.stages = opt.stages;
  r.after = evaluateGain(config, gainAt(opt.x, p.form), p);
  if (!r.after.feasible)
    r.warnings.push_back(
        "no evaluated gain met the joint-speed limit: the least violating one is reported");
  if (std::isnan(r.after.worst_settle_time_s))
    r.warnings.push_back("some steps do not settle within controller.duration with the tuned gain");
  r.tuned = config;
  r.tuned.controller.K = r.after.K;
  r.tuned.controller.max_joint_speed_rad_s = p.max_joint_speed_rad_s;
  return r;
}

}  // namespace quadtrack::tune
