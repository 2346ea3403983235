// quadtrack tune gait: the walking robot's gait tuned with NLopt under the
// walk's constraints and MuJoCo (quadtrack::gaittune; docs/commands/tune.md#gait-tuning).

#include <array>
#include <chrono>
#include <optional>
#include <cmath>
#include <memory>

#include "src/cli/cli.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/gaittune/gait_tuning.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/mpi/mpi.hpp"
#include "quadtrack/tune/checkpoint.hpp"
#include "quadtrack/tune/summary.hpp"
#include "quadtrack/walk/default_robot.hpp"

namespace quadtrack::cli {

namespace {

// A progress line on stderr at most this often (and the last one).
constexpr std::chrono::seconds kProgressInterval{2};

using P = gaittune::GaitTuningParams;

// The tuned values' bounds, each a MIN:MAX flag (its name and key from P's Describe).
struct RangeFlag {
  gaittune::Range P::*bounds;
  const char* unit;  // " [s]" in the help
};
const RangeFlag kRangeFlags[] = {
    {&P::cycle_time_s, " [s]"},   {&P::duty_factor, ""},   {&P::swing_height_m, " [m]"},
    {&P::body_height_m, " [m]"},  {&P::sway_slack_m, " [m]"}, {&P::sway_spread, ""},
};
constexpr std::size_t kRanges = sizeof kRangeFlags / sizeof kRangeFlags[0];

struct GaitOpts {
  std::vector<std::string> scenarios;
  std::string robot, out, checkpoint;
  std::array<std::string, kRanges> ranges;  // the text of each kRangeFlags flag
  std::string step_length;                  // --step-length's (empty: not tuned)
  std::string algorithm = gaittune::GaitTuningParams{}.algorithm.name();
  gaittune::GaitTuningParams params;
  bool json = false;
};

// "MIN:MAX" of a flag into a range (unchanged when the flag was not given).
void readRange(const std::string& flag, const std::string& text, gaittune::Range* r) {
  if (text.empty()) return;
  const std::size_t colon = text.find(':');
  char* end = nullptr;
  const std::string lo = text.substr(0, colon), hi = colon == std::string::npos ? "" : text.substr(colon + 1);
  const double a = std::strtod(lo.c_str(), &end);
  const bool lo_ok = !lo.empty() && end == lo.c_str() + lo.size();
  const double b = std::strtod(hi.c_str(), &end);
  const bool hi_ok = !hi.empty() && end == hi.c_str() + hi.size();
  if (!lo_ok || !hi_ok) throw ParamError(flag, "MIN:MAX (two numbers)", "'" + text + "'");
  *r = {a, b};
}

int runTuneGait(Streams& s, GaitOpts& o) {
  gaittune::GaitTuningParams p = o.params;
  for (std::size_t k = 0; k < kRanges; ++k)
    readRange(flagName(kRangeFlags[k].bounds), o.ranges[k], &(p.*kRangeFlags[k].bounds));
  if (!o.step_length.empty()) readRange(flagName(&P::step_length_m), o.step_length, &p.step_length_m.emplace());
  p.algorithm = tune::parseOptimizerSpec(o.algorithm, tune::ProblemKind::kConstrained, "algorithm",
                                         {gaittune::kCycleSearch});
  gaittune::validate(p);
  if (!o.out.empty() && o.robot.empty())
    throw ParamError("--out", "--robot R.yaml too (the tuned file is that robot file with the tuned gait)",
                     "the built-in robot");
  if (!o.checkpoint.empty()) io::requireWritableFile(o.checkpoint);
  std::vector<io::PathArg> inputs;
  for (const std::string& path : o.scenarios) inputs.push_back({"--scenarios", path});
  if (!o.robot.empty()) inputs.push_back({"--robot", o.robot});
  io::requireApart(inputs, {{"--out", o.out}, {"--checkpoint", o.checkpoint}});
  // Checked, locked and staged before the walks (docs/commands/outputs.md); rank 0 alone writes it.
  std::optional<io::OutputFile> out;
  if (!o.out.empty() && mpi::isRoot()) out.emplace(io::PathArg{"--out", o.out}, "quadtrack tune gait", inputs);
  const RobotDescription robot = o.robot.empty() ? defaultRobot() : io::loadWalkingRobot(o.robot);
  const physics::PhysicsParams physics =
      o.robot.empty() ? physics::PhysicsParams{} : physics::loadPhysicsParams(o.robot);
  const std::string robot_text = o.robot.empty() ? "" : io::readInputFile(o.robot, "a robot file");
  const std::vector<tune::TuningWorld> worlds = tune::loadTuningWorlds(o.scenarios);

  auto last = std::chrono::steady_clock::now() - std::chrono::hours(1);
  const auto progress = [&](const tune::OptimizationProgress& pr) {
    const auto now = std::chrono::steady_clock::now();
    const bool done = pr.evaluations >= pr.max_evaluations;
    if (!done && now - last < kProgressInterval) return;
    last = now;
    s.err << tune::progressReport("tune gait", pr,
                                  pr.have_best ? gaittune::gaitBestReport(pr.best, pr.best_feasible) : "",
                                  done)
          << "\n";
  };
  gaittune::GaitTuningSummary summary;
  summary.result = tune::runWithCheckpoint(
      o.checkpoint, gaittune::gaitTuningJob(worlds, robot, physics, p),
      [&](std::size_t n) {
        s.err << "tune gait: resuming from " << o.checkpoint << " (" << n << " evaluations recorded)\n";
      },
      [&](tune::EvaluationJournal* journal) {
        return gaittune::tuneGait(worlds, robot, physics, p, journal, progress);
      });
  summary.params = p;
  summary.robot_source = o.robot.empty() ? "built-in" : o.robot;
  if (!o.out.empty()) summary.out = o.out;
  if (out) {
    out->write(gaittune::tunedRobotYaml(robot_text, o.robot, summary.result.tuned));
    out->commit();
  }
  if (o.json)
    s.out << summary.toJson().dump() << "\n";
  else
    s.out << summary.fullReport();
  for (const std::string& w : summary.result.warnings) s.err << "tune gait: warning: " << w << "\n";
  return kExitOk;
}

}  // namespace

void registerGaitTuneCommands(Registry& registry) {
  registry.output_formats.push_back(gaittune::GaitTuningSummary::outputFormat());
  auto o = std::make_shared<GaitOpts>();
  CLI::App* group = commandGroup(registry.app, "tune", "Gain tuning with NLopt over simulations");
  CLI::App* cmd = group->add_subcommand(
      "gait", "Tune the gait's cycle time, duty factor, swing height, body height and sway for "
              "speed, under the walk's constraints and MuJoCo");
  cmd->add_option("--scenarios", o->scenarios, "Scenario folders (every *.yaml) and files")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--robot", o->robot, "Robot YAML (default: the built-in robot)");
  cmd->add_option(flagName(&P::walk_steps), o->params.walk_steps, "Crab steps of each world walked")->capture_default_str();
  cmd->add_option(flagName(&P::max_evaluations), o->params.max_evaluations, "Objective evaluations")->capture_default_str();
  cmd->add_option(flagName(&P::algorithm), o->algorithm,
                  "GLOBAL+LOCAL, GLOBAL or LOCAL (constrained; GLOBAL CYCLE_SEARCH or NLopt's)")
      ->capture_default_str();
  cmd->add_option(flagName(&P::screen_shapes), o->params.screen_shapes,
                  "Gait shapes CYCLE_SEARCH screens for their servo-limited cycle")
      ->capture_default_str();
  cmd->add_option(flagName(&P::seed), o->params.seed, "Seed of the held-out split and of NLopt")->capture_default_str();
  cmd->add_option(flagName(&P::jobs), o->params.jobs, "Threads walking worlds in parallel")->capture_default_str();
  cmd->add_option(flagName(&P::holdout_fraction), o->params.holdout_fraction, "Share of the worlds held out [0, 1)")->capture_default_str();
  cmd->add_option(flagName(&P::perturbed_copies), o->params.perturbed_copies, "Perturbed copies of each tuning world")
      ->capture_default_str();
  cmd->add_option(flagName(&P::perturbation_m), o->params.perturbation_m, "Their start, goal, obstacles moved by up to this [m]")
      ->capture_default_str();
  for (std::size_t k = 0; k < kRanges; ++k) {
    const RangeFlag& f = kRangeFlags[k];
    const gaittune::Range d = P{}.*f.bounds;
    cmd->add_option(flagName(f.bounds), o->ranges[k],
                    std::string("Bounds MIN:MAX of gait.") + fields::keyOf(f.bounds) + f.unit +
                        " (default " + formatNumber(d.min) + ":" + formatNumber(d.max) + ")");
  }
  cmd->add_option(flagName(&P::step_length_m), o->step_length,
                  "Bounds MIN:MAX of gait.step_length [m], the crab step length: tuned only when given");
  cmd->add_option(flagName(&P::max_mean_slip_m), o->params.max_mean_slip_m, "Mean slip per stance allowed under MuJoCo [m]")
      ->capture_default_str();
  cmd->add_flag(flagName(&P::steady_slip), o->params.steady_slip,
                "The slip constraint over the steady walk's stances (each foot's first and last left out)");
  cmd->add_option(flagName(&P::servo_margin), o->params.servo_margin,
                  "Share of the servos' speed and torque the tuning walks keep in reserve [0, 0.5)")
      ->capture_default_str();
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".yaml";
    f.prepare = {{"scenarios", "generate", "--count", "2", "--seed", "9", "--out", "{prep}/w"}};
    f.example = {"--scenarios", "@{prep}/w", "--walk-steps", "2", "--max-evals", "2", "--jobs", "1",
                 "--robot", "@examples/config/robot.yaml", "--out", "{out}"};
    f.variant = {"--seed", "2"};
    f.kill_test = true;
    addOutput(registry, cmd, "--out", o->out, "Write the robot file with the tuned gait (needs --robot)", f);
    cmd->add_option("--checkpoint", o->checkpoint,
                    "Journal of evaluations: a killed job started again resumes from it");
    declareCheckpoint(registry, cmd, f);
  }
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) { return withFlags(flagsOf<gaittune::GaitTuningParams>("", kScenarioWorldFlags), [&] { return runTuneGait(s, *o); }); });
  });
}

}  // namespace quadtrack::cli
