// quadtrack calibrate leg | simulate measurements | scenarios generate |
// tune planner | tune controller: the offline fitting tools of quadtrack::tune.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <ostream>
#include <sstream>

#include "src/cli/cli.hpp"
#include "quadtrack/common/format.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/yaml_reader.hpp"
#include "quadtrack/mpi/mpi.hpp"
#include "quadtrack/tune/checkpoint.hpp"
#include "quadtrack/tune/controller_tuning.hpp"
#include "quadtrack/tune/leg_calibration.hpp"
#include "quadtrack/tune/measurements.hpp"
#include "quadtrack/tune/planner_tuning.hpp"
#include "quadtrack/tune/tune_json.hpp"
#include "quadtrack/tune/summary.hpp"
#include "quadtrack/tune/scenario_generator.hpp"

namespace quadtrack::cli {

namespace {

using nlohmann::json;

// "MIN:MAX" of a flag.
std::pair<double, double> parseRange(const std::string& flag, const std::string& text) {
  const std::size_t colon = text.find(':');
  const auto number = [&](const std::string& part, double* out) {
    char* end = nullptr;
    *out = std::strtod(part.c_str(), &end);
    return !part.empty() && end == part.c_str() + part.size() && std::isfinite(*out);
  };
  double lo = 0.0, hi = 0.0;
  if (colon == std::string::npos || !number(text.substr(0, colon), &lo) ||
      !number(text.substr(colon + 1), &hi))
    throw ParamError(flag, "MIN:MAX (two numbers)", "'" + text + "'");
  return {lo, hi};
}

// The progress line of a tuning job on stderr: rewritten in place on a
// terminal, otherwise a line at most every kInterval (and the last one).
class ProgressLine {
 public:
  /// The best evaluation so far (and whether it is feasible) in words.
  using Describe = std::function<std::string(const tune::Evaluation&, bool)>;

  ProgressLine(std::ostream& err, std::string label, Describe best)
      : err_(err),
        label_(std::move(label)),
        best_(std::move(best)),
        tty_(&err == &std::cerr && ::isatty(STDERR_FILENO)) {}

  void operator()(const tune::OptimizationProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    const bool last = p.evaluations >= p.max_evaluations;
    if (!last && printed_ && now - last_print_ < kInterval) return;
    last_print_ = now;
    printed_ = true;
    err_ << (tty_ ? "\r" : "") << describe(p, last) << (tty_ ? "\033[K" : "\n") << std::flush;
  }

  // The final state of a job that stopped before its budget (the optimizer
  // converged); ends the in-place line.
  void finish(const tune::OptimizationProgress& final_state) {
    if (final_state.evaluations < final_state.max_evaluations) {
      err_ << (tty_ ? "\r" : "") << describe(final_state, true) << (tty_ ? "\033[K" : "") << "\n";
    } else if (tty_ && printed_) {
      err_ << "\n";
    }
  }

 private:
  std::string describe(const tune::OptimizationProgress& p, bool done) const {
    return tune::progressReport(label_, p, p.have_best ? best_(p.best, p.best_feasible) : "", done);
  }

  static constexpr std::chrono::milliseconds kInterval{500};
  std::ostream& err_;
  std::string label_;
  Describe best_;
  bool tty_;
  bool printed_ = false;
  std::chrono::steady_clock::time_point last_print_;
};

// Runs a tuning job `run(journal, progress)` with its checkpoint (when a path
// is given, tune::runWithCheckpoint) and its progress line.
template <typename Run>
auto runTuningJob(Streams& s, const std::string& label, const std::string& checkpoint,
                  const std::string& job, ProgressLine::Describe describe, const Run& run) {
  ProgressLine line(s.err, label, std::move(describe));
  tune::OptimizationProgress last;
  const auto resumed = [&](std::size_t loaded) {
    s.err << label << ": resuming from " << checkpoint << " (" << loaded
          << " evaluations recorded)\n";
  };
  auto result = tune::runWithCheckpoint(checkpoint, job, resumed, [&](tune::EvaluationJournal* j) {
    return run(j, [&](const tune::OptimizationProgress& p) {
      last = p;
      line(p);
    });
  });
  line.finish(last);
  return result;
}

// "--algorithm"'s help: `what`, then the valid names.
std::string algorithmHelp(const std::string& what, tune::ProblemKind kind) {
  const auto join = [](const std::vector<std::string>& names) {
    std::string out;
    for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
    return out;
  };
  return what + "; GLOBAL: " + join(tune::globalAlgorithms(kind)) +
         "; LOCAL: " + join(tune::localAlgorithms(kind));
}

// The flags every tuning job has, bound to the fields of its settings P (the
// flags' names from their descriptions); the algorithm is parsed later.
struct JobFlags {
  std::string algorithm, checkpoint;
};
template <typename P>
void addJobOptions(CLI::App* cmd, P* params, JobFlags* flags, const std::string& algorithm_help,
                   const std::string& seed_help, const std::string& jobs_help) {
  cmd->add_option(flagName(&P::max_evaluations), params->max_evaluations, "Objective evaluations")
      ->capture_default_str();
  cmd->add_option(flagName(&P::algorithm), flags->algorithm, algorithm_help)->capture_default_str();
  cmd->add_option(flagName(&P::seed), params->seed, seed_help)->capture_default_str();
  cmd->add_option(flagName(&P::jobs), params->jobs, jobs_help)->capture_default_str();
  cmd->add_option("--checkpoint", flags->checkpoint,
                  "Journal of evaluations: a killed job started again resumes from it");
}

// --- calibrate leg -----------------------------------------------------------


struct CalibrateLegOpts {
  std::string measurements, init, out, loss = tune::lossName(tune::CalibrationOptions{}.loss);
  double loss_scale = tune::CalibrationOptions{}.loss_scale_m;
  double outlier_threshold = 0.0;
  bool json = false;
};

int runCalibrateLeg(const CalibrateLegOpts& o, Streams& s) {
  tune::CalibrationOptions options;
  options.loss = tune::lossFromName(o.loss);
  options.loss_scale_m = o.loss_scale;
  options.outlier_threshold_m = o.outlier_threshold;
  tune::validate(options);
  std::optional<io::OutputFile> out;  // checked, locked and staged before the fit
  if (!o.out.empty())
    out.emplace(io::PathArg{"--out", o.out}, "quadtrack calibrate leg",
                std::vector<io::PathArg>{{"--measurements", o.measurements}, {"--init", o.init}});
  const io::LegConfig init = io::loadLegConfig(o.init);
  const tune::CalibrationSummary summary = tune::calibrateLegCsv(o.measurements, init.leg, options);
  const tune::CalibrationResult& r = summary.result;
  // The file first: an unwritable --out is bad input, reported before any result.
  const bool write = !o.out.empty() && r.usable;
  if (write) {
    out->write(io::toYaml(io::LegConfig{r.leg, init.controller}));
    out->commit();
  }
  if (o.json) {
    s.out << summary.toJson().dump() << "\n";
  } else {
    s.out << summary.fullReport();
    if (write) s.out << "wrote " << o.out << "\n";
  }
  for (const std::string& w : r.warnings) s.err << "calibrate leg: warning: " << w << "\n";
  if (!o.out.empty() && !r.usable) {
    s.err << "calibrate leg: no usable fit (" << r.termination << "): " << o.out << " not written\n";
    return kExitFailure;
  }
  return kExitOk;
}

void registerCalibrateLeg(Registry& registry) {
  auto o = std::make_shared<CalibrateLegOpts>();
  CLI::App* group = commandGroup(registry.app, "calibrate", "Calibration from measurements");
  CLI::App* cmd = group->add_subcommand(
      "leg", "Fit link lengths a1..a3 and joint offsets delta1..delta3 (eq. 9) with Ceres");
  cmd->add_option("--measurements", o->measurements,
                  "CSV q1,q2,q3,x,y,z: joint readings [rad], foot position in the hip frame [m]")
      ->required();
  cmd->add_option("--init", o->init, "Leg YAML to start from (limits, home, controller are kept)")
      ->required();
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".yaml";
    f.prepare = {{"simulate", "measurements", "--leg", "@tests/data/leg_ok.yaml", "--count", "200",
                  "--noise", "0.0003", "--seed", "5", "--out", "{prep}/m.csv"}};
    f.example = {"--measurements", "@{prep}/m.csv", "--init", "@tests/data/leg_ok.yaml", "--out", "{out}"};
    f.variant = {"--loss", "none"};
    f.kill_test = true;
    addOutput(registry, cmd, "--out", o->out, "Write the calibrated leg YAML", f);
  }
  using C = tune::CalibrationOptions;
  cmd->add_option(flagName(&C::loss), o->loss, "Robust loss of the first pass: huber, cauchy or none")
      ->capture_default_str();
  cmd->add_option(flagName(&C::loss_scale_m), o->loss_scale,
                  "Residual length where the robust loss departs from least squares [m]")
      ->capture_default_str();
  cmd->add_option(flagName(&C::outlier_threshold_m), o->outlier_threshold,
                  "Residual length above which a measurement is an outlier [m] (default: " +
                      formatSignificant(tune::CalibrationOptions::kOutlierSigmas, 3) +
                      " sigma of the robust noise estimate)");
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) {
      return withFlags(flagsOf<tune::CalibrationOptions>(), [&] { return runCalibrateLeg(*o, s); });
    });
  });
}

// --- simulate measurements ---------------------------------------------------


void registerSimulateMeasurements(Registry& registry) {
  struct Opts {
    std::string leg, out;
    tune::MeasurementSimParams sim;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* group = commandGroup(registry.app, "simulate", "Synthetic data from known models");
  CLI::App* cmd = group->add_subcommand(
      "measurements", "Calibration data from a known leg: random readings, FK, noise, outliers");
  cmd->add_option("--leg", o->leg, "Leg YAML (the truth)")->required();
  using M = tune::MeasurementSimParams;
  cmd->add_option(flagName(&M::count), o->sim.count, "Number of measurements")->capture_default_str();
  cmd->add_option(flagName(&M::noise_m), o->sim.noise_m, "Per-axis Gaussian noise of the positions [m]")
      ->capture_default_str();
  cmd->add_option(flagName(&M::outlier_fraction), o->sim.outlier_fraction,
                  "Share of rows given a gross error (1 to 5 cm) [0, 1)")
      ->capture_default_str();
  cmd->add_option(flagName(&M::seed), o->sim.seed, "Random seed")->capture_default_str();
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".csv";
    f.example = {"--leg", "@tests/data/leg_ok.yaml", "--count", "20", "--out", "{out}"};
    addOutput(registry, cmd, "--out", o->out, "CSV file to write (q1,q2,q3,x,y,z)", f)->required();
  }
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) { return withFlags(flagsOf<tune::MeasurementSimParams>(), [&] {
      tune::validate(o->sim);
      io::OutputFile out({"--out", o->out}, "quadtrack simulate measurements", {{"--leg", o->leg}});
      const io::LegConfig leg = io::loadLegConfig(o->leg);
      const tune::SimulatedMeasurements sim = tune::simulateMeasurements(leg.leg, o->sim);
      out.write(tune::measurementsCsv(sim.measurements));
      out.commit();
      if (o->json) {
        s.out << tune::simulatedMeasurementsJson(sim, o->sim, o->out).dump() << "\n";
      } else {
        s.out << tune::simulatedMeasurementsReport(sim, o->sim, o->out, o->leg);
      }
      return kExitOk;
    }); });
  });
}

// --- scenarios generate ------------------------------------------------------


void registerScenariosGenerate(Registry& registry) {
  struct Opts {
    std::string out, obstacles = "3:8";
    tune::ScenarioGenParams gen;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* group = commandGroup(registry.app, "scenarios", "Sets of worlds");
  CLI::App* cmd = group->add_subcommand(
      "generate", "Random solvable 10 m x 10 m worlds, some obstacles across the start-goal line");
  using G = tune::ScenarioGenParams;
  cmd->add_option(flagName(&G::count), o->gen.count, "Number of worlds")->required();
  cmd->add_option(flagName(&G::seed), o->gen.seed, "Random seed")->capture_default_str();
  cmd->add_option(flagName(&G::min_obstacles), o->obstacles, "MIN:MAX obstacles per world")
      ->capture_default_str();
  cmd->add_option(flagName(&G::clearance_m), o->gen.clearance_m,
                  "Every world has a path keeping this from obstacles [m]")
      ->capture_default_str();
  {
    OutputFlag f;
    f.example = {"--count", "2", "--out", "{out}"};
    addOutput(registry, cmd, "--out", o->out, "Folder for world_NNNN.yaml", f)->required();
  }
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) { return withFlags(flagsOf<tune::ScenarioGenParams>(), [&] {
      const std::string flag = flagName(&tune::ScenarioGenParams::min_obstacles);
      const auto [lo, hi] = parseRange(flag, o->obstacles);
      if (lo != std::floor(lo) || hi != std::floor(hi))
        throw ParamError(flag, "MIN:MAX as two integers", "'" + o->obstacles + "'");
      o->gen.min_obstacles = static_cast<int>(lo);
      o->gen.max_obstacles = static_cast<int>(hi);
      tune::validate(o->gen);
      io::ResultFolder set = tune::scenarioSetFolder(o->out);  // before the work
      const std::vector<Scenario> worlds = tune::generateScenarios(o->gen);
      const std::vector<std::string> files = tune::writeScenarioSet(set, worlds);
      if (o->json) {
        s.out << tune::scenarioSetJson(worlds, files, o->gen.seed).dump() << "\n";
      } else {
        s.out << tune::scenarioSetReport(worlds, o->gen, o->out);
      }
      return kExitOk;
    }); });
  });
}

// --- tune planner ------------------------------------------------------------

struct PlannerOpts {
  std::vector<std::string> scenarios;
  tune::PlannerTuningParams params;
  JobFlags job{params.algorithm.name(), ""};
  std::string out, eta, zeta, q_star, inflation, walk_clearance;
  bool json = false;
};

std::vector<io::PathArg> plannerInputs(const PlannerOpts& o) {
  std::vector<io::PathArg> inputs;
  for (const std::string& path : o.scenarios) inputs.push_back({"--scenarios", path});
  return inputs;
}

// The tuning parameters from the flags, the files checked.
tune::PlannerTuningParams plannerParams(const PlannerOpts& o) {
  tune::PlannerTuningParams p = o.params;
  const auto readBounds = [](const std::string& flag, const std::string& text, tune::GainRange* r) {
    if (text.empty()) return;
    const auto [lo, hi] = parseRange(flag, text);
    *r = {lo, hi};
  };
  using P = tune::PlannerTuningParams;
  readBounds(flagName(&P::eta), o.eta, &p.eta);
  readBounds(flagName(&P::zeta), o.zeta, &p.zeta);
  readBounds(flagName(&P::q_star_m), o.q_star, &p.q_star_m);
  readBounds(flagName(&P::inflation_m), o.inflation, &p.inflation_m);
  readBounds(flagName(&P::walk_clearance_m), o.walk_clearance, &p.walk_clearance_m);
  p.algorithm = tune::parseOptimizerSpec(o.job.algorithm, tune::ProblemKind::kBounds);
  tune::validate(p);
  if (!o.out.empty()) io::requireWritableFile(o.out);
  if (!o.job.checkpoint.empty()) io::requireWritableFile(o.job.checkpoint);
  io::requireApart(plannerInputs(o), {{"--out", o.out}, {"--checkpoint", o.job.checkpoint}});
  return p;
}

int runTunePlanner(const PlannerOpts& o, Streams& s) {
  tune::PlannerTuningSummary summary;
  summary.params = plannerParams(o);
  const tune::PlannerTuningParams& p = summary.params;
  std::optional<io::OutputFile> out;  // rank 0 alone writes it
  if (!o.out.empty() && mpi::isRoot())
    out.emplace(io::PathArg{"--out", o.out}, "quadtrack tune planner", plannerInputs(o));
  const std::vector<tune::TuningWorld> worlds = tune::loadTuningWorlds(o.scenarios);
  summary.worlds_inflation_m = worlds.front().scenario.planner.navigation.inflation_m;
  summary.worlds_walk_clearance_m = worlds.front().scenario.planner.escape.walk_clearance_m;
  const int n_training = tune::plansPerEvaluation(static_cast<int>(worlds.size()), p);
  summary.result = runTuningJob(
      s, "tune planner", o.job.checkpoint, tune::plannerTuningJob(worlds, p),
      [n_training](const tune::Evaluation& e, bool) { return tune::plannerBestReport(e, n_training); },
      [&](tune::EvaluationJournal* journal, const tune::ProgressCallback& progress) {
        return tune::tunePlanner(worlds, p, journal, progress);
      });
  if (out) {
    out->write(summary.plannerYaml());
    out->commit();
  }
  if (o.json) {
    s.out << summary.toJson().dump() << "\n";
  } else {
    s.out << summary.fullReport();
    if (!o.out.empty()) s.out << "wrote " << o.out << "\n";
  }
  for (const std::string& w : summary.result.warnings) s.err << "tune planner: warning: " << w << "\n";
  return kExitOk;
}

void addPlannerBoundOptions(CLI::App* cmd, PlannerOpts* o) {
  const auto range = [](const tune::GainRange& r) {
    return " (default " + formatSignificant(r.min) + ":" + formatSignificant(r.max) + ")";
  };
  using P = tune::PlannerTuningParams;
  cmd->add_option(flagName(&P::eta), o->eta, "Bounds MIN:MAX of eta" + range(o->params.eta));
  cmd->add_option(flagName(&P::zeta), o->zeta, "Bounds MIN:MAX of zeta" + range(o->params.zeta));
  cmd->add_option(flagName(&P::q_star_m), o->q_star, "Bounds MIN:MAX of Q* [m]" + range(o->params.q_star_m));
  cmd->add_option(flagName(&P::inflation_m), o->inflation,
                  "Bounds MIN:MAX of planner.navigation.inflation [m], tuned in place of the "
                  "gains for worlds of method navigation" +
                      range(o->params.inflation_m));
  cmd->add_option(flagName(&P::walk_clearance_m), o->walk_clearance,
                  "Bounds MIN:MAX of planner.escape.walk_clearance [m], tuned with the gains "
                  "for worlds of method escape" +
                      range(o->params.walk_clearance_m));
}

void registerTunePlanner(Registry& registry) {
  auto o = std::make_shared<PlannerOpts>();
  CLI::App* group = commandGroup(registry.app, "tune", "Gain tuning with NLopt over simulations");
  CLI::App* cmd = group->add_subcommand(
      "planner", "Tune eta, zeta, Q* for success rate, then path length, over a set of worlds");
  cmd->add_option("--scenarios", o->scenarios, "Scenario folders (every *.yaml) and files")
      ->required()
      ->expected(1, -1);
  using P = tune::PlannerTuningParams;
  cmd->add_option(flagName(&P::min_clearance_m), o->params.min_clearance_m,
                  "A successful plan keeps at least this from every obstacle [m]")
      ->required();
  addJobOptions(cmd, &o->params, &o->job,
                algorithmHelp("NLopt GLOBAL+LOCAL, GLOBAL or LOCAL", tune::ProblemKind::kBounds),
                "Seed of the held-out split and of NLopt",
                "Threads planning worlds in parallel");
  cmd->add_option(flagName(&P::holdout_fraction), o->params.holdout_fraction,
                  "Share of the worlds held out [0, 1)")
      ->capture_default_str();
  cmd->add_option(flagName(&P::perturbation_m), o->params.perturbation_m,
                  "The objective also plans copies of each tuning world with start, goal and "
                  "obstacles moved by up to this [m], [0, 1]; 0: none")
      ->capture_default_str();
  cmd->add_option(flagName(&P::perturbed_copies), o->params.perturbed_copies,
                  "Perturbed copies of each tuning world, [0, 100]")
      ->capture_default_str();
  addPlannerBoundOptions(cmd, o.get());
  OutputFlag run;
  run.prepare = {{"scenarios", "generate", "--count", "3", "--seed", "9", "--out", "{prep}/w"}};
  run.example = {"--scenarios", "@{prep}/w", "--min-clearance", "0.1", "--max-evals", "8", "--jobs", "1",
                 "--out", "{out}"};
  run.variant = {"--holdout", "0.5"};
  addTunerOutputs(registry, cmd, o->out, "Write the tuned planner section (YAML)", run);
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) {
      return withFlags(flagsOf<tune::PlannerTuningParams>("", kScenarioWorldFlags), [&] { return runTunePlanner(*o, s); });
    });
  });
}

// --- tune controller ---------------------------------------------------------

struct ControllerOpts {
  tune::ControllerTuningParams params;
  JobFlags job{params.algorithm.name(), ""};
  std::string leg, out, form = tune::gainFormName(params.form),
                        bounds = formatSignificant(params.k_min) + ":" + formatSignificant(params.k_max);
  bool json = false;
};

int runTuneController(const ControllerOpts& o, Streams& s) {
  tune::ControllerTuningSummary summary;
  tune::ControllerTuningParams& p = summary.params;
  p = o.params;
  p.form = tune::gainFormFromName(o.form);
  std::tie(p.k_min, p.k_max) = parseRange(flagName(&tune::ControllerTuningParams::k_min), o.bounds);
  p.algorithm = tune::parseOptimizerSpec(o.job.algorithm, tune::ProblemKind::kConstrained);
  tune::validate(p);
  if (!o.out.empty()) io::requireWritableFile(o.out);
  if (!o.job.checkpoint.empty()) io::requireWritableFile(o.job.checkpoint);
  io::requireApart({{"--leg", o.leg}}, {{"--out", o.out}, {"--checkpoint", o.job.checkpoint}});
  std::optional<io::OutputFile> out;  // rank 0 alone writes it
  if (!o.out.empty() && mpi::isRoot())
    out.emplace(io::PathArg{"--out", o.out}, "quadtrack tune controller",
                std::vector<io::PathArg>{{"--leg", o.leg}});
  const io::LegConfig config = io::loadLegConfig(o.leg);
  summary.result = runTuningJob(
      s, "tune controller", o.job.checkpoint, tune::controllerTuningJob(config, p),
      tune::controllerBestReport,
      [&](tune::EvaluationJournal* journal, const tune::ProgressCallback& progress) {
        return tune::tuneController(config, p, journal, progress);
      });
  if (out) {
    out->write(io::toYaml(summary.result.tuned));
    out->commit();
  }
  if (o.json) {
    s.out << summary.toJson().dump() << "\n";
  } else {
    s.out << summary.fullReport();
    if (!o.out.empty()) s.out << "wrote " << o.out << "\n";
  }
  for (const std::string& w : summary.result.warnings)
    s.err << "tune controller: warning: " << w << "\n";
  return kExitOk;
}

void registerTuneController(Registry& registry) {
  auto o = std::make_shared<ControllerOpts>();
  CLI::App* group = commandGroup(registry.app, "tune", "Gain tuning with NLopt over simulations");
  CLI::App* cmd = group->add_subcommand(
      "controller",
      "Tune K for the worst settle time over N step directions under a joint-speed limit");
  cmd->add_option("--leg", o->leg, "Leg YAML (its K is the starting point)")->required();
  using P = tune::ControllerTuningParams;
  cmd->add_option(flagName(&P::max_joint_speed_rad_s), o->params.max_joint_speed_rad_s,
                  "No |qdot_i| above this in any direction [rad/s]")
      ->required();
  cmd->add_option(flagName(&P::directions), o->params.directions, "Step directions beta = 2 pi k / N")
      ->capture_default_str();
  cmd->add_option(flagName(&P::step_r_m), o->params.step_r_m, "Step length [m]")->capture_default_str();
  cmd->add_option(flagName(&P::form), o->form, "diagonal, or full (SPD through a Cholesky factor)")
      ->capture_default_str();
  cmd->add_option(flagName(&P::k_min), o->bounds,
                  "MIN:MAX of the diagonal gains, or of the squared Cholesky diagonal [1/s]")
      ->capture_default_str();
  addJobOptions(cmd, &o->params, &o->job,
                algorithmHelp("NLopt GLOBAL+LOCAL, GLOBAL or LOCAL (constrained)",
                              tune::ProblemKind::kConstrained),
                "Seed of NLopt's random algorithms", "Threads simulating directions in parallel");
  OutputFlag run;
  run.example = {"--leg", "@tests/data/leg_ok.yaml", "--max-joint-speed", "3", "--directions", "4",
                 "--max-evals", "6", "--jobs", "1", "--out", "{out}"};
  run.variant = {"--form", "full"};
  addTunerOutputs(registry, cmd, o->out, "Write the leg YAML with the tuned K and the speed limit", run);
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) {
      return withFlags(flagsOf<tune::ControllerTuningParams>(), [&] { return runTuneController(*o, s); });
    });
  });
}

}  // namespace

void registerTuneCommands(Registry& registry) {
  for (io::OutputFormat& f : tune::outputFormats()) registry.output_formats.push_back(std::move(f));
  registerCalibrateLeg(registry);
  registerSimulateMeasurements(registry);
  registerScenariosGenerate(registry);
  registerTunePlanner(registry);
  registerTuneController(registry);
}

}  // namespace quadtrack::cli
